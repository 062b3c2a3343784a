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
//   * persistence: `save_policy` (the deployable actor, read back by cosil::Policy), `save_checkpoint` and
//     `load_checkpoint`;
//   * `statistic_names`: the columns its update reports, in order (the run record's header is known before
//     the first update);
//   * `non_finite_parameter()`: the name of a parameter holding a NaN or an infinity, empty if none (the loop's
//     guard stops a diverged run with it, cosil/train/trainer.hpp).
// On-policy methods (PPO, ADV-On) satisfy the same concept; they bring their own rollout storage and report
// `sampling = Sampling::on_policy`.
#pragma once

#include <array>
#include <concepts>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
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
};

/// How a method acts in its training episodes (cosil/train/rollout.hpp holds the rollout policies).
enum class Exploration {
  stochastic_policy,  ///< sample its own stochastic policy (SAC family, COSIL, DAgger)
  gaussian_noise,     ///< its deterministic action plus N(0, σ²), clipped (TD3)
};

template <class A>
concept Agent = requires(A& agent, const A& const_agent, typename A::ActingState& state,
                         const std::vector<float>& observation, Rng& rng, const EpisodeBatch<typename A::Scalar>& batch,
                         const std::filesystem::path& path, long n) {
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
  const_agent.save_checkpoint(path);
  agent.load_checkpoint(path);
};

}  // namespace cosil
