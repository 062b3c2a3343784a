// cosil/learner/learner.hpp — Learner<Divergence, ActionSpace, Memory>: COSIL, recurrent SAC, and the imitation +
// RL hybrids BC+SAC, BC2SAC and ADV-Off.
//
//   using Cosil = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;   // continuous
//   using CosilD = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<3>, cosil::memory::Lstm<128>>; // discrete
//   using Sac = cosil::Learner<cosil::Entropy, cosil::Box<1>, cosil::memory::Gru<128>>;              // plain SAC
//   using AdvOff = cosil::Learner<cosil::Advisor<cosil::CrossEntropy>, cosil::Discrete<3>>;          // ADV-Off
//
// One update (docs/algorithms.md §1.5), on a batch of B whole episodes (cosil/replay/batch.hpp):
//   1. one actor pass over every observation slot: π_k and R_k (the divergence D(μ_k, π_k), or log π for SAC);
//      its slots k = t + 1 serve the critic target, its slots k = t the actor loss (the actor does not change
//      in between, so one pass — with the same reparameterised samples — serves both);
//   2. target y_t = r_t + γ(1 − d_t)·V̄_{t+1}, V̄_k = E_π[min_i Q̄_i(h_k, ·)] − α·R_k, with the target critic
//      and the expert action at the NEXT observation μ_{t+1} [D1]; no gradient;
//   3. critic loss Σ_i ⟨(Q_i(h_t, a_t) − y_t)²⟩, one Adam step over the whole critic;
//   4. actor loss ⟨E_π[−min_i Q_i(h_t, ·)] + α·R_t⟩ through the just-updated critic (its parameters constant:
//      only ∂Q/∂a is computed), one Adam step over the actor;
//   5. Polyak averaging of the target critic, φ̄ ← (1 − τ)φ̄ + τφ;
//   6. α step on the detached statistic ⟨R_t⟩ of step 1: COSIL L(ℓ_α) = e^ℓ(D̄ − ⟨D⟩), SAC e^ℓ(⟨H⟩ − H̄) [D3].
// COSIL has no entropy term: the divergence replaces it (§2.2, §2.3). The hybrids (cosil/divergence/hybrid.hpp)
// keep SAC's entropy as R and add the imitation loss d_t = D(μ_t, π_t) to the actor loss of step 4, per step
// L_t = c_t·ℓ^RL_t + w_t·d_t (+ d_aux,t), ℓ^RL_t = E_π[−min_i Q_i(h_t, ·)] + α·R_t (§2.9–§2.11).
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/divergence/divergence.hpp"
#include "cosil/divergence/hybrid.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/agent.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/serialize.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

namespace detail {
template <class D, bool Discrete>
constexpr bool divergence_fits() {
  if constexpr (std::is_same_v<D, Entropy>) return true;
  else return D::discrete == Discrete;
}

/// The imitation divergence of a hybrid (BcPlusSac<D> → D); the divergence itself otherwise.
template <class D>
struct imitation_of {
  using type = D;
};
template <class D>
  requires requires { typename D::Imitation; }
struct imitation_of<D> {
  using type = typename D::Imitation;
};

/// Each method's progress.csv columns, in its update's order.
template <Hybrid H, bool Cosil>
constexpr auto soft_statistic_names() {
  if constexpr (H == Hybrid::none)
    return std::array<const char*, 4>{"alpha", Cosil ? "divergence" : "entropy", "critic_loss", "actor_loss"};
  else if constexpr (H == Hybrid::bc_plus_sac)
    return std::array<const char*, 5>{"alpha", "entropy", "critic_loss", "actor_loss", "imitation"};
  else if constexpr (H == Hybrid::bc_then_sac)
    return std::array<const char*, 6>{"alpha", "entropy", "critic_loss", "actor_loss", "imitation", "bc_weight"};
  else
    return std::array<const char*, 7>{"alpha",     "entropy", "critic_loss", "actor_loss", "imitation", "auxiliary_imitation",
                                      "advisor_weight"};
}
}  // namespace detail

/// The soft actor-critic family with a divergence policy (docs/algorithms.md §2.2–§2.6).
/// @tparam DivergenceT   the regulariser R: CrossEntropy / Kl / TotalVariation (discrete COSIL),
///                       SquaredDistance (continuous COSIL) or Entropy (plain SAC, SAC-D); or a hybrid with its
///                       imitation divergence: BcPlusSac<D>, BcThenSac<D>, Advisor<D> (cosil/divergence/hybrid.hpp)
/// @tparam ActionSpaceT  Discrete<N> or Box<D>; default Box<1>
/// @tparam MemoryT       memory::Lstm<H> (default, H = 128), memory::Gru<H>, or memory::None (Markovian, §2.12)
/// @tparam S             float (default; the hot path) or double (gradient checks, references)
template <Divergence DivergenceT, ActionSpace ActionSpaceT = Box<1>, memory::Memory MemoryT = memory::Lstm<128>, class S = float>
class Learner : public ActorActing<Learner<DivergenceT, ActionSpaceT, MemoryT, S>, ActionSpaceT, S> {
  friend class ActorActing<Learner, ActionSpaceT, S>;

