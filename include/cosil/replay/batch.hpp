// cosil/replay/batch.hpp — a sampled batch of whole episodes, packed time-major (docs/algorithms.md §1.4).
//
// An episode of T_e transitions has T_e + 1 observation slots k = 0 … T_e. The batch packs the B episodes'
// observation slots with nn::PackedLayout (lengths T_e + 1), so every per-observation tensor (O, Ā, M)
// is a (features × N_obs) matrix of valid slots only. Per-transition tensors (A, R, Dn) have one column per
// valid transition (N_trans = Σ T_e), in the order of the observation slots k = t + 1: transition column c
// belongs to observation column c + B (its next observation, where the bootstrap is read [D1]) and to
// observation column now[c] (its own observation, where the prediction and the actor loss are read).
// No mask is needed: padded slots do not exist.
#pragma once

#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/nn/packed.hpp"
#include "cosil/nn/types.hpp"

namespace cosil {

template <class S>
struct EpisodeBatch {
  nn::PackedLayout layout;  ///< over observation slots (lengths T_e + 1)
  nn::Matrix<S> observations;   ///< O (obs × N_obs), as floats
  nn::Matrix<S> previous_actions;  ///< Ā (|A| × N_obs): 0 at k = 0, a_{k-1} (one-hot if discrete) after
  nn::Matrix<S> expert_actions;    ///< M (|A| × N_obs): μ(s_k) (one-hot if discrete) [D1]
  std::vector<int> expert_index;   ///< discrete: a*_k per observation column
  nn::Matrix<S> actions;        ///< A (|A| × N_trans): a_t (one-hot if discrete)
  std::vector<int> action_index;   ///< discrete: a_t per transition column
  nn::Matrix<S> rewards;        ///< R (1 × N_trans)
  nn::Matrix<S> terminals;      ///< Dn (1 × N_trans): 1 only for a genuine termination
  nn::Matrix<S> states;         ///< Σ (|s| × N_obs): the true state's features, for an asymmetric critic (0 rows: none)
  nn::Matrix<S> behaviour;      ///< U (|A| × N_trans): pre-squash samples u_t, a_t = tanh(u_t) (on-policy, continuous; 0 rows: none)
  std::vector<int> now;         ///< observation column of transition column c (slot t of its episode)
  int observation_slots = 0;    ///< N_obs
  int transitions = 0;          ///< N_trans
  int episodes() const { return layout.sequences(); }
  /// observation column of the next observation of transition column c
  int next(int c) const { return c + layout.batch_size(0); }
};

/// Packs the episodes of `in` ranked `ranks` (positions in in.layout's sorted order, each at most once) into `out`,
/// a batch of its own; `transition_of[c]` = the transition column of `in` that out's transition column c came
/// from (to carry per-transition data along). PPO's minibatches of whole episodes (cosil/learner/ppo.hpp).
template <class S>
void gather_episodes(const EpisodeBatch<S>& in, const std::vector<int>& ranks, EpisodeBatch<S>& out,
                     std::vector<int>& transition_of, std::vector<int>& lengths) {
  require(!ranks.empty(), "episodes to gather", 0, "must be >= 1");
  lengths.resize(ranks.size());
  for (std::size_t i = 0; i < ranks.size(); ++i) {
    require(ranks[i] >= 0 && ranks[i] < in.layout.sequences(), "episode rank", ranks[i], "is not in the batch");
    lengths[i] = in.layout.sorted_length(ranks[i]);
  }
  out.layout.assign(lengths);
  const int B_in = in.layout.batch_size(0), B = out.layout.batch_size(0);
  const int n_obs = out.layout.total(), n_trans = n_obs - B;
  out.observation_slots = n_obs;
  out.transitions = n_trans;
  const auto rows = [](const nn::Matrix<S>& m) { return m.rows(); };
  nn::reserve_cols(out.observations, rows(in.observations), n_obs);
  nn::reserve_cols(out.previous_actions, rows(in.previous_actions), n_obs);
  nn::reserve_cols(out.expert_actions, rows(in.expert_actions), n_obs);
  nn::reserve_cols(out.states, rows(in.states), n_obs);
  nn::reserve_cols(out.actions, rows(in.actions), n_trans);
  nn::reserve_cols(out.rewards, 1, n_trans);
  nn::reserve_cols(out.terminals, 1, n_trans);
  nn::reserve_cols(out.behaviour, rows(in.behaviour), n_trans);
  out.now.resize(static_cast<std::size_t>(n_trans));
  transition_of.resize(static_cast<std::size_t>(n_trans));
  const bool discrete = !in.expert_index.empty();
  out.expert_index.resize(discrete ? static_cast<std::size_t>(n_obs) : 0);
  out.action_index.resize(discrete ? static_cast<std::size_t>(n_trans) : 0);
  for (int r = 0; r < out.layout.sequences(); ++r) {
    const int from = ranks[static_cast<std::size_t>(out.layout.original(r))], L = out.layout.sorted_length(r);
    for (int k = 0; k < L; ++k) {
      const int o = out.layout.column(k, r), i = in.layout.column(k, from);
      out.observations.col(o) = in.observations.col(i);
      out.previous_actions.col(o) = in.previous_actions.col(i);
      out.expert_actions.col(o) = in.expert_actions.col(i);
      if (out.states.rows() > 0) out.states.col(o) = in.states.col(i);
      if (discrete) out.expert_index[static_cast<std::size_t>(o)] = in.expert_index[static_cast<std::size_t>(i)];
    }
    for (int t = 0; t + 1 < L; ++t) {
      const int c = out.layout.column(t + 1, r) - B, ci = in.layout.column(t + 1, from) - B_in;
      out.now[static_cast<std::size_t>(c)] = out.layout.column(t, r);
      transition_of[static_cast<std::size_t>(c)] = ci;
      out.actions.col(c) = in.actions.col(ci);
      out.rewards(0, c) = in.rewards(0, ci);
      out.terminals(0, c) = in.terminals(0, ci);
      if (out.behaviour.rows() > 0) out.behaviour.col(c) = in.behaviour.col(ci);
      if (discrete) out.action_index[static_cast<std::size_t>(c)] = in.action_index[static_cast<std::size_t>(ci)];
    }
  }
}

}  // namespace cosil
