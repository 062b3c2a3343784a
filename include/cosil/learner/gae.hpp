// cosil/learner/gae.hpp — generalised advantage estimation, GAE(λ) (Schulman et al. 2016), over the whole
// episodes of an on-policy batch (docs/algorithms.md §2.13).
//
// For transition t of an episode, with V_k the value at observation slot k:
//   δ_t = r_t + γ (1 − d_t) V_{t+1} − V_t
//   Â_t = δ_t + γ λ (1 − d_t) Â_{t+1},      Â_T = 0 (nothing after the episode's last transition)
//   R_t = Â_t + V_t                         (the value target)
// d_t is 1 only for a genuine termination. A truncated episode (the limit, or the environment's own truncation)
// has d = 0 at its last transition, so its δ bootstraps from the value of its final observation V_T — the
// state after truncation is not terminal — while the recursion still stops there (Â_T = 0: the rollout holds
// no later rewards of that episode).
#pragma once

#include "cosil/core/error.hpp"
#include "cosil/nn/types.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// Â and R (1 × N_trans, in the batch's transition order) from the values at every observation slot
/// (`values`, 1 × N_obs).
template <class S>
void generalized_advantages(const EpisodeBatch<S>& b, const nn::ConstRef<S>& values, double gamma, double lambda,
                            nn::Matrix<S>& advantages, nn::Matrix<S>& returns) {
  require(values.cols() >= b.observation_slots, "value columns", values.cols(), "fewer than the batch's observation slots");
  require(gamma >= 0 && gamma <= 1, "gamma", gamma, "must be in [0, 1]");
  require(lambda >= 0 && lambda <= 1, "gae_lambda", lambda, "must be in [0, 1]");
  nn::reserve_cols(advantages, 1, b.transitions);
  nn::reserve_cols(returns, 1, b.transitions);
  const int B = b.layout.batch_size(0);
  for (int r = 0; r < b.layout.sequences(); ++r) {
    const int T = b.layout.sorted_length(r) - 1;  // transitions of the episode ranked r
    double next_advantage = 0;                    // Â_{t+1}, 0 after the last transition
    for (int t = T - 1; t >= 0; --t) {
      const int c = b.layout.column(t + 1, r) - B;  // transition column; its observations are now[c] and c + B
      const double live = 1.0 - static_cast<double>(b.terminals(0, c));
      const double v = static_cast<double>(values(0, b.now[static_cast<std::size_t>(c)]));
      const double delta = static_cast<double>(b.rewards(0, c)) + gamma * live * static_cast<double>(values(0, c + B)) - v;
      next_advantage = delta + gamma * lambda * live * next_advantage;
      advantages(0, c) = static_cast<S>(next_advantage);
      returns(0, c) = static_cast<S>(next_advantage + v);
    }
  }
}

}  // namespace cosil