 public:
  using Divergence = DivergenceT;
  using Space = ActionSpaceT;
  using Memory = MemoryT;
  using Action = typename ActionSpaceT::Action;
  using Rnn = typename MemoryT::template Layer<S>;
  using Scalar = S;
  static constexpr bool discrete = ActionSpaceT::is_discrete;
  static constexpr int action_dim = ActionSpaceT::size;
  /// The actor's output layer (acting, ActorActing).
  static constexpr PolicyHead policy_head = discrete ? PolicyHead::categorical : PolicyHead::squashed_gaussian;
  static constexpr Hybrid hybrid = hybrid_of<DivergenceT>();
  static constexpr bool is_hybrid = hybrid != Hybrid::none;
  /// R of the critic target and the α rule: the divergence for COSIL, the entropy for SAC and the hybrids.
  using Regulariser = std::conditional_t<is_hybrid, Entropy, DivergenceT>;
  /// The hybrids' imitation loss d_t (the divergence itself otherwise, unused).
  using Imitation = typename detail::imitation_of<DivergenceT>::type;
  static constexpr bool is_cosil = !is_hybrid && DivergenceT::uses_expert;
  static constexpr bool has_auxiliary_head = hybrid == Hybrid::advisor;
  // The Agent concept (cosil/learner/agent.hpp)
  static constexpr const char* method = is_hybrid ? DivergenceT::name : is_cosil ? "cosil" : "sac";
  static constexpr bool needs_expert = DivergenceT::uses_expert;
  static constexpr Sampling sampling = MemoryT::markovian ? Sampling::transitions : Sampling::episodes;
  static constexpr Exploration exploration = Exploration::stochastic_policy;
  /// critic_loss Σ_i ⟨(Q_i − y)²⟩; actor_loss L_π; alpha after the update; the α statistic, ⟨D⟩ for COSIL
  /// ("divergence") or the entropy ⟨H⟩ = −⟨log π⟩ for SAC and the hybrids ("entropy"). The hybrids add the
  /// imitation loss ⟨d_t⟩ ("imitation"); BC2SAC its weight (1 in the BC phase, then 0); ADV-Off the auxiliary
  /// head's ⟨d_aux,t⟩ and the mean ADVISOR weight ⟨w_t⟩.
  static constexpr auto statistic_names = detail::soft_statistic_names<hybrid, is_cosil>();
  static_assert(detail::divergence_fits<DivergenceT, discrete>(),
                "this divergence is for the other kind of action space (CrossEntropy/Kl/TotalVariation: Discrete; "
                "SquaredDistance: Box)");

  using ActingState = cosil::ActingState<S>;

  Learner(const ObservationShape& shape, const LearnerConfig& config, std::uint64_t seed)
      : config_(validated_for<MemoryT>(config)), shape_(shape), rng_(seed) {
    require(shape.size >= 1, "observation size", shape.size, "must be >= 1");
    require(config_.divergence_form == DivergenceForm::paper || (is_cosil && !discrete), "divergence_form",
            to_string(config_.divergence_form), "the released code's form exists for continuous COSIL only (§2.3)");
    Rng init(seed ^ 0x5eedULL);
    const int outputs = discrete ? action_dim : 2 * action_dim;
    actor_ = Actor<S, Rnn>(shape, action_dim, outputs, config_, init);
    critic_ = Critic<S, Rnn>(shape, action_dim, discrete, config_, init);
    target_ = critic_;  // an exact copy at construction (§3.4)
    actor_params_ = nn::parameters_of<S>(actor_, "actor");
    critic_params_ = nn::parameters_of<S>(critic_, "critic");
    target_params_ = nn::parameters_of<S>(target_, "critic_target");
    log_alpha_ = nn::Parameter<S>("log_alpha", 1, 1);
    nn::ParameterList<S> actor_step = actor_params_;
    if constexpr (has_auxiliary_head) {
      // π_aux: the main head's shape, on the same input [h_k, shortcut(o_k)] (§2.11); trained with the actor's
      // Adam, not part of the deployed policy
      auxiliary_ = nn::Mlp<S>(actor_.head_width(), {config_.mlp_hidden, config_.mlp_hidden}, outputs);
      nn::init_fan_in(auxiliary_.layer(0), init);
      nn::init_fan_in(auxiliary_.layer(1), init);
      nn::init_uniform(auxiliary_.layer(2), 1e-3, init);
      auxiliary_params_ = nn::parameters_of<S>(auxiliary_, "actor_auxiliary");
      actor_step.insert(actor_step.end(), auxiliary_params_.begin(), auxiliary_params_.end());
    }
    bc_phase_ = hybrid == Hybrid::bc_then_sac && config_.bc_fraction > 0;
    actor_adam_ = nn::Adam<S>(actor_step, {config_.actor_lr});
    critic_adam_ = nn::Adam<S>(critic_params_, {config_.critic_lr});
    alpha_adam_ = nn::Adam<S>({{"log_alpha", &log_alpha_}}, {config_.alpha_lr});
    alpha_ = initial_alpha();
    if (config_.target_entropy) target_entropy_ = *config_.target_entropy;
    else target_entropy_ = discrete ? config_.target_entropy_ratio * std::log(static_cast<double>(action_dim))
                                    : -static_cast<double>(action_dim);
  }

