// cosil/learner/acting.hpp — one step of a history policy (docs/algorithms.md §3.5), shared by every method and
// by the deployable cosil::Policy: the actor's memory advances by one observation, its head gives the action.
//
//   categorical        discrete: argmax of the logits (deterministic) or a sample of softmax(logits)
//   squashed Gaussian  continuous: tanh(m) (deterministic) or tanh(m + σ·ε), σ = exp(clamp(ℓ, −20, 2))
//   deterministic tanh TD3: tanh of the output, whatever `deterministic` says (its exploration noise is a
//                      rollout policy's job, cosil/train/rollout.hpp)
// The acting state carries the memory and the previous action (the memory's next input, §3.1), and for continuous
// actions the pre-squash value u of the last action (a = tanh(u)): the on-policy methods' likelihood ratio needs u,
// which cannot be read back from a saturated a (§2.13). act_steps acts for several environments with one batched
// forward (the on-policy rollouts).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <type_traits>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/serialize.hpp"

namespace cosil {

/// The kind of output layer a policy has.
enum class PolicyHead { categorical, squashed_gaussian, deterministic_tanh };

/// The state carried step by step while acting: the memory, the previous action (zero at k = 0) and, continuous
/// actions only, the pre-squash value u of the last action chosen (m + σ·ε when sampled, m when deterministic).
template <class S>
struct ActingState {
  nn::RecurrentState<S> memory;
  nn::Matrix<S> previous_action;
  nn::Matrix<S> sample;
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
  nn::Matrix<S> previous;        // act_steps: the K environments' previous actions
  nn::RecurrentState<S> memory;  // and memories, side by side
};

/// The action of a policy head's outputs `out` (one column): argmax or a categorical sample (discrete), tanh(m) or
/// tanh(m + σ·ε) (continuous), tanh of the output for TD3's head. Continuous: `sample` (|A| × 1) receives u.
template <ActionSpace Space, class Col>
typename Space::Action choose_action(const Col& out, PolicyHead head, bool deterministic, Rng& rng,
                                     nn::Matrix<typename Col::Scalar>& sample) {
  using S = typename Col::Scalar;
  constexpr int dim = Space::size;
  typename Space::Action a{};
  if constexpr (Space::is_discrete) {
    int best = 0;
    if (deterministic) {
      out.maxCoeff(&best);
    } else {
      const S mx = out.maxCoeff();
      double total = 0;
      for (int j = 0; j < dim; ++j) total += std::exp(static_cast<double>(out(j) - mx));
      double u = rng.uniform() * total;
      best = dim - 1;
      for (int j = 0; j < dim; ++j) {
        u -= std::exp(static_cast<double>(out(j) - mx));
        if (u < 0) {
          best = j;
          break;
        }
      }
    }
    a = best;
  } else {
    sample.resize(dim, 1);
    for (int j = 0; j < dim; ++j) {
      S u = out(j);
      if (!deterministic && head == PolicyHead::squashed_gaussian) {
        const S ls = std::clamp(out(dim + j), nn::SquashedGaussian<S>::log_std_min, nn::SquashedGaussian<S>::log_std_max);
        u += std::exp(ls) * static_cast<S>(rng.normal());
      }
      sample(j, 0) = u;
      a[static_cast<std::size_t>(j)] = static_cast<float>(std::tanh(u));
    }
  }
  return a;
}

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
  const auto a = choose_action<Space>(actor.output(ws.actor).col(0), head, deterministic, rng, state.sample);
  set_previous_action(state, a);
  return a;
}

