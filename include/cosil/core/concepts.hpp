// cosil/core/concepts.hpp — the contracts a user's environment and expert must meet.
//
// An environment is any type that satisfies `Env`; for cross-observability methods (COSIL, DAgger,
// ADV-Off, ...) it must also satisfy `PrivilegedEnv`, i.e. expose the true state that the state expert
// reads. The expert is any callable from that state to an action (`Expert`). A complete example — the
// two-step cue task used in the tests, where a cue shown at t = 0 must be acted on at t = 1:
//
//   struct CueEnv {
//     using ActionSpace = cosil::Discrete<2>;
//     using ObservationSpace = cosil::ObservationSpace<float, 2>;   // [cue, time]
//     using State = int;                                            // the cue, hidden at t = 1
//
//     ObservationSpace::Observation reset(cosil::Rng& rng) {        // all randomness comes from rng
//       cue_ = static_cast<int>(rng.below(2)); t_ = 0;
//       return {cue_ ? 1.0f : -1.0f, 0.0f};
//     }
//     cosil::Step<ObservationSpace::Observation> step(const int& action) {
//       ++t_;
//       const bool last = t_ == 2;                                   // acted on the hidden cue
//       const double r = last ? (action == cue_ ? 1.0 : -1.0) : 0.0;
//       return {{0.0f, float(t_)}, r, /*terminated=*/last, /*truncated=*/false, /*success=*/last && r > 0};
//     }
//     int episode_limit() const { return 2; }
//     State state() const { return cue_; }
//    private:
//     int cue_ = 0, t_ = 0;
//   };
//   static_assert(cosil::PrivilegedEnv<CueEnv>);
//   auto expert = [](const int& cue) { return cue; };                // the fully observable expert
//   static_assert(cosil::Expert<decltype(expert), CueEnv>);
//
// Rules the training loop relies on (docs/domains.md §0):
// * reset(rng) starts an episode; every random draw of the environment comes from `rng` (or from a
//   generator seeded from it), so the same seed gives the same episode.
// * step(action) returns Step{observation, reward, terminated, truncated, success}. `terminated` is a
//   genuine end (no bootstrap); reaching episode_limit() is a truncation (`truncated = true`,
//   `terminated = false`). The training loop also truncates at episode_limit() if the env does not.
// * Continuous actions are in [-1, 1]^D and are clipped by the environment.
// * state() is defined in every state, the terminal one included: the expert is queried at every
//   observation of an episode, its last one too (docs/algorithms.md [D1]).
#pragma once

#include <concepts>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/core/step.hpp"

namespace cosil {

template <class E>
using action_space_t = typename E::ActionSpace;
template <class E>
using action_t = typename E::ActionSpace::Action;
template <class E>
using observation_space_t = typename E::ObservationSpace;
template <class E>
using observation_t = typename E::ObservationSpace::Observation;
template <class E>
using state_t = typename E::State;

/// A partially observable environment: reset with an explicit RNG, step, spaces, episode limit.
template <class E>
concept Env = requires(E& env, const E& const_env, Rng& rng, const action_t<E>& action) {
  requires ActionSpace<action_space_t<E>>;
  typename observation_space_t<E>;
  typename observation_t<E>;
  { env.reset(rng) } -> std::same_as<observation_t<E>>;
  { env.step(action) } -> std::same_as<Step<observation_t<E>>>;
  { const_env.episode_limit() } -> std::convertible_to<int>;
};

/// An environment that also exposes its true (privileged) state, for the state expert.
template <class E>
concept PrivilegedEnv = Env<E> && requires(const E& const_env) {
  typename state_t<E>;
  { const_env.state() } -> std::convertible_to<state_t<E>>;
};

/// A fully observable expert for environment E: maps E's true state to one of E's actions.
template <class X, class E>
concept Expert = PrivilegedEnv<E> && requires(X& expert, const state_t<E>& state) {
  { expert(state) } -> std::convertible_to<action_t<E>>;
};

}  // namespace cosil