  template <class ObservationSpaceT>
  static Learner for_observations(const LearnerConfig& config, std::uint64_t seed) {
    return Learner(ObservationShape::of<ObservationSpaceT>(), config, seed);
  }
  /// For environment E: its observations and, with critic_input = history+state, its state's features.
  template <Env E>
  static Learner for_env(const LearnerConfig& config, std::uint64_t seed) {
    return Learner(shape_for<E>(config), config, seed);
  }

  Learner(const Learner&) = delete;  // the parameter lists point into this object
  Learner& operator=(const Learner&) = delete;

  const LearnerConfig& config() const { return config_; }
  double alpha() const { return alpha_; }
  double target_entropy() const { return target_entropy_; }
  long updates() const { return updates_; }
  const nn::ParameterList<S>& actor_parameters() const { return actor_params_; }
  const nn::ParameterList<S>& critic_parameters() const { return critic_params_; }
  const nn::ParameterList<S>& target_parameters() const { return target_params_; }
  /// ADV-Off's auxiliary imitation head (empty for the other methods).
  const nn::ParameterList<S>& auxiliary_parameters() const { return auxiliary_params_; }
  /// The first parameter (or log α) holding a NaN or an infinity, by name; empty when all are finite.
  std::string_view non_finite_parameter() const {
    for (const auto* list : {&actor_params_, &auxiliary_params_, &critic_params_, &target_params_})
      if (const auto name = nn::first_non_finite(*list); !name.empty()) return name;
    return std::isfinite(static_cast<double>(log_alpha_.value(0, 0))) ? std::string_view{} : std::string_view{"log_alpha"};
  }
  /// Features of the true state the critic reads (critic_input = history+state); 0 for the history-only critic.
  int critic_state_size() const { return critic_.state_size(); }
  /// BC2SAC: true during the pure-BC phase; the environment step count at which it ended (−1 before).
  bool imitation_phase() const { return bc_phase_; }
  long imitation_phase_ended_at() const { return bc_phase_end_; }

  /// Sizes every workspace for batches of up to `observation_slots` columns (B·(L_max + 1)), so that no
  /// update allocates afterwards.
  void reserve(int observation_slots) { reserved_ = std::max(reserved_, observation_slots); }

  /// The α schedules of §2.4 (fixed, linear, exponential), refreshed once per collected episode with
  /// n = environment steps so far and N_total = the run's budget. No effect in adaptive mode.
  /// BC2SAC's weight switches here too, once: w_BC = 1 while n < p_BC·N_total, then 0 for good (§2.10).
  void set_progress(long env_steps, long total_steps) {
    if constexpr (hybrid == Hybrid::bc_then_sac)
      if (bc_phase_ && !(static_cast<double>(env_steps) < config_.bc_fraction * static_cast<double>(total_steps))) {
        bc_phase_ = false;
        bc_phase_end_ = env_steps;
      }
    const double n = static_cast<double>(env_steps), last = static_cast<double>(std::max(2L, total_steps) - 1);
    const double a0 = config_.alpha_start;
    switch (config_.alpha_mode) {
      case AlphaMode::adaptive: return;
      case AlphaMode::fixed: alpha_ = config_.alpha_fixed; return;
      case AlphaMode::linear_decay: {
        const double a1 = config_.alpha_end;
        alpha_ = n <= 0 ? a0 : n >= last ? a1 : a0 + n * (a1 - a0) / last;
        return;
      }
      case AlphaMode::exponential_decay: {
        const double a1 = config_.alpha_end > 0 ? config_.alpha_end : 1e-6;
        alpha_ = n <= 0 ? a0 : n >= last ? a1 : a0 * std::exp(std::log(a1 / a0) / last * n);
        return;
      }
    }
  }

  /// Sets α (and ℓ_α = log α): to resume a run or to start from another temperature.
  void set_alpha(double alpha) {
    require(std::isfinite(alpha) && alpha > 0, "alpha", alpha, "must be > 0");
    log_alpha_.value(0, 0) = static_cast<S>(std::log(alpha));
    alpha_ = std::exp(static_cast<double>(log_alpha_.value(0, 0)));
  }

