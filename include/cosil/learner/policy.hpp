// cosil/learner/policy.hpp — Policy<ActionSpace, Memory>: a trained actor alone, for deployment.
//
//   auto policy = cosil::Policy<cosil::Box<1>, cosil::memory::Lstm<128>>::load<CarFlag::ObservationSpace>("run/policy.cosil");
//   policy.reset();                                  // at the start of every episode
//   while (running) action = policy.step(observation);  // deterministic, allocation-free after the first call
//
// It reads the `policy.cosil` that any method's save_policy writes (COSIL, SAC, TD3, DAgger, …): no critic, no
// optimiser, no replay. The network is rebuilt from the file itself — the embedding and MLP widths and the
// output layer are read from the tensors' shapes — so only the observation shape, the action space and the
// memory are compile-time choices, and each is checked against the file with an error that names the mismatch
// (a file of another action space, memory, width or scalar type is refused before anything is loaded).
// Deterministic actions (docs/algorithms.md §3.5): argmax of the logits; tanh(m) of a squashed Gaussian;
// tanh of TD3's output. sample() draws from the policy instead (the training rollouts' acting).
#pragma once

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/serialize.hpp"

namespace cosil {

/// @tparam ActionSpaceT  Discrete<N> or Box<D>, as trained
/// @tparam MemoryT       as trained: memory::Lstm<H> (default), memory::Gru<H> or memory::None
/// @tparam S             float (default) or double: the scalar type of the file
template <ActionSpace ActionSpaceT, memory::Memory MemoryT = memory::Lstm<128>, class S = float>
class Policy {
 public:
  using Space = ActionSpaceT;
  using Memory = MemoryT;
  using Action = typename ActionSpaceT::Action;
  using Rnn = typename MemoryT::template Layer<S>;
  using Scalar = S;
  using State = ActingState<S>;
  static constexpr int action_dim = ActionSpaceT::size;

  /// Loads `path` (a policy.cosil) for observations of `shape`.
  static Policy load(const std::filesystem::path& path, const ObservationShape& shape) {
    return load(io::read_all(path), path.string(), shape);
  }
  /// The same from the file's bytes (a policy embedded in a program, or received over a link); `what` names it
  /// in errors.
  static Policy load(std::span<const unsigned char> bytes, const std::string& what, const ObservationShape& shape) {
    const auto info = nn::inspect_parameters(bytes, what);
    if (info.scalar_size != sizeof(S))
      throw IoError(what + ": holds " + (info.scalar_size == 4 ? "float32" : "float64") + " values, this Policy is " +
                    (sizeof(S) == 4 ? "float32" : "float64"));
    Policy p;
    p.shape_ = shape;
    LearnerConfig cfg;
    const auto* out = require_tensor(info, "actor.mlp.2.weight", what, "the actor's output layer");
    const auto* hidden = require_tensor(info, "actor.mlp.0.weight", what, "the actor's first layer");
    cfg.mlp_hidden = static_cast<int>(hidden->rows);
    if (!shape.is_image()) cfg.observation_embedding = static_cast<int>(require_tensor(info, "actor.shortcut.0.weight", what, "the shortcut")->rows);
    else if (shape.image == nn::ImageShape{84, 84, 3})  // the pixel CNN's width (the Minigrid CNN's is fixed)
      cfg.observation_embedding = static_cast<int>(require_tensor(info, "actor.shortcut.linear.weight", what, "the shortcut CNN's linear layer")->rows);
    const auto* memory = info.find("actor.history.memory.weight_hh_l0");
    if constexpr (MemoryT::markovian) {
      if (memory != nullptr)
        throw IoError(what + ": holds a recurrent policy (actor.history.memory.weight_hh_l0 is " + shape_text(*memory) +
                      "), this Policy has memory 'none'");
    } else {
      constexpr int gates = std::is_same_v<Rnn, nn::Lstm<S>> ? 4 : 3;
      if (memory == nullptr)
        throw IoError(what + ": holds a policy without memory (Markovian), this Policy has memory '" + std::string(MemoryT::name) + "'");
      if (memory->cols != MemoryT::hidden || memory->rows != gates * MemoryT::hidden)
        throw IoError(what + ": its memory's recurrent weight is " + shape_text(*memory) + ", this Policy's " + MemoryT::name + "(" +
                      std::to_string(MemoryT::hidden) + ") has " + std::to_string(gates * MemoryT::hidden) + "x" +
                      std::to_string(MemoryT::hidden) + " (another memory type or width)");
      const auto* action = require_tensor(info, "actor.history.action_embedder.0.weight", what, "the action embedder");
      if (action->cols != action_dim)
        throw IoError(what + ": its action embedder takes " + std::to_string(action->cols) + " action inputs, this Policy's action space has " +
                      std::to_string(action_dim));
      cfg.action_embedding = static_cast<int>(action->rows);
    }
    cfg.memory_hidden = MemoryT::hidden;
    if constexpr (ActionSpaceT::is_discrete) {
      if (out->rows != action_dim)
        throw IoError(what + ": its output layer has " + std::to_string(out->rows) + " outputs, this Policy's Discrete<" +
                      std::to_string(action_dim) + "> needs " + std::to_string(action_dim) + " logits");
      p.head_ = PolicyHead::categorical;
    } else {
      if (out->rows == 2 * action_dim) p.head_ = PolicyHead::squashed_gaussian;
      else if (out->rows == action_dim) p.head_ = PolicyHead::deterministic_tanh;
      else
        throw IoError(what + ": its output layer has " + std::to_string(out->rows) + " outputs, this Policy's Box<" + std::to_string(action_dim) +
                      "> needs " + std::to_string(2 * action_dim) + " (mean and log-std) or " + std::to_string(action_dim) + " (TD3)");
    }
    // The widths come from the file: before any network is built they must agree with the number of values it
    // holds (every weight matrix of a valid file is there in full), so a corrupt file cannot make it allocate
    // more than its own size.
    std::uint64_t values = 0;
    for (const auto& t : info.tensors) values += static_cast<std::uint64_t>(t.rows) * static_cast<std::uint64_t>(t.cols);
    const auto gates = static_cast<std::uint64_t>(std::max(1, MemoryT::hidden) * (std::is_same_v<Rnn, nn::Lstm<S>> ? 4 : 3));
    const auto h = static_cast<std::uint64_t>(cfg.mlp_hidden), e = static_cast<std::uint64_t>(std::max(cfg.observation_embedding, 1)),
               a = static_cast<std::uint64_t>(std::max(cfg.action_embedding, 1)), o = static_cast<std::uint64_t>(out->rows);
    if (h == 0 || o == 0 || h * h > values || h * e > values || h * o > values || (!MemoryT::markovian && gates * (e + a) > values))
      throw IoError(what + ": its widths (hidden " + std::to_string(h) + ", embeddings " + std::to_string(e) + " and " + std::to_string(a) +
                    ", outputs " + std::to_string(o) + ") do not fit the " + std::to_string(values) + " values it holds (corrupt)");
    Rng unused(0);
    p.actor_ = Actor<S, Rnn>(shape, action_dim, static_cast<int>(out->rows), cfg, unused);
    const auto list = nn::parameters_of<S>(p.actor_, "actor");
    nn::decode_parameters(bytes, info, list, what);  // every name and shape checked, names the first mismatch
    p.reset();
    return p;
  }

