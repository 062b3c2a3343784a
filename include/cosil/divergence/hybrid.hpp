// cosil/divergence/hybrid.hpp — the imitation + RL hybrids the paper compares COSIL against, as divergence
// policies of the soft actor-critic family (docs/algorithms.md §2.9–§2.11):
//
//   using BcSac  = cosil::Learner<cosil::BcPlusSac<cosil::CrossEntropy>, cosil::Discrete<3>>;   // BC+SAC-D
//   using Bc2Sac = cosil::Learner<cosil::BcThenSac<cosil::SquaredDistance>, cosil::Box<1>>;     // BC2SAC
//   using AdvOff = cosil::Learner<cosil::Advisor<cosil::SquaredDistance>, cosil::Box<1>>;       // ADV-Off
//
// All three keep SAC's entropy regulariser in the critic target and in the RL part of the actor loss, and tune α
// towards the target entropy H̄ as SAC does; the wrapped divergence D is the imitation loss d_t = D(μ_t, π_t),
// masked and aligned [D5]. The learner's actor loss is, per valid transition t,
//   L_t = c_t · ℓ^RL_t + w_t · d_t (+ d_aux,t for ADV-Off),   ℓ^RL_t = E_π[−min_i Q_i(h_t, ·)] + α·log π_t,
// averaged over the batch, with
//   BC+SAC  c_t = 1 − w_BC, w_t = w_BC                       (fixed weight, --bc-weight)
//   BC2SAC  c_t = 1 − w, w_t = w, w = 1 while n < p_BC·N_total, then 0 (switched once per collected episode;
//           α frozen while w = 1, --bc-fraction)
//   ADV-Off c_t = 1 − w_t, w_t = exp(−α_adv · sg(d_aux,t))    (an auxiliary imitation head π_aux on the actor's
//           memory and shortcut, trained by d_aux,t = D(μ_t, π_aux,t); --advisor-alpha)
#pragma once

#include "cosil/divergence/divergence.hpp"

namespace cosil {

/// Which hybrid a divergence policy asks for; `none` for the plain regularisers (COSIL's D, SAC's entropy).
enum class Hybrid { none, bc_plus_sac, bc_then_sac, advisor };

namespace detail {
template <class D>
concept ImitationDivergence = Divergence<D> && D::uses_expert && requires { D::discrete; };

template <ImitationDivergence D, Hybrid H, const char* Name>
struct HybridOf {
  using Imitation = D;
  static constexpr Hybrid hybrid = H;
  static constexpr bool uses_expert = true, discrete = D::discrete;
  static constexpr const char* name = Name;
};
inline constexpr char bc_plus_sac_name[] = "bc+sac";
inline constexpr char bc_then_sac_name[] = "bc2sac";
inline constexpr char advisor_name[] = "adv-off";
}  // namespace detail

/// BC+SAC (§2.9): actor loss w_BC·L_BC + (1 − w_BC)·L_SAC with a fixed weight.
template <detail::ImitationDivergence D>
struct BcPlusSac : detail::HybridOf<D, Hybrid::bc_plus_sac, detail::bc_plus_sac_name> {};

/// BC2SAC (§2.10): pure BC for the first p_BC of the step budget, then pure SAC(-D).
template <detail::ImitationDivergence D>
struct BcThenSac : detail::HybridOf<D, Hybrid::bc_then_sac, detail::bc_then_sac_name> {};

/// ADV-Off (§2.11, [D7]): the ADVISOR weight of an auxiliary imitation head decides, per step, how much of the
/// actor loss is imitation and how much RL.
template <detail::ImitationDivergence D>
struct Advisor : detail::HybridOf<D, Hybrid::advisor, detail::advisor_name> {};

/// The hybrid a divergence policy selects.
template <class D>
constexpr Hybrid hybrid_of() {
  if constexpr (requires { D::hybrid; }) return D::hybrid;
  else return Hybrid::none;
}

}  // namespace cosil