  /// One gradient update on a batch. `noise` (|A| × N_obs, continuous actions only) supplies the
  /// reparameterisation noise ε of the actor pass instead of drawing it (reference checks).
  Statistics update(const EpisodeBatch<S>& b, const nn::Matrix<S>* noise = nullptr) {
    const int n1 = b.observation_slots, n0 = b.transitions, B = b.episodes();
    require_batch_fits(b, shape_);
    const int cap = std::max(reserved_, n1);
    const auto obs = b.observations.leftCols(n1);
    const auto prev = b.previous_actions.leftCols(n1);
    const S inv_n = S(1) / static_cast<S>(n0);
    const S alpha = static_cast<S>(alpha_);
    double critic_loss = 0;

    // 1. one actor pass over every observation slot, and 2a. the target critic's memory over the same slots: the
    // two read the batch and nothing of each other, so on two threads they run at once, one per core
    // (nn::run_concurrently)
    nn::run_concurrently(
        [&] {
          actor_.forward(b.layout, prev, obs, actor_ws_);
          policy_forward(n1, cap, noise);
          nn::reserve_cols(regulariser_, 1, cap);
          for (int k = 0; k < n1; ++k) regulariser_(0, k) = regulariser_at(b, k);
          if constexpr (is_hybrid) imitation_terms(b, n1, n0, cap);
        },
        [&] { target_.forward_history(b.layout, prev, obs, target_ws_); });

    // 2. critic target with the target critic at the next observations (columns B … n1 − 1) [D1]
    next_cols_.resize(static_cast<std::size_t>(n0));
    for (int c = 0; c < n0; ++c) next_cols_[static_cast<std::size_t>(c)] = c + B;
    if constexpr (!discrete) {
      nn::reserve_cols(policy_actions_, action_dim, cap);
      policy_actions_.leftCols(n0) = gaussian_.action.middleCols(B, n0);
    }
    target_.forward_heads(obs, next_cols_, &policy_actions_, target_ws_, &b.states);
    nn::reserve_cols(y_, 1, cap);
    {
      const auto q1 = target_.q_output(target_ws_, 0), q2 = target_.q_output(target_ws_, 1);
      for (int c = 0; c < n0; ++c) {
        const int k = c + B;
        S v;
        if constexpr (discrete) v = (categorical_.probs.col(k).array() * q1.col(c).array().min(q2.col(c).array())).sum();
        else v = std::min(q1(0, c), q2(0, c));
        // the paper's soft value −α·D [D2]; the released code's continuous COSIL adds +α·D (§2.3)
        v += reference_form() ? alpha * regulariser_(0, k) : -alpha * regulariser_(0, k);
        y_(0, c) = b.rewards(0, c) + static_cast<S>(config_.gamma) * (S(1) - b.terminals(0, c)) * v;
      }
    }

    // 3. critic step
    critic_.forward_history(b.layout, prev, obs, critic_ws_);
    critic_.forward_heads(obs, b.now, &b.actions, critic_ws_, &b.states);
    {
      const int q_out = discrete ? action_dim : 1;
      double loss = 0;
      for (int i = 0; i < 2; ++i) {
        nn::reserve_cols(critic_ws_.dq[i], q_out, cap);
        auto dq = critic_ws_.dq[i].leftCols(n0);
        dq.setZero();
        const auto q = critic_.q_output(critic_ws_, i);
        for (int c = 0; c < n0; ++c) {
          const int a = discrete ? b.action_index[static_cast<std::size_t>(c)] : 0;
          const S err = q(a, c) - y_(0, c);
          loss += static_cast<double>(err) * err;
          dq(a, c) = S(2) * err * inv_n;
        }
      }
      critic_loss = loss / n0;
    }
    nn::zero_grad(critic_params_);
    critic_.backward(b.layout, prev, obs, b.now, critic_ws_);
    critic_adam_.step();

    // 4. actor step through the just-updated critic (only ∂Q/∂a)
    critic_.forward_history(b.layout, prev, obs, critic_ws_);
    if constexpr (!discrete)
      for (int c = 0; c < n0; ++c) policy_actions_.col(c) = gaussian_.action.col(b.now[static_cast<std::size_t>(c)]);
    critic_.forward_heads(obs, b.now, &policy_actions_, critic_ws_, &b.states);
    const double actor_loss = actor_gradient(b, n1, n0, cap, alpha, inv_n);
    nn::zero_grad(actor_params_);
    if constexpr (has_auxiliary_head) {
      nn::zero_grad(auxiliary_params_);
      // the auxiliary head's d_aux gradient joins the main head's at their shared input (§2.11)
      actor_.backward(b.layout, prev, obs, actor_ws_, [&](const nn::ConstRef<S>& x, nn::MutRef<S>& dx) {
        auxiliary_.backward(x, auxiliary_ws_, auxiliary_d_out_.leftCols(n1), &dx, true, /*accumulate_input=*/true);
      });
    } else {
      actor_.backward(b.layout, prev, obs, actor_ws_);
    }
    actor_adam_.step();

    // 5. Polyak averaging of the target critic
    nn::polyak_average(target_params_, critic_params_, static_cast<S>(config_.tau));

    // 6. α step on the detached statistic ⟨R_t⟩ of step 1
    double stat = 0;
    for (int c = 0; c < n0; ++c) stat += regulariser_(0, b.now[static_cast<std::size_t>(c)]);
    stat /= n0;
    // (BC2SAC: α is frozen during the BC phase, §2.10)
    if (config_.alpha_mode == AlphaMode::adaptive && !bc_phase_) {
      const double gap = is_cosil ? config_.target_divergence - stat : -stat - target_entropy_;
      log_alpha_.grad(0, 0) = static_cast<S>(std::exp(static_cast<double>(log_alpha_.value(0, 0))) * gap);
      alpha_adam_.step();
      alpha_ = std::exp(static_cast<double>(log_alpha_.value(0, 0)));
    }
    ++updates_;
    Statistics stats;
    stats.add("alpha", alpha_);
    stats.add(statistic_names[1], is_cosil ? stat : -stat);  // SAC reports the entropy ⟨H⟩ = −⟨log π⟩
    stats.add("critic_loss", critic_loss);
    stats.add("actor_loss", actor_loss);
    if constexpr (is_hybrid) {
      stats.add("imitation", mean_over(imitation_, n0));
      if constexpr (hybrid == Hybrid::bc_then_sac) stats.add("bc_weight", bc_phase_ ? 1.0 : 0.0);
      if constexpr (has_auxiliary_head) {
        stats.add("auxiliary_imitation", mean_over(auxiliary_imitation_, n0));
        stats.add("advisor_weight", mean_over(imitation_weight_, n0));
      }
    }
    return stats;
  }

