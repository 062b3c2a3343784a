// cosil/learner/agent.hpp — the Agent concept: what the training loop, the program and the tests need from
// any method (docs/algorithms.md §1).
//
// A method is a class; the loop never asks which one. It needs:
//   * acting: `initial_state()` and `act(state, observation, deterministic, rng)`, the memory carried in state;
//   * learning: `update(batch)` on a replayed batch, returning the method's own named Statistics (the loop
//     averages them between evaluations and writes one column each), `reserve(slots)` to size workspaces,
//     `set_progress(env_steps, total)` (α schedules, BC2SAC's switch) once per collected episode;
//   * what it consumes: `needs_expert` (the loop then requires a PrivilegedEnv and an Expert and records
//     the expert's action at every observation), `sampling` (whole episodes, or single transitions for the
//     Markovian methods), `exploration` (how its training episodes act, cosil/train/rollout.hpp);
//   * persistence: `save_policy` (the deployable actor, read back by cosil::Policy); `write_checkpoint` and
//     `read_checkpoint`: every piece of state its future updates depend on (networks, target networks, optimiser
//     moments and step counts, α, counters, its random streams), as "agent.*" sections of a checkpoint file
//     (cosil/core/checkpoint.hpp), so that a resumed run continues bit for bit (docs/reliability.md §1). A new
//     method declares what its checkpoint holds there; `save_checkpoint(agent, path)` and
//     `load_checkpoint(agent, path)` below write and read a file of those sections alone;
//   * `statistic_names`: the columns its update reports, in order (the run record's header is known before
//     the first update);
//   * `non_finite_parameter()`: the name of a parameter holding a NaN or an infinity, empty if none (the loop's
//     guard stops a diverged run with it, cosil/train/trainer.hpp).
// On-policy methods (PPO) satisfy the same concept with `sampling = Sampling::on_policy`: the loop then keeps no
// replay; each iteration collects B whole episodes with the training policy and calls update() once on exactly
// those (the method runs its own epochs and minibatches inside).
#pragma once

#include <array>
#include <concepts>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cosil/core/checkpoint.hpp"
#include "cosil/core/error.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/serialize.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// One named number an update measured.
struct Statistic {
  const char* name = "";
  double value = 0;
};

/// What one update measured: a few named values, in the method's declared order. Fixed capacity, so an
/// update that returns it never allocates.
class Statistics {
 public:
  static constexpr int capacity = 12;

  void add(const char* name, double value) {
    require(size_ < capacity, "statistics", size_, "exceed the capacity of an update's record");
    items_[static_cast<std::size_t>(size_++)] = {name, value};
  }
  int size() const { return size_; }
  const Statistic& operator[](int i) const { return items_[static_cast<std::size_t>(i)]; }
  /// The value named `name`; an error naming it when the update did not report it.
  double operator[](std::string_view name) const {
    for (int i = 0; i < size_; ++i)
      if (name == items_[static_cast<std::size_t>(i)].name) return items_[static_cast<std::size_t>(i)].value;
    throw Error("no statistic '" + std::string(name) + "' in this update's record");
  }

 private:
  std::array<Statistic, capacity> items_{};
  int size_ = 0;
};

/// How a method's replayed batches are drawn (docs/algorithms.md §1.3, §2.12).
enum class Sampling {
  episodes,     ///< B whole episodes (every recurrent method)
  transitions,  ///< B single transitions (o_t, a_t, r_t, d_t, o_{t+1}): the Markovian methods
  on_policy,    ///< no replay: the B whole episodes just collected with the current policy (PPO, §2.13)
};

/// How a method acts in its training episodes (cosil/train/rollout.hpp holds the rollout policies).
enum class Exploration {
  stochastic_policy,  ///< sample its own stochastic policy (SAC family, COSIL, DAgger)
  gaussian_noise,     ///< its deterministic action plus N(0, σ²), clipped (TD3)
};