/// One step of `actor` for K environments at once — one batched forward (docs/algorithms.md §2.13, the on-policy
/// rollouts): environment i's acting state `*states[i]`, observation `*observations[i]` and random stream
/// `*rngs[i]`; writes `actions[i]`. Each state advances as act_step would advance it (up to the rounding of a K-wide
/// product instead of a 1-wide one).
template <ActionSpace Space, class S, class Rnn, class Observation>
void act_steps(const Actor<S, Rnn>& actor, PolicyHead head, int observation_size, const std::vector<ActingState<S>*>& states,
               const std::vector<const Observation*>& observations, bool deterministic, const std::vector<Rng*>& rngs,
               std::vector<typename Space::Action>& actions, ActingWorkspace<S, Rnn>& ws) {
  const int K = static_cast<int>(states.size());
  require(K >= 1 && observations.size() == states.size() && rngs.size() == states.size(), "environments stepped together", K,
          "need one state, observation and random stream each");
  const int H = static_cast<int>(states.front()->memory.h.rows()), A = static_cast<int>(states.front()->previous_action.rows());
  const bool cell = states.front()->memory.c.rows() > 0;
  nn::reserve_cols(ws.observation, observation_size, K);
  nn::reserve_cols(ws.previous, A, K);
  ws.memory.h.resize(H, K);
  ws.memory.c.resize(cell ? H : 0, cell ? K : 0);
  for (int i = 0; i < K; ++i) {
    const Observation& o = *observations[static_cast<std::size_t>(i)];
    require(static_cast<int>(o.size()) == observation_size, "observation size", o.size(), "does not match the policy's observation size");
    for (int j = 0; j < observation_size; ++j) ws.observation(j, i) = static_cast<S>(o[static_cast<std::size_t>(j)]);
    const ActingState<S>& st = *states[static_cast<std::size_t>(i)];
    ws.previous.col(i) = st.previous_action.col(0);
    ws.memory.h.col(i) = st.memory.h.col(0);
    if (cell) ws.memory.c.col(i) = st.memory.c.col(0);
  }
  actor.step(ws.previous.leftCols(K), ws.observation.leftCols(K), ws.memory, ws.actor, ws.scratch);
  const auto out = actor.output(ws.actor);
  actions.resize(static_cast<std::size_t>(K));
  for (int i = 0; i < K; ++i) {
    ActingState<S>& st = *states[static_cast<std::size_t>(i)];
    st.memory.h.col(0) = ws.memory.h.col(i);
    if (cell) st.memory.c.col(0) = ws.memory.c.col(i);
    actions[static_cast<std::size_t>(i)] =
        choose_action<Space>(out.col(i), head, deterministic, *rngs[static_cast<std::size_t>(i)], st.sample);
    set_previous_action(st, actions[static_cast<std::size_t>(i)]);
  }
}

/// The acting and deployment half every learner shares — what the training loop, the batched evaluation and the
/// policy files call — written once over the learner's actor. CRTP: a learner derives from
/// `ActorActing<Learner, Space, S>`, befriends it, and has `actor_`, `actor_params_`, `acting_` (an ActingWorkspace),
/// `shape_`, `config_.memory_hidden` and `static constexpr PolicyHead policy_head`.
template <class Derived, ActionSpace Space, class S>
class ActorActing {
 public:
  /// An episode's acting state before its first step: zero memory, zero previous action.
  ActingState<S> initial_state() const { return initial_acting_state<S>(self().config_.memory_hidden, Space::size); }

  /// One step of the history policy: deterministic (argmax / tanh(m), for evaluation and deployment) or sampled
  /// (training rollouts; TD3's head is deterministic either way). Carries the memory and the previous action in
  /// `state`.
  template <class Observation>
  typename Space::Action act(ActingState<S>& state, const Observation& observation, bool deterministic, Rng& rng) {
    Derived& d = self();
    return act_step<Space>(d.actor_, Derived::policy_head, d.shape_.size, state, observation, deterministic, rng, d.acting_);
  }

  /// The same for several environments at once, one batched forward (batched evaluation, the on-policy rollouts): the
  /// action of (*states[i], *observations[i]) with random stream *rngs[i], as act would choose it up to the rounding
  /// of a K-wide product.
  template <class Observation>
  void act_batch(const std::vector<ActingState<S>*>& states, const std::vector<const Observation*>& observations, bool deterministic,
                 const std::vector<Rng*>& rngs, std::vector<typename Space::Action>& actions) {
    Derived& d = self();
    act_steps<Space>(d.actor_, Derived::policy_head, d.shape_.size, states, observations, deterministic, rngs, actions, d.acting_);
  }

  /// The deployable policy: the actor's parameters (cosil parameter file, cosil/nn/serialize.hpp; read back by
  /// cosil::Policy).
  void save_policy(const std::filesystem::path& path) const { nn::save_parameters(path, self().actor_params_); }
  void load_policy(const std::filesystem::path& path) { nn::load_parameters(path, self().actor_params_); }

 private:
  Derived& self() { return static_cast<Derived&>(*this); }
  const Derived& self() const { return static_cast<const Derived&>(*this); }
};

}  // namespace cosil