  // ---- acting: initial_state, act, act_batch, save_policy and load_policy come from ActorActing
  // (cosil/learner/acting.hpp), over actor_ with policy_head.

  // ---- persistence ---------------------------------------------------------------------------------------
  /// Everything its future updates depend on (docs/reliability.md §1): actor (and ADV-Off's auxiliary head),
  /// critic, target critic and log α; the three Adam states; the update count, α, BC2SAC's phase and the
  /// reparameterisation noise's random stream.
  void write_checkpoint(CheckpointWriter& w) const {
    using C = detail::AgentCheckpoint;
    C::write_identity(w, identity());
    C::write_parameters(w, all_parameters());
    C::write_optimiser(w, "actor", actor_adam_);
    C::write_optimiser(w, "critic", critic_adam_);
    C::write_optimiser(w, "alpha", alpha_adam_);
    io::Bytes& st = w.section("agent.state");
    st.put_le<std::int64_t>(updates_);
    st.put_f64(alpha_);
    st.put_le<std::uint8_t>(bc_phase_ ? 1 : 0);
    st.put_le<std::int64_t>(bc_phase_end_);
    put_rng(st, rng_);
  }
  /// Reads write_checkpoint's sections; a checkpoint of another method, action space, memory, scalar type or
  /// shape is refused naming the difference.
  void read_checkpoint(const CheckpointReader& r) {
    using C = detail::AgentCheckpoint;
    C::check_identity(r, identity());
    io::Reader st = r.section("agent.state");
    const auto updates = st.get_le<std::int64_t>();
    const double alpha = st.get_f64();
    const auto bc_phase = st.get_le<std::uint8_t>();
    const auto bc_phase_end = st.get_le<std::int64_t>();
    Rng rng;
    get_rng(st, rng);
    st.expect_end();
    if (updates < 0 || bc_phase > 1) throw IoError(st.what + ": an update count or phase out of range (corrupt)");
    C::read_parameters(r, all_parameters());
    C::read_optimiser(r, "actor", actor_adam_);
    C::read_optimiser(r, "critic", critic_adam_);
    C::read_optimiser(r, "alpha", alpha_adam_);
    updates_ = static_cast<long>(updates);
    alpha_ = alpha;
    bc_phase_ = bc_phase == 1;
    bc_phase_end_ = static_cast<long>(bc_phase_end);
    rng_ = rng;
  }