template <class A>
concept Agent = requires(A& agent, const A& const_agent, typename A::ActingState& state,
                         const std::vector<float>& observation, Rng& rng, const EpisodeBatch<typename A::Scalar>& batch,
                         const std::filesystem::path& path, long n, CheckpointWriter& writer,
                         const CheckpointReader& reader) {
  requires ActionSpace<typename A::Space>;
  typename A::Scalar;
  typename A::ActingState;
  { A::method } -> std::convertible_to<const char*>;
  { A::needs_expert } -> std::convertible_to<bool>;
  { A::sampling } -> std::convertible_to<Sampling>;
  { A::exploration } -> std::convertible_to<Exploration>;
  { A::statistic_names.size() } -> std::convertible_to<std::size_t>;
  { const_agent.initial_state() } -> std::same_as<typename A::ActingState>;
  { agent.act(state, observation, true, rng) } -> std::same_as<typename A::Space::Action>;
  { agent.update(batch) } -> std::same_as<Statistics>;
  agent.reserve(1);
  agent.set_progress(n, n);
  { const_agent.non_finite_parameter() } -> std::convertible_to<std::string_view>;
  const_agent.save_policy(path);
  const_agent.write_checkpoint(writer);
  agent.read_checkpoint(reader);
};

/// A checkpoint file of `agent`'s sections alone (the training loop's checkpoints add its own, and are read by
/// load_checkpoint too).
template <Agent A>
void save_checkpoint(const A& agent, const std::filesystem::path& path) {
  CheckpointWriter w;
  agent.write_checkpoint(w);
  io::write_atomically(path, w.encode());
}
template <Agent A>
void load_checkpoint(A& agent, const std::filesystem::path& path) {
  agent.read_checkpoint(CheckpointReader::read(path));
}

namespace detail {
/// The pieces every agent's checkpoint is made of (used by Learner, Td3, Dagger).
struct AgentCheckpoint {
  /// "agent.identity": the method, the scalar type, the action space and the memory, compared on reading so that
  /// a checkpoint of another composition is refused naming the difference, before any network is touched.
  static std::string identity(const std::string& method, std::size_t scalar_size, bool discrete, int actions, const char* memory) {
    return "method " + method + ", " + (scalar_size == 4 ? "float32" : "float64") + ", " +
           (discrete ? "Discrete<" : "Box<") + std::to_string(actions) + ">, memory " + memory;
  }
  static void write_identity(CheckpointWriter& w, const std::string& identity) { w.section("agent.identity").put_text(identity); }
  static void check_identity(const CheckpointReader& r, const std::string& identity) {
    auto s = r.section("agent.identity");
    const std::string stored = s.get_text(1024);
    s.expect_end();
    if (stored != identity) throw IoError(r.what() + ": a checkpoint of " + stored + "; this agent is " + identity);
  }
  /// "agent.parameters": every network, the targets included, as a parameter file (cosil/nn/serialize.hpp).
  template <class S>
  static void write_parameters(CheckpointWriter& w, const nn::ParameterList<S>& list) {
    const auto bytes = nn::encode_parameters(list);
    w.section("agent.parameters").put(bytes.data(), bytes.size());
  }
  /// Every name and shape is checked before any value is changed (nn::decode_parameters).
  template <class S>
  static void read_parameters(const CheckpointReader& r, const nn::ParameterList<S>& list) {
    const io::Reader s = r.section("agent.parameters");
    nn::decode_parameters(s.data, list, s.what);
  }
  /// "agent.optimiser.NAME": one Adam's step count, learning rate and moments.
  template <class S>
  static void write_optimiser(CheckpointWriter& w, const char* name, const nn::Adam<S>& adam) {
    adam.save(w.section(std::string("agent.optimiser.") + name));
  }
  template <class S>
  static void read_optimiser(const CheckpointReader& r, const char* name, nn::Adam<S>& adam) {
    io::Reader s = r.section(std::string("agent.optimiser.") + name);
    adam.load(s);
    s.expect_end();
  }
};
}  // namespace detail

}  // namespace cosil
