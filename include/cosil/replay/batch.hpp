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
  std::vector<int> now;         ///< observation column of transition column c (slot t of its episode)
  int observation_slots = 0;    ///< N_obs
  int transitions = 0;          ///< N_trans
  int episodes() const { return layout.sequences(); }
  /// observation column of the next observation of transition column c
  int next(int c) const { return c + layout.batch_size(0); }
};

}  // namespace cosil