 private:
  static std::string identity() {
    return detail::AgentCheckpoint::identity(std::string(method) + " (" + DivergenceT::name + ")", sizeof(S), discrete, action_dim, MemoryT::name);
  }
  double initial_alpha() const {
    switch (config_.alpha_mode) {
      case AlphaMode::fixed: return config_.alpha_fixed;
      case AlphaMode::linear_decay:
      case AlphaMode::exponential_decay: return config_.alpha_start;
      case AlphaMode::adaptive: break;
    }
    return 1.0;  // ℓ_α = 0 (§1.6)
  }
  nn::ParameterList<S> all_parameters() const {
    nn::ParameterList<S> all = actor_params_;
    all.insert(all.end(), critic_params_.begin(), critic_params_.end());
    all.insert(all.end(), target_params_.begin(), target_params_.end());
    all.insert(all.end(), auxiliary_params_.begin(), auxiliary_params_.end());
    all.push_back({"log_alpha", const_cast<nn::Parameter<S>*>(&log_alpha_)});
    return all;
  }

  void policy_forward(int n1, int cap, const nn::Matrix<S>* noise) {
    const auto out = actor_.output(actor_ws_);
    if constexpr (discrete) {
      (void)noise;
      categorical_.forward(out);
    } else {
      gaussian_.reserve(action_dim, cap);
      if (noise != nullptr) {
        require(noise->rows() == action_dim && noise->cols() >= n1, "update noise columns", noise->cols(),
                "must cover every observation slot of the batch");
        gaussian_.epsilon.leftCols(n1) = noise->leftCols(n1);
      } else {
        gaussian_.sample_noise(action_dim, n1, rng_);
      }
      gaussian_.forward(out.topRows(action_dim), out.bottomRows(action_dim));
      if (reference_form()) {
        nn::reserve_cols(mean_, action_dim, cap);
        mean_.leftCols(n1) = out.topRows(action_dim);
      }
    }
  }

  /// True for continuous COSIL in the released code's form (§2.3): D on the pre-tanh mean, +α·D in the target.
  bool reference_form() const {
    if constexpr (is_cosil && !discrete) return config_.divergence_form == DivergenceForm::reference;
    else return false;
  }

  S regulariser_at(const EpisodeBatch<S>& b, int k) const {
    if constexpr (discrete) {
      const int expert = Regulariser::uses_expert ? b.expert_index[static_cast<std::size_t>(k)] : 0;
      return Regulariser::template value<S>(categorical_.probs.col(k), categorical_.log_probs.col(k), expert);
    } else {
      // the reference form measures the distance of the pre-tanh mean m itself to μ
      const auto& action = reference_form() ? mean_ : gaussian_.deterministic;
      return Regulariser::template value<S>(action.col(k), gaussian_.log_prob(0, k), b.expert_actions.col(k));
    }
  }

