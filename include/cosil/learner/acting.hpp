// cosil/learner/acting.hpp — one step of a history policy (docs/algorithms.md §3.5), shared by every method and
// by the deployable cosil::Policy: the actor's memory advances by one observation, its head gives the action.
//
//   categorical        discrete: argmax of the logits (deterministic) or a sample of softmax(logits)
//   squashed Gaussian  continuous: tanh(m) (deterministic) or tanh(m + σ·ε), σ = exp(clamp(ℓ, −20, 2))
//   deterministic tanh TD3: tanh of the output, whatever `deterministic` says (its exploration noise is a
//                      rollout policy's job, cosil/train/rollout.hpp)
// The acting state carries the memory and the previous action (the memory's next input, §3.1).
#pragma once

#include <algorithm>
#include <cmath>
#include <type_traits>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/nn/heads.hpp"

namespace cosil {

/// The kind of output layer a policy has.
enum class PolicyHead { categorical, squashed_gaussian, deterministic_tanh };

/// The state carried step by step while acting: the memory and the previous action (zero at k = 0).
template <class S>
struct ActingState {
  nn::RecurrentState<S> memory;
  nn::Matrix<S> previous_action;
};

template <class S>
ActingState<S> initial_acting_state(int memory_hidden, int action_dim) {
  ActingState<S> s;
  s.memory.reset(memory_hidden, 1);
  s.previous_action = nn::Matrix<S>::Zero(action_dim, 1);
  return s;
}

/// Records `action` as the previous action of an acting state (one-hot for discrete actions).
template <class S, class Action>
void set_previous_action(ActingState<S>& state, const Action& action) {
  if constexpr (std::is_integral_v<Action>) {
    state.previous_action.setZero();
    state.previous_action(action, 0) = S(1);
  } else {
    for (std::size_t j = 0; j < action.size(); ++j) state.previous_action(static_cast<nn::Index>(j), 0) = static_cast<S>(action[j]);
  }
}

/// Workspaces of one acting step, sized on the first call (no allocation afterwards).
template <class S, class Rnn>
struct ActingWorkspace {
  ActorWorkspace<S, Rnn> actor;
  nn::Matrix<S> observation, scratch;
};

/// One step of `actor` on `observation` (any indexable sequence of numbers): advances `state`, returns the
/// action and records it as the previous action.
template <ActionSpace Space, class S, class Rnn, class Observation>
typename Space::Action act_step(const Actor<S, Rnn>& actor, PolicyHead head, int observation_size, ActingState<S>& state,
                                const Observation& observation, bool deterministic, Rng& rng, ActingWorkspace<S, Rnn>& ws) {
  require(static_cast<int>(observation.size()) == observation_size, "observation size", observation.size(),
          "does not match the policy's observation size");
  nn::reserve_cols(ws.observation, observation_size, 1);
  for (int j = 0; j < observation_size; ++j) ws.observation(j, 0) = static_cast<S>(observation[static_cast<std::size_t>(j)]);
  actor.step(state.previous_action, ws.observation.leftCols(1), state.memory, ws.actor, ws.scratch);
  const auto out = actor.output(ws.actor);
  constexpr int dim = Space::size;
  typename Space::Action a{};
  if constexpr (Space::is_discrete) {
    int best = 0;
    if (deterministic) {
      out.col(0).maxCoeff(&best);
    } else {
      const S mx = out.col(0).maxCoeff();
      double total = 0;
      for (int j = 0; j < dim; ++j) total += std::exp(static_cast<double>(out(j, 0) - mx));
      double u = rng.uniform() * total;
      best = dim - 1;
      for (int j = 0; j < dim; ++j) {
        u -= std::exp(static_cast<double>(out(j, 0) - mx));
        if (u < 0) {
          best = j;
          break;
        }
      }
    }
    a = best;
  } else {
    for (int j = 0; j < dim; ++j) {
      S u = out(j, 0);
      if (!deterministic && head == PolicyHead::squashed_gaussian) {
        const S ls = std::clamp(out(dim + j, 0), nn::SquashedGaussian<S>::log_std_min, nn::SquashedGaussian<S>::log_std_max);
        u += std::exp(ls) * static_cast<S>(rng.normal());
      }
      a[static_cast<std::size_t>(j)] = static_cast<float>(std::tanh(u));
    }
  }
  set_previous_action(state, a);
  return a;
}

}  // namespace cosil
