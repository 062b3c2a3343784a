// cosil/train/rollout.hpp — how the training loop acts and what it records (docs/algorithms.md §3.5).
//
// Rollout policies choose the action of a training episode from an Agent's acting state:
//   UniformRandom     the warm-up: uniform over action numbers, or uniform in [-1, 1]^D;
//   StochasticPolicy  the agent's own sampled action (SAC family, COSIL, DAgger);
//   GaussianNoise     the agent's deterministic action plus N(0, σ²) per dimension, clipped to [-1, 1] (TD3).
// Each keeps the agent's acting state consistent with the action actually executed: the memory's next input is
// the previous action that the environment received (the replay stores the same one). The agent's policies also
// act for several environments at once (batch: one batched forward, Agent::act_batch; the rollouts of --envs N).
//
// Labels decide whether the expert is queried: ExpertLabels asks the state expert at every observation,
// the last one included [D1] (COSIL, DAgger and every method with needs_expert); NoLabels never touches the
// environment's state, so SAC and TD3 train on a plain Env.
#pragma once

#include <algorithm>
#include <utility>
#include <vector>

#include "cosil/core/concepts.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/agent.hpp"

namespace cosil::rollout {

/// The warm-up's uniform-random actions. The agent's acting state still records them, so a policy that
/// takes over mid-episode would see a consistent history.
struct UniformRandom {
  template <Agent A, class Observation>
  typename A::Space::Action operator()(A&, typename A::ActingState& state, const Observation&, Rng& rng) const {
    const auto a = A::Space::sample(rng);
    set_previous_action(state, a);
    return a;
  }
};

/// The agent's own stochastic policy: a sample of the categorical or of the tanh-Gaussian.
struct StochasticPolicy {
  template <Agent A, class Observation>
  typename A::Space::Action operator()(A& agent, typename A::ActingState& state, const Observation& o, Rng& rng) const {
    return agent.act(state, o, /*deterministic=*/false, rng);
  }
  /// The actions of environments i = 0 … K−1 (state *states[i], observation *observations[i], stream *rngs[i]).
  template <Agent A, class Observation>
  void batch(A& agent, const std::vector<typename A::ActingState*>& states, const std::vector<const Observation*>& observations,
             const std::vector<Rng*>& rngs, std::vector<typename A::Space::Action>& actions) const {
    agent.act_batch(states, observations, /*deterministic=*/false, rngs, actions);
  }
};

/// TD3's exploration (§2.7): a = clip(π(h) + N(0, σ²), −1, 1), σ = 0.1 by default.
struct GaussianNoise {
  double sigma = 0.1;
  template <Agent A, class Observation>
  typename A::Space::Action operator()(A& agent, typename A::ActingState& state, const Observation& o, Rng& rng) const {
    static_assert(!A::Space::is_discrete, "Gaussian exploration noise needs a continuous action space");
    auto a = agent.act(state, o, /*deterministic=*/true, rng);
    perturb(state, a, rng);
    return a;
  }
  /// The same for K environments: one batched deterministic forward, then each environment's noise from its own
  /// stream, in environment order.
  template <Agent A, class Observation>
  void batch(A& agent, const std::vector<typename A::ActingState*>& states, const std::vector<const Observation*>& observations,
             const std::vector<Rng*>& rngs, std::vector<typename A::Space::Action>& actions) const {
    static_assert(!A::Space::is_discrete, "Gaussian exploration noise needs a continuous action space");
    agent.act_batch(states, observations, /*deterministic=*/true, rngs, actions);
    for (std::size_t i = 0; i < actions.size(); ++i) perturb(*states[i], actions[i], *rngs[i]);
  }

 private:
  template <class State, class Action>
  void perturb(State& state, Action& a, Rng& rng) const {
    for (auto& x : a) x = static_cast<float>(std::clamp(static_cast<double>(x) + sigma * rng.normal(), -1.0, 1.0));
    set_previous_action(state, a);
  }
};

/// The rollout policy an agent declares for its training episodes.
template <Agent A>
auto training_policy(const A& agent) {
  if constexpr (A::exploration == Exploration::gaussian_noise) return GaussianNoise{agent.exploration_noise()};
  else return StochasticPolicy{};
}

/// Queries the state expert μ(s) at every observation (methods with needs_expert).
template <class X>
struct ExpertLabels {
  X expert;
  template <PrivilegedEnv E>
  action_t<E> operator()(const E& env) {
    return expert(env.state());
  }
};

/// No expert: the environment's state is never read; the stored label is a zero action.
struct NoLabels {
  template <Env E>
  action_t<E> operator()(const E&) const {
    return action_t<E>{};
  }
};

}  // namespace cosil::rollout