  /// The hybrids' per-transition imitation terms (column c = transition, k = its observation slot): d_t =
  /// D(μ_t, π_t); for ADV-Off also the auxiliary head's d_aux,t = D(μ_t, π_aux,t) and the ADVISOR weight
  /// w_t = exp(−α_adv·d_aux,t), detached (§2.11 [D7]). `imitation_weight_` holds the imitation coefficient w_t of
  /// each step's actor loss (BC+SAC w_BC, BC2SAC 1 or 0).
  void imitation_terms(const EpisodeBatch<S>& b, int n1, int n0, int cap) {
    nn::reserve_cols(imitation_, 1, cap);
    nn::reserve_cols(imitation_weight_, 1, cap);
    if constexpr (has_auxiliary_head) {
      auxiliary_.forward(actor_ws_.head_input.leftCols(n1), auxiliary_ws_);
      const auto out = auxiliary_.output(auxiliary_ws_);
      nn::reserve_cols(auxiliary_imitation_, 1, cap);
      if constexpr (discrete) auxiliary_categorical_.forward(out);
      else nn::reserve_cols(auxiliary_action_, action_dim, cap);
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        S d;
        if constexpr (discrete) {
          d = Imitation::template value<S>(auxiliary_categorical_.probs.col(k), auxiliary_categorical_.log_probs.col(k),
                                           b.expert_index[static_cast<std::size_t>(k)]);
        } else {
          auxiliary_action_.col(k) = out.col(k).head(action_dim).array().tanh();  // its deterministic action [D7]
          d = Imitation::template value<S>(auxiliary_action_.col(k), S(0), b.expert_actions.col(k));
        }
        auxiliary_imitation_(0, c) = d;
        imitation_weight_(0, c) = std::exp(-static_cast<S>(config_.advisor_alpha) * d);
      }
    } else {
      const S w = hybrid == Hybrid::bc_plus_sac ? static_cast<S>(config_.bc_weight) : (bc_phase_ ? S(1) : S(0));
      imitation_weight_.leftCols(n0).setConstant(w);
    }
    for (int c = 0; c < n0; ++c) {
      const int k = b.now[static_cast<std::size_t>(c)];
      if constexpr (discrete)
        imitation_(0, c) = Imitation::template value<S>(categorical_.probs.col(k), categorical_.log_probs.col(k),
                                                        b.expert_index[static_cast<std::size_t>(k)]);
      else
        imitation_(0, c) = Imitation::template value<S>(gaussian_.deterministic.col(k), gaussian_.log_prob(0, k), b.expert_actions.col(k));
    }
  }

  static double mean_over(const nn::Matrix<S>& row, int n) {
    double sum = 0;
    for (int c = 0; c < n; ++c) sum += static_cast<double>(row(0, c));
    return sum / n;
  }

  /// Fills actor_ws_.d_out (and, for ADV-Off, auxiliary_d_out_) with ∂L_π/∂(head outputs) and returns L_π.
  /// Per transition L_t = c_t·(E_π[−min_i Q_i(h_t, ·)] + α·R_t) + w_t·d_t + d_aux,t with c_t = 1 − w_t for the
  /// hybrids and c_t = 1, w_t = 0 for COSIL and SAC.
  double actor_gradient(const EpisodeBatch<S>& b, int n1, int n0, int cap, S alpha, S inv_n) {
    const int outputs = actor_.outputs();
    nn::reserve_cols(actor_ws_.d_out, outputs, cap);
    double loss = 0;
    const auto q1 = critic_.q_output(critic_ws_, 0), q2 = critic_.q_output(critic_ws_, 1);
    auto rl_weight = [&](int c) { return is_hybrid ? S(1) - imitation_weight_(0, c) : S(1); };
    auto imitation_loss = [&](int c) {
      double l = 0;
      if constexpr (is_hybrid) l += static_cast<double>(imitation_weight_(0, c) * imitation_(0, c));
      if constexpr (has_auxiliary_head) l += static_cast<double>(auxiliary_imitation_(0, c));
      return l;
    };
    if constexpr (discrete) {
      nn::reserve_cols(d_probs_, action_dim, cap);
      nn::reserve_cols(d_log_probs_, action_dim, cap);
      d_probs_.leftCols(n1).setZero();
      d_log_probs_.leftCols(n1).setZero();
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        const S rl = rl_weight(c);
        const auto min_q = q1.col(c).array().min(q2.col(c).array());
        loss += static_cast<double>(rl * (-(categorical_.probs.col(k).array() * min_q).sum() + alpha * regulariser_(0, k)));
        loss += imitation_loss(c);
        d_probs_.col(k).array() = -inv_n * rl * min_q;
        const int expert = DivergenceT::uses_expert ? b.expert_index[static_cast<std::size_t>(k)] : 0;
        Regulariser::template gradient<S>(categorical_.probs.col(k), categorical_.log_probs.col(k), expert, rl * alpha * inv_n,
                                          d_probs_.col(k), d_log_probs_.col(k));
        if constexpr (is_hybrid)
          Imitation::template gradient<S>(categorical_.probs.col(k), categorical_.log_probs.col(k), expert,
                                          imitation_weight_(0, c) * inv_n, d_probs_.col(k), d_log_probs_.col(k));
      }
      categorical_.backward(d_probs_.leftCols(n1), d_log_probs_.leftCols(n1), actor_ws_.d_out.leftCols(n1));
    } else {
      for (int i = 0; i < 2; ++i) {
        nn::reserve_cols(critic_ws_.dq[i], 1, cap);
        critic_ws_.dq[i].leftCols(n0).setZero();
      }
      for (int c = 0; c < n0; ++c) {
        const S rl = rl_weight(c);
        const int i = q1(0, c) <= q2(0, c) ? 0 : 1;  // ∂ min(Q1, Q2) goes to the smaller head
        critic_ws_.dq[i](0, c) = -inv_n * rl;
        loss += static_cast<double>(rl * (alpha * regulariser_(0, b.now[static_cast<std::size_t>(c)]) - std::min(q1(0, c), q2(0, c))));
        loss += imitation_loss(c);
      }
      const auto dA = critic_.action_gradient(critic_ws_, n0);  // ∂L/∂ã at the transition columns
      nn::reserve_cols(d_action_, action_dim, cap);
      nn::reserve_cols(d_deterministic_, action_dim, cap);
      nn::reserve_cols(d_log_prob_, 1, cap);
      d_action_.leftCols(n1).setZero();
      d_deterministic_.leftCols(n1).setZero();
      d_log_prob_.leftCols(n1).setZero();
      const bool on_mean = reference_form();
      if (on_mean) {
        nn::reserve_cols(d_mean_, action_dim, cap);
        d_mean_.leftCols(n1).setZero();
      }
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        const S rl = rl_weight(c);
        d_action_.col(k) = dA.col(c);
        S dlp = 0;
        if (on_mean)
          Regulariser::template gradient<S>(mean_.col(k), gaussian_.log_prob(0, k), b.expert_actions.col(k), rl * alpha * inv_n,
                                            d_mean_.col(k), dlp);
        else
          Regulariser::template gradient<S>(gaussian_.deterministic.col(k), gaussian_.log_prob(0, k), b.expert_actions.col(k),
                                            rl * alpha * inv_n, d_deterministic_.col(k), dlp);
        if constexpr (is_hybrid)
          Imitation::template gradient<S>(gaussian_.deterministic.col(k), gaussian_.log_prob(0, k), b.expert_actions.col(k),
                                          imitation_weight_(0, c) * inv_n, d_deterministic_.col(k), dlp);
        d_log_prob_(0, k) = dlp;
      }
      const auto out = actor_.output(actor_ws_);
      gaussian_.backward(out.topRows(action_dim), out.bottomRows(action_dim), d_action_.leftCols(n1), d_log_prob_.leftCols(n1),
                         d_deterministic_.leftCols(n1), actor_ws_.d_out.topRows(action_dim).leftCols(n1),
                         actor_ws_.d_out.bottomRows(action_dim).leftCols(n1));
      if (on_mean) actor_ws_.d_out.topRows(action_dim).leftCols(n1) += d_mean_.leftCols(n1);
    }
    if constexpr (has_auxiliary_head) auxiliary_gradient(b, n1, n0, cap, inv_n);
    return loss / n0;
  }

  /// ∂⟨d_aux⟩/∂(auxiliary head outputs): the discrete head's logits, or the continuous head's mean through
  /// tanh (its log-std rows get none, as the main head's under the squared distance).
  void auxiliary_gradient(const EpisodeBatch<S>& b, int n1, int n0, int cap, S inv_n) {
    nn::reserve_cols(auxiliary_d_out_, auxiliary_.out(), cap);
    auxiliary_d_out_.leftCols(n1).setZero();
    if constexpr (discrete) {
      nn::reserve_cols(auxiliary_d_probs_, action_dim, cap);
      nn::reserve_cols(auxiliary_d_log_probs_, action_dim, cap);
      auxiliary_d_probs_.leftCols(n1).setZero();
      auxiliary_d_log_probs_.leftCols(n1).setZero();
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        Imitation::template gradient<S>(auxiliary_categorical_.probs.col(k), auxiliary_categorical_.log_probs.col(k),
                                        b.expert_index[static_cast<std::size_t>(k)], inv_n, auxiliary_d_probs_.col(k),
                                        auxiliary_d_log_probs_.col(k));
      }
      auxiliary_categorical_.backward(auxiliary_d_probs_.leftCols(n1), auxiliary_d_log_probs_.leftCols(n1),
                                      auxiliary_d_out_.leftCols(n1));
    } else {
      nn::reserve_cols(d_deterministic_, action_dim, cap);  // reused: the main head's backward has consumed it
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        d_deterministic_.col(k).setZero();
        S unused = 0;
        Imitation::template gradient<S>(auxiliary_action_.col(k), S(0), b.expert_actions.col(k), inv_n, d_deterministic_.col(k), unused);
        auxiliary_d_out_.col(k).head(action_dim) =
            d_deterministic_.col(k).array() * (S(1) - auxiliary_action_.col(k).array().square());
      }
    }
  }

  LearnerConfig config_;
  ObservationShape shape_;
  Rng rng_;  // the reparameterisation noise of the updates
  Actor<S, Rnn> actor_;
  Critic<S, Rnn> critic_, target_;
  nn::ParameterList<S> actor_params_, critic_params_, target_params_;
  nn::Parameter<S> log_alpha_;
  nn::Adam<S> actor_adam_, critic_adam_, alpha_adam_;
  double alpha_ = 1.0, target_entropy_ = 0.0;
  bool bc_phase_ = false;    // BC2SAC: w_BC = 1
  long bc_phase_end_ = -1;
  long updates_ = 0;
  int reserved_ = 0;

  ActorWorkspace<S, Rnn> actor_ws_;
  ActingWorkspace<S, Rnn> acting_;
  CriticWorkspace<S, Rnn> critic_ws_, target_ws_;
  nn::SquashedGaussian<S> gaussian_;
  nn::Categorical<S> categorical_;
  nn::Matrix<S> regulariser_, y_, policy_actions_, d_probs_, d_log_probs_, d_action_, d_deterministic_, d_log_prob_;
  nn::Matrix<S> mean_, d_mean_;  // the pre-tanh mean of the reference form
  std::vector<int> next_cols_;
  // the hybrids (per transition column): d_t, its coefficient w_t; ADV-Off's auxiliary head and d_aux,t
  nn::Matrix<S> imitation_, imitation_weight_, auxiliary_imitation_;
  nn::Mlp<S> auxiliary_;
  nn::ParameterList<S> auxiliary_params_;
  nn::MlpWorkspace<S> auxiliary_ws_;
  nn::Categorical<S> auxiliary_categorical_;
  nn::Matrix<S> auxiliary_action_, auxiliary_d_out_, auxiliary_d_probs_, auxiliary_d_log_probs_;
};

}  // namespace cosil