  template <class ObservationSpaceT>
  static Policy load(const std::filesystem::path& path) {
    return load(path, ObservationShape::of<ObservationSpaceT>());
  }
  template <class ObservationSpaceT>
  static Policy load(std::span<const unsigned char> bytes, const std::string& what) {
    return load(bytes, what, ObservationShape::of<ObservationSpaceT>());
  }

  PolicyHead head() const { return head_; }
  const ObservationShape& observation_shape() const { return shape_; }

  /// Deployment with the policy's own carried state: reset() at every episode start, then step() per observation;
/// neither allocates after the first episode.
  void reset() {
    if (state_.previous_action.size() == 0) state_ = initial_state();
    state_.memory.h.setZero();  // in place: no allocation after the first episode
    state_.memory.c.setZero();
    state_.previous_action.setZero();
  }
  template <class Observation>
  Action step(const Observation& observation) {
    return act(state_, observation);
  }

  /// The same with an explicit state (several episodes at once, or evaluation).
  State initial_state() const { return initial_acting_state<S>(MemoryT::hidden, action_dim); }
  template <class Observation>
  Action act(State& state, const Observation& observation) {
    return act_step<ActionSpaceT>(actor_, head_, shape_.size, state, observation, /*deterministic=*/true, unused_rng_, acting_);
  }
  /// K episodes at once (K robots, batched evaluation): one batched forward gives the action of each
  /// (*states[i], *observations[i]) — act's action up to the rounding of a K-wide product.
  template <class Observation>
  void act_batch(const std::vector<State*>& states, const std::vector<const Observation*>& observations, std::vector<Action>& actions) {
    unused_rngs_.assign(states.size(), &unused_rng_);
    act_steps<ActionSpaceT>(actor_, head_, shape_.size, states, observations, /*deterministic=*/true, unused_rngs_, actions, acting_);
  }

  /// A sample of the policy instead of its deterministic action: softmax(logits), or tanh(m + σ·ε) with ε drawn
  /// from `rng` — the policy the training rollouts act with (§3.5), for evaluating the stochastic policy
  /// (cosil::Acting::sampled). TD3's policy has no distribution: its sample is its deterministic action.
  template <class Observation>
  Action sample(State& state, const Observation& observation, Rng& rng) {
    return act_step<ActionSpaceT>(actor_, head_, shape_.size, state, observation, /*deterministic=*/false, rng, acting_);
  }
  /// K samples at once, episode i drawing from *rngs[i] — sample's action for each, up to the rounding of a
  /// K-wide product.
  template <class Observation>
  void sample_batch(const std::vector<State*>& states, const std::vector<const Observation*>& observations, const std::vector<Rng*>& rngs,
                    std::vector<Action>& actions) {
    act_steps<ActionSpaceT>(actor_, head_, shape_.size, states, observations, /*deterministic=*/false, rngs, actions, acting_);
  }

 private:
  Policy() = default;
  static std::string shape_text(const nn::TensorInfo& t) { return std::to_string(t.rows) + "x" + std::to_string(t.cols); }
  static const nn::TensorInfo* require_tensor(const nn::ParameterFileInfo& info, const std::string& name, const std::string& what,
                                              const char* role) {
    const auto* t = info.find(name);
    if (t == nullptr) throw IoError(what + ": no tensor '" + name + "' (" + role + "): not a policy file written by save_policy");
    return t;
  }

  ObservationShape shape_;
  PolicyHead head_ = PolicyHead::categorical;
  Actor<S, Rnn> actor_;
  State state_;
  ActingWorkspace<S, Rnn> acting_;
  Rng unused_rng_{0};  // deterministic acting draws nothing
  std::vector<Rng*> unused_rngs_;
};

}  // namespace cosil
