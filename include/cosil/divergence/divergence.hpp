// cosil/divergence/divergence.hpp — the regulariser R_k of the soft actor-critic family (docs/algorithms.md §2.1).
//
// COSIL replaces SAC's entropy bonus by a divergence D(μ_k, π_k) to the state expert. With R_k in place of
// the usual log π, every method of the family has the same shape (§2.2, §2.3, §2.5, §2.6):
//   soft value   V̄_k = E_π[min_i Q̄_i(h_k, ·)] − α·R_k            actor loss  ⟨E_π[−min_i Q_i(h_t, ·)] + α·R_t⟩
// and the α statistic is ⟨R⟩: COSIL tunes α towards ⟨D⟩ = D̄, SAC towards ⟨H⟩ = −⟨R⟩ = H̄ (§1.6).
//
// Each policy gives R for one history (one column of the policy head's outputs) and its gradient w.r.t.
// those outputs. Discrete: π, log π and the expert's action number a*. Continuous: the deterministic action
// tanh(m), the sample's log-probability and the expert's action μ.
#pragma once

#include <cmath>

#include "cosil/nn/types.hpp"

namespace cosil {

/// Cross-entropy to the one-hot expert, −log π(a*) (discrete COSIL, the default [D4]); nats.
struct CrossEntropy {
  static constexpr bool discrete = true, uses_expert = true;
  static constexpr const char* name = "cross-entropy";
  template <class S, class P, class L>
  static S value(const P& /*probs*/, const L& log_probs, int expert) {
    return -log_probs(expert);
  }
  /// adds scale·∂R/∂π to d_probs and scale·∂R/∂log π to d_log_probs
  template <class S, class P, class L, class Out>
  static void gradient(const P&, const L&, int expert, S scale, Out&& /*d_probs*/, Out&& d_log_probs) {
    d_log_probs(expert) -= scale;
  }
};

/// KL(μ ‖ π) = Σ_a μ(a)(log μ(a) − log π(a)). The library's experts are deterministic (one-hot μ), where it
/// equals the cross-entropy [D4]; it is provided under its own name for configurations that say KL.
struct Kl : CrossEntropy {
  static constexpr const char* name = "kl";
};

/// Total variation max_a |μ(a) − π(a)| = 1 − π(a*) for a one-hot expert [D4]; probability units.
struct TotalVariation {
  static constexpr bool discrete = true, uses_expert = true;
  static constexpr const char* name = "total-variation";
  template <class S, class P, class L>
  static S value(const P& probs, const L&, int expert) {
    return S(1) - probs(expert);
  }
  template <class S, class P, class L, class Out>
  static void gradient(const P&, const L&, int expert, S scale, Out&& d_probs, Out&&) {
    d_probs(expert) -= scale;
  }
};

/// Squared distance (1/|A|) Σ_j (μ_j − tanh(m_j))² between the expert's action and the policy's
/// deterministic action (continuous COSIL [D2]); squared action units, range [0, 4].
struct SquaredDistance {
  static constexpr bool discrete = false, uses_expert = true;
  static constexpr const char* name = "squared-distance";
  template <class S, class A, class E>
  static S value(const A& deterministic, S /*log_prob*/, const E& expert) {
    return (expert - deterministic).squaredNorm() / static_cast<S>(deterministic.size());
  }
  /// adds scale·∂R/∂tanh(m) to d_deterministic and scale·∂R/∂log π to d_log_prob
  template <class S, class A, class E, class Out>
  static void gradient(const A& deterministic, S, const E& expert, S scale, Out&& d_deterministic, S& /*d_log_prob*/) {
    d_deterministic += (S(-2) * scale / static_cast<S>(deterministic.size())) * (expert - deterministic);
  }
};

/// Plain SAC: R = log π (continuous: of the sample; discrete: Σ_a π log π), i.e. minus the entropy; the
/// expert is not used (§2.5, §2.6).
struct Entropy {
  static constexpr bool uses_expert = false;
  static constexpr const char* name = "entropy";
  // discrete
  template <class S, class P, class L>
  static S value(const P& probs, const L& log_probs, int) {
    return (probs.array() * log_probs.array()).sum();
  }
  template <class S, class P, class L, class Out>
  static void gradient(const P& probs, const L& log_probs, int, S scale, Out&& d_probs, Out&& d_log_probs) {
    d_probs += scale * log_probs;
    d_log_probs += scale * probs;
  }
  // continuous
  template <class S, class A, class E>
  static S value(const A&, S log_prob, const E&) {
    return log_prob;
  }
  template <class S, class A, class E, class Out>
  static void gradient(const A&, S, const E&, S scale, Out&&, S& d_log_prob) {
    d_log_prob += scale;
  }
};

template <class D>
concept Divergence = requires { D::uses_expert; D::name; };

}  // namespace cosil
