// cosil/nn/heads.hpp — the policy output distributions (docs/algorithms.md §2.3, §2.6, §3.1).
//
// Both heads are pure functions of the output layer's activations, one column per history, with an explicit
// backward: the learner computes the loss's gradient w.r.t. what the head produced (the sampled action, its
// log-probability, the deterministic action, the probabilities) and the head turns it into gradients
// w.r.t. its inputs (mean and log-std, or logits).
#pragma once

#include <algorithm>
#include <cmath>

#include "cosil/core/rng.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// The tanh-squashed Gaussian of SAC (docs/algorithms.md §2.3, §2.6):
///   σ = exp(clamp(ℓ, −20, 2)),  u = m + σ ⊙ ε (ε ~ N(0, I)),  ã = tanh(u)  (reparameterised),
///   log π(ã | h) = Σ_j [ log N(u_j; m_j, σ_j) − log(1 − ã_j² + 1e-6) ],   deterministic action tanh(m).
template <class S>
struct SquashedGaussian {
  static constexpr S log_std_min = S(-20), log_std_max = S(2), tanh_epsilon = S(1e-6);

  Matrix<S> epsilon, std, action, deterministic, log_prob;  // (|A| × N) except log_prob (1 × N)
  Index columns = 0;

  void reserve(Index dim, Index n) {
    reserve_cols(epsilon, dim, n);
    reserve_cols(std, dim, n);
    reserve_cols(action, dim, n);
    reserve_cols(deterministic, dim, n);
    reserve_cols(log_prob, 1, n);
  }

  /// Draws ε from `rng` (column by column, dimension by dimension), then computes the sample.
  void sample_noise(Index dim, Index n, Rng& rng) {
    reserve(dim, n);
    for (Index c = 0; c < n; ++c)
      for (Index j = 0; j < dim; ++j) epsilon(j, c) = static_cast<S>(rng.normal());
  }

  /// Forward with the noise already in `epsilon` (sample_noise, or set by hand for a check).
  void forward(const ConstRef<S>& mean, const ConstRef<S>& log_std) {
    const Index dim = mean.rows(), n = mean.cols();
    require_shape(log_std, dim, n, "log-std");
    reserve(dim, n);
    columns = n;
    const S half_log_2pi = S(0.5) * std::log(S(2) * S(M_PI));
    for (Index c = 0; c < n; ++c) {
      S lp = 0;
      for (Index j = 0; j < dim; ++j) {
        const S ls = std::clamp(log_std(j, c), log_std_min, log_std_max);
        const S sd = std::exp(ls);
        const S e = epsilon(j, c);
        const S a = std::tanh(mean(j, c) + sd * e);
        std(j, c) = sd;
        action(j, c) = a;
        deterministic(j, c) = std::tanh(mean(j, c));
        lp += -S(0.5) * e * e - ls - half_log_2pi - std::log(S(1) - a * a + tanh_epsilon);
      }
      log_prob(0, c) = lp;
    }
  }

  /// Given ∂L/∂ã (d_action, |A| × N), ∂L/∂log π (d_log_prob, 1 × N) and ∂L/∂tanh(m) (d_deterministic,
  /// |A| × N) — each may be an empty (0-column) matrix when the loss does not use it — writes ∂L/∂m and ∂L/∂ℓ.
  /// As torch.clamp, ℓ outside [−20, 2] gets no gradient.
  void backward(const ConstRef<S>& mean, const ConstRef<S>& log_std, const ConstRef<S>& d_action,
                const ConstRef<S>& d_log_prob, const ConstRef<S>& d_deterministic, MutRef<S> d_mean,
                MutRef<S> d_log_std) const {
    const Index dim = mean.rows(), n = columns;
    const bool use_action = d_action.cols() > 0, use_lp = d_log_prob.cols() > 0, use_det = d_deterministic.cols() > 0;
    if (use_action) require_shape(d_action, dim, n, "gradient w.r.t. the sampled action");
    if (use_lp) require_shape(d_log_prob, 1, n, "gradient w.r.t. the log-probability");
    if (use_det) require_shape(d_deterministic, dim, n, "gradient w.r.t. the deterministic action");
    for (Index c = 0; c < n; ++c) {
      const S dlp = use_lp ? d_log_prob(0, c) : S(0);
      for (Index j = 0; j < dim; ++j) {
        const S a = action(j, c), one_minus_a2 = S(1) - a * a;
        // ∂ã/∂u = 1 − ã²;  ∂(−log(1 − ã² + 1e-6))/∂u = 2ã(1 − ã²)/(1 − ã² + 1e-6)
        S du = dlp * S(2) * a * one_minus_a2 / (one_minus_a2 + tanh_epsilon);
        if (use_action) du += d_action(j, c) * one_minus_a2;
        S dm = du;
        if (use_det) {
          const S td = deterministic(j, c);
          dm += d_deterministic(j, c) * (S(1) - td * td);
        }
        d_mean(j, c) = dm;
        // u = m + exp(ℓ)·ε and log N(u; m, σ) = −ε²/2 − ℓ − ½log 2π with ε fixed: ∂/∂ℓ = du·σε − dlp.
        const S ls = log_std(j, c);
        const bool inside = ls >= log_std_min && ls <= log_std_max;
        d_log_std(j, c) = inside ? du * std(j, c) * epsilon(j, c) - dlp : S(0);
      }
    }
  }
};

/// The categorical policy of discrete SAC / COSIL: π = softmax(z), log π = log(max(π, 1e-8)).
template <class S>
struct Categorical {
  static constexpr S probability_floor = S(1e-8);

  Matrix<S> probs, log_probs;  // (|A| × N)
  Index columns = 0;

  void forward(const ConstRef<S>& logits) {
    const Index k = logits.rows(), n = logits.cols();
    reserve_cols(probs, k, n);
    reserve_cols(log_probs, k, n);
    columns = n;
    for (Index c = 0; c < n; ++c) {
      const S mx = logits.col(c).maxCoeff();
      S sum = 0;
      for (Index a = 0; a < k; ++a) sum += (probs(a, c) = std::exp(logits(a, c) - mx));
      for (Index a = 0; a < k; ++a) {
        probs(a, c) /= sum;
        log_probs(a, c) = std::log(std::max(probs(a, c), probability_floor));
      }
    }
  }

  /// Given ∂L/∂π and ∂L/∂log π (|A| × N each; either may be an empty matrix), writes ∂L/∂z. As torch.clamp,
  /// the floor passes gradient only where π ≥ 1e-8.
  void backward(const ConstRef<S>& d_probs, const ConstRef<S>& d_log_probs, MutRef<S> d_logits) const {
    const Index k = probs.rows(), n = columns;
    const bool use_p = d_probs.cols() > 0, use_lp = d_log_probs.cols() > 0;
    if (use_p) require_shape(d_probs, k, n, "gradient w.r.t. the probabilities");
    if (use_lp) require_shape(d_log_probs, k, n, "gradient w.r.t. the log-probabilities");
    for (Index c = 0; c < n; ++c) {
      S dot = 0;
      for (Index a = 0; a < k; ++a) {
        const S p = probs(a, c);
        S g = use_p ? d_probs(a, c) : S(0);
        if (use_lp && p >= probability_floor) g += d_log_probs(a, c) / p;
        d_logits(a, c) = g;  // ∂L/∂π (total), turned into ∂L/∂z below
        dot += p * g;
      }
      for (Index a = 0; a < k; ++a) d_logits(a, c) = probs(a, c) * (d_logits(a, c) - dot);
    }
  }
};

}  // namespace cosil::nn
