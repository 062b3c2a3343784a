// cosil/learner/ppo.hpp — Ppo<ActionSpace, Memory>: recurrent proximal policy optimisation, the general POMDP
// baseline the paper compares with, and AdvOn<Divergence, ActionSpace, Memory>: ADV-On, the on-policy ADVISOR with a
// state expert (docs/algorithms.md §2.13; Schulman et al. 2017; Weihs et al. 2021).
//
//   using P = cosil::Ppo<cosil::Discrete<3>, cosil::memory::Gru<128>>;
//   using A = cosil::AdvOn<cosil::CrossEntropy, cosil::Discrete<3>>;   // LSTM(128)
//
// On-policy (Sampling::on_policy): the training loop collects B whole episodes with the current stochastic policy
// and hands exactly those to update(), which then
//   1. evaluates, with the parameters that acted, the behaviour log-probabilities log π_old(a_t | h_t) and the
//      values V_old(h_k) at every observation slot; Â_t, R_t by GAE(λ) (cosil/learner/gae.hpp: a termination
//      ends the bootstrap, a truncation bootstraps from the value of the final observation); Â normalised over
//      the rollout, (Â − mean) / (std + 1e-5);
//   2. runs `ppo_epochs` epochs, each over the episodes in a fresh random order cut into `ppo_minibatches`
//      minibatches of whole episodes (every sequence from its zero initial state: no truncated BPTT), one Adam
//      step per minibatch on
//        L = −⟨min(ρ_t Â_t, clip(ρ_t, 1 − ε, 1 + ε) Â_t)⟩ + c_v ⟨½ max((V − R)², (V_clip − R)²)⟩ − c_e ⟨H_t⟩,
//        ρ_t = exp(log π(a_t|h_t) − log π_old(a_t|h_t)),  V_clip = V_old + clip(V − V_old, −ε, ε),
//      means over the minibatch's transitions, the gradient's global norm (actor and value together) clipped to
//      `max_grad_norm` first.
// Networks: the actor is the library's history actor (§3.1: logits, or [mean; log-std] of a tanh-Gaussian), so the
// deployed policy file is read by cosil::Policy like every other method's; the value function is a second history
// network of the same shape with one output, its own memory (no sharing, as for the critics of §3.2).
// Continuous actions: a = tanh(u), u ~ N(m, σ²) per dimension, σ = exp(clamp(ℓ, −20, 2)) as in acting; the ratio
// uses the Gaussian density of u (the tanh correction does not depend on the parameters and cancels) and the
// entropy is the Gaussian's, Σ_j (ℓ_j + ½ log 2πe). The rollout keeps each action's u itself (ActingState::sample,
// EpisodeBatch::behaviour, as float) and both log π_old and log π read it, so the ratio is exactly 1 at the first
// step; u is not read back as atanh(a), which cannot tell the samples of a saturated a = ±1 apart.
// ADV-On adds an auxiliary imitation head π_aux (MLP [128, 128] on the actor's head input [h_t, shortcut(o_t)], as
// ADV-Off's, §2.11) trained by imitation alone, and mixes per step, with d_t = D(μ_t, π_t), d_aux,t = D(μ_t, π_aux,t)
// and the detached weight w_t = exp(−α_adv·d_aux,t) (π_aux(a*)^α_adv for the cross-entropy):
//   L_actor = ⟨(1 − w_t)(ℓ^clip_t − c_e H_t)⟩ + ⟨w_t d_t⟩ + ⟨d_aux,t⟩,
// ℓ^clip_t the clipped surrogate's term; the value loss is unweighted. The divergence is the imitation one of the
// action space: the cross-entropy on the categorical, or the squared distance on the deterministic tanh(m).
// Settings (LearnerConfig): gae_lambda 0.95, ppo_epochs 4, ppo_minibatches 4, ppo_clip 0.2, value_loss_coef 0.5,
// entropy_coef 0.01, max_grad_norm 0.5, ppo_decay constant | linear (learning rates and ε decay linearly to 0 over
// the step budget), actor_lr / critic_lr for the two networks' Adams (the auxiliary head steps with the actor),
// advisor_alpha (α_adv) for ADV-On. The update's value clipping and the
// normalisation follow the reference the paper names (ikostrikov's pytorch-a2c-ppo-acktr).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <numeric>
#include <string>
#include <type_traits>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/divergence/divergence.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/agent.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/learner/gae.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/serialize.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// PPO's ImitationT: no imitation.
struct NoImitation {};

namespace detail {
template <class I, bool Discrete>
constexpr bool ppo_imitation_fits() {
  if constexpr (std::is_same_v<I, NoImitation>) return true;
  else if constexpr (Divergence<I>) {
    if constexpr (I::uses_expert) return I::discrete == Discrete;
    else return false;
  } else {
    return false;
  }
}

template <bool Imitates>
constexpr auto ppo_statistic_names() {
  if constexpr (Imitates)
    return std::array<const char*, 9>{"policy_loss", "value_loss",    "entropy",   "approx_kl",          "clip_fraction",
                                      "grad_norm",   "imitation", "auxiliary_imitation", "advisor_weight"};
  else
    return std::array<const char*, 6>{"policy_loss", "value_loss", "entropy", "approx_kl", "clip_fraction", "grad_norm"};
}
}  // namespace detail

/// @tparam ImitationT    NoImitation (PPO) or the imitation divergence of ADV-On: CrossEntropy / Kl /
///                       TotalVariation (Discrete) or SquaredDistance (Box)
/// @tparam ActionSpaceT  Discrete<N> or Box<D>
/// @tparam MemoryT       memory::Gru<H>, memory::Lstm<H> or memory::None
/// @tparam S             float or double
template <class ImitationT, ActionSpace ActionSpaceT, memory::Memory MemoryT, class S>
class PolicyOptimisation : public ActorActing<PolicyOptimisation<ImitationT, ActionSpaceT, MemoryT, S>, ActionSpaceT, S> {
  friend class ActorActing<PolicyOptimisation, ActionSpaceT, S>;

 public:
  static constexpr bool imitates = !std::is_same_v<ImitationT, NoImitation>;
  static_assert(detail::ppo_imitation_fits<ImitationT, ActionSpaceT::is_discrete>(),
                "ADV-On imitates the expert with the divergence of its action space: CrossEntropy, Kl or TotalVariation "
                "(Discrete), SquaredDistance (Box)");
  using Space = ActionSpaceT;
  using Memory = MemoryT;
  using Action = typename ActionSpaceT::Action;
  using Rnn = typename MemoryT::template Layer<S>;
  using Scalar = S;
  using ActingState = cosil::ActingState<S>;
  static constexpr bool discrete = ActionSpaceT::is_discrete;
  static constexpr int action_dim = ActionSpaceT::size;
  /// The actor's output layer (acting, ActorActing).
  static constexpr PolicyHead policy_head = discrete ? PolicyHead::categorical : PolicyHead::squashed_gaussian;
  // The Agent concept (cosil/learner/agent.hpp)
  static constexpr const char* method = imitates ? "adv-on" : "ppo";
  static constexpr bool needs_expert = imitates;
  static constexpr Sampling sampling = Sampling::on_policy;
  static constexpr Exploration exploration = Exploration::stochastic_policy;
  /// Means over the update's minibatch steps: the clipped surrogate's loss, ⟨½ max(...)⟩, ⟨H⟩, the approximate KL
  /// ⟨log π_old − log π⟩ before each step, the share of transitions with |ρ − 1| > ε, the gradient norm before
  /// clipping; ADV-On adds ⟨d_t⟩ ("imitation"), ⟨d_aux,t⟩ and the mean ADVISOR weight ⟨w_t⟩.
  static constexpr auto statistic_names = detail::ppo_statistic_names<imitates>();

  PolicyOptimisation(const ObservationShape& shape, const LearnerConfig& config, std::uint64_t seed)
      : config_(validated_for<MemoryT>(config)), shape_(shape), rng_(seed), clip_(config_.ppo_clip) {
    require(shape.size >= 1, "observation size", shape.size, "must be >= 1");
    require(config_.critic_input == CriticInput::history, "critic_input", to_string(config_.critic_input),
            "PPO's value network reads the history only (an asymmetric critic is an option of the off-policy "
            "actor-critic methods)");
    require(config_.divergence_form == DivergenceForm::paper, "divergence_form", to_string(config_.divergence_form),
            "is continuous COSIL's option; PPO has no divergence");
    Rng init(seed ^ 0x5eedULL);
    actor_ = Actor<S, Rnn>(shape, action_dim, discrete ? action_dim : 2 * action_dim, config_, init);
    value_ = Actor<S, Rnn>(shape, action_dim, 1, config_, init);
    actor_params_ = nn::parameters_of<S>(actor_, "actor");
    value_params_ = nn::parameters_of<S>(value_, "value");
    nn::ParameterList<S> actor_step = actor_params_;
    if constexpr (imitates) {  // the auxiliary head, after the value network: PPO's draws stay those above
      auxiliary_ = nn::Mlp<S>(actor_.head_width(), {config_.mlp_hidden, config_.mlp_hidden}, actor_.outputs());
      nn::init_fan_in(auxiliary_.layer(0), init);
      nn::init_fan_in(auxiliary_.layer(1), init);
      nn::init_uniform(auxiliary_.layer(2), 1e-3, init);
      auxiliary_params_ = nn::parameters_of<S>(auxiliary_, "actor_auxiliary");
      actor_step.insert(actor_step.end(), auxiliary_params_.begin(), auxiliary_params_.end());
    }
    actor_adam_ = nn::Adam<S>(actor_step, {config_.actor_lr});
    value_adam_ = nn::Adam<S>(value_params_, {config_.critic_lr});
  }

  template <class ObservationSpaceT>
  static PolicyOptimisation for_observations(const LearnerConfig& config, std::uint64_t seed) {
    return PolicyOptimisation(ObservationShape::of<ObservationSpaceT>(), config, seed);
  }
  template <Env E>
  static PolicyOptimisation for_env(const LearnerConfig& config, std::uint64_t seed) {
    return PolicyOptimisation(shape_for<E>(config), config, seed);
  }

  PolicyOptimisation(const PolicyOptimisation&) = delete;  // the parameter lists point into this object
  PolicyOptimisation& operator=(const PolicyOptimisation&) = delete;

  const LearnerConfig& config() const { return config_; }
  long updates() const { return updates_; }
  double clip() const { return clip_; }
  const nn::ParameterList<S>& actor_parameters() const { return actor_params_; }
  const nn::ParameterList<S>& value_parameters() const { return value_params_; }
  /// ADV-On's auxiliary imitation head (empty for PPO).
  const nn::ParameterList<S>& auxiliary_parameters() const { return auxiliary_params_; }
  std::string_view non_finite_parameter() const {
    for (const auto* list : {&actor_params_, &auxiliary_params_, &value_params_})
      if (const std::string_view p = nn::first_non_finite(*list); !p.empty()) return p;
    return {};
  }

  void reserve(int) {}
  /// ppo_decay = linear: learning rates and ε at (1 − p) of their settings, p the share of the step budget collected
  /// so far (this rollout included), at least 1e-6 of them (Adam needs a positive rate).
  void set_progress(long env_steps, long total) {
    if (config_.ppo_decay != PpoDecay::linear || total <= 0) return;
    const double f = std::max(1.0 - static_cast<double>(env_steps) / static_cast<double>(total), 1e-6);
    actor_adam_.set_learning_rate(config_.actor_lr * f);
    value_adam_.set_learning_rate(config_.critic_lr * f);
    clip_ = config_.ppo_clip * f;
  }

  /// The PPO epochs on one rollout `b` (the whole episodes just collected with this agent's current policy).
  Statistics update(const EpisodeBatch<S>& b) {
    require_batch_fits(b, shape_);
    if constexpr (!discrete)
      require(b.behaviour.rows() == action_dim, "rollout behaviour samples", b.behaviour.rows(),
              "rows: continuous PPO needs the pre-squash sample u of every action (Episode::record_behaviour)");
    const int n1 = b.observation_slots, n0 = b.transitions, E = b.episodes();
    const auto obs = b.observations.leftCols(n1);
    const auto prev = b.previous_actions.leftCols(n1);
    // 1. the behaviour policy's log-probabilities and values, GAE, normalisation (the two passes at once on two
    // threads, as in minibatch_step)
    nn::run_concurrently([&] { value_.forward(b.layout, prev, obs, value_ws_); },
                         [&] { actor_.forward(b.layout, prev, obs, actor_ws_); });
    generalized_advantages<S>(b, value_.output(value_ws_), config_.gamma, config_.gae_lambda, advantages_, returns_);
    nn::reserve_cols(old_values_, 1, n0);
    nn::reserve_cols(old_log_probs_, 1, n0);
    {
      const auto v = value_.output(value_ws_);
      for (int c = 0; c < n0; ++c) old_values_(0, c) = v(0, b.now[static_cast<std::size_t>(c)]);
    }
    {
      const auto out = actor_.output(actor_ws_);
      for (int c = 0; c < n0; ++c)
        old_log_probs_(0, c) = static_cast<S>(log_prob(out.col(b.now[static_cast<std::size_t>(c)]), b, c).log_prob);
    }
    normalise_advantages(n0);
    // 2. epochs of minibatches of whole episodes
    const int M = std::min(config_.ppo_minibatches, E);
    order_.resize(static_cast<std::size_t>(E));
    Sums sums;
    for (int epoch = 0; epoch < config_.ppo_epochs; ++epoch) {
      std::iota(order_.begin(), order_.end(), 0);
      for (int i = E - 1; i > 0; --i)  // Fisher–Yates, from the agent's own stream
        std::swap(order_[static_cast<std::size_t>(i)], order_[static_cast<std::size_t>(rng_.below(static_cast<std::uint64_t>(i) + 1))]);
      for (int m = 0; m < M; ++m) {
        const int lo = m * E / M, hi = (m + 1) * E / M;
        chunk_.assign(order_.begin() + lo, order_.begin() + hi);
        gather_episodes(b, chunk_, minibatch_, transition_of_, lengths_);
        minibatch_step(minibatch_, sums);
      }
    }
    ++updates_;
    Statistics stats;
    const double n = std::max(1, sums.steps);
    stats.add("policy_loss", sums.policy / n);
    stats.add("value_loss", sums.value / n);
    stats.add("entropy", sums.entropy / n);
    stats.add("approx_kl", sums.kl / n);
    stats.add("clip_fraction", sums.clipped / n);
    stats.add("grad_norm", sums.grad_norm / n);
    if constexpr (imitates) {
      stats.add("imitation", sums.imitation / n);
      stats.add("auxiliary_imitation", sums.auxiliary / n);
      stats.add("advisor_weight", sums.weight / n);
    }
    return stats;
  }

  // ---- acting: initial_state, act, act_batch, save_policy and load_policy come from ActorActing
  // (cosil/learner/acting.hpp), over actor_ with policy_head.

  // ---- persistence ---------------------------------------------------------------------------------------
  /// Both networks (and ADV-On's auxiliary head), both Adams (moments, steps, the current learning rates), ε, the
  /// update count and the minibatch shuffling's random stream.
  void write_checkpoint(CheckpointWriter& w) const {
    using C = detail::AgentCheckpoint;
    C::write_identity(w, identity());
    C::write_parameters(w, all_parameters());
    C::write_optimiser(w, "actor", actor_adam_);
    C::write_optimiser(w, "value", value_adam_);
    io::Bytes& st = w.section("agent.state");
    st.put_le<std::int64_t>(updates_);
    st.put_f64(clip_);
    put_rng(st, rng_);
  }
  void read_checkpoint(const CheckpointReader& r) {
    using C = detail::AgentCheckpoint;
    C::check_identity(r, identity());
    io::Reader st = r.section("agent.state");
    const auto updates = st.get_le<std::int64_t>();
    const double clip = st.get_f64();
    Rng rng;
    get_rng(st, rng);
    st.expect_end();
    if (updates < 0) throw IoError(st.what + ": an update count of " + std::to_string(updates) + " (corrupt)");
    if (!(std::isfinite(clip) && clip >= 0)) throw IoError(st.what + ": a clip range of " + std::to_string(clip) + " (corrupt)");
    C::read_parameters(r, all_parameters());
    C::read_optimiser(r, "actor", actor_adam_);
    C::read_optimiser(r, "value", value_adam_);
    updates_ = static_cast<long>(updates);
    clip_ = clip;
    rng_ = rng;
  }

 private:
  struct Sums {
    double policy = 0, value = 0, entropy = 0, kl = 0, clipped = 0, grad_norm = 0, imitation = 0, auxiliary = 0, weight = 0;
    int steps = 0;
  };
  /// log π(a|h), H(π(·|h)) and their gradients with respect to the head's outputs.
  struct LogProb {
    static constexpr int outputs = discrete ? action_dim : 2 * action_dim;
    double log_prob = 0, entropy = 0;
    std::array<double, outputs> d_log_prob{}, d_entropy{};
    /// Adds g_lp·∂log π/∂z + g_h·∂H/∂z to column `col` of `d`.
    void add_gradient(nn::Matrix<S>& d, int col, double g_lp, double g_h) const {
      for (int j = 0; j < outputs; ++j)
        d(j, col) += static_cast<S>(g_lp * d_log_prob[static_cast<std::size_t>(j)] + g_h * d_entropy[static_cast<std::size_t>(j)]);
    }
  };

  static std::string identity() {
    std::string m = method;
    if constexpr (imitates) m += std::string(" (") + ImitationT::name + ")";
    return detail::AgentCheckpoint::identity(m, sizeof(S), discrete, action_dim, MemoryT::name);
  }
  nn::ParameterList<S> all_parameters() const {
    nn::ParameterList<S> all = actor_params_;
    all.insert(all.end(), auxiliary_params_.begin(), auxiliary_params_.end());
    all.insert(all.end(), value_params_.begin(), value_params_.end());
    return all;
  }

  /// log π(a_c | h), H(π(·| h)) and their gradients from the head's outputs `z` at transition c's observation.
  template <class Col>
  LogProb log_prob(const Col& z, const EpisodeBatch<S>& b, int c) const {
    LogProb r;
    if constexpr (discrete) {
      const int a = b.action_index[static_cast<std::size_t>(c)];
      double mx = static_cast<double>(z(0));
      for (int j = 1; j < action_dim; ++j) mx = std::max(mx, static_cast<double>(z(j)));
      double total = 0;
      for (int j = 0; j < action_dim; ++j) total += std::exp(static_cast<double>(z(j)) - mx);
      const double lse = mx + std::log(total);
      std::array<double, action_dim> lp{};
      for (int j = 0; j < action_dim; ++j) {
        lp[static_cast<std::size_t>(j)] = static_cast<double>(z(j)) - lse;
        r.entropy -= std::exp(lp[static_cast<std::size_t>(j)]) * lp[static_cast<std::size_t>(j)];
      }
      r.log_prob = lp[static_cast<std::size_t>(a)];
      for (int j = 0; j < action_dim; ++j) {
        const auto i = static_cast<std::size_t>(j);
        const double p = std::exp(lp[i]);
        // ∂log π(a)/∂z_j = [j = a] − π_j;  ∂H/∂z_j = −π_j (log π_j + H)
        r.d_log_prob[i] = (j == a ? 1.0 : 0.0) - p;
        r.d_entropy[i] = -p * (lp[i] + r.entropy);
      }
    } else {
      constexpr double half_log_2pi = 0.91893853320467274178;
      constexpr double lo = nn::SquashedGaussian<double>::log_std_min, hi = nn::SquashedGaussian<double>::log_std_max;
      for (int j = 0; j < action_dim; ++j) {
        const auto i = static_cast<std::size_t>(j), il = static_cast<std::size_t>(action_dim + j);
        const double u = static_cast<double>(b.behaviour(j, c));
        const double mean = static_cast<double>(z(j)), raw = static_cast<double>(z(action_dim + j));
        const double ls = std::clamp(raw, lo, hi), sigma = std::exp(ls), x = (u - mean) / sigma;
        r.log_prob += -0.5 * x * x - ls - half_log_2pi;
        r.entropy += ls + 0.5 + half_log_2pi;
        const double inside = (raw >= lo && raw <= hi) ? 1.0 : 0.0;  // clamp passes the gradient inside [lo, hi]
        r.d_log_prob[i] = x / sigma;
        r.d_log_prob[il] = inside * (x * x - 1.0);
        r.d_entropy[il] = inside;
      }
    }
    return r;
  }

  void normalise_advantages(int n0) {
    double mean = 0;
    for (int c = 0; c < n0; ++c) mean += static_cast<double>(advantages_(0, c));
    mean /= n0;
    double var = 0;
    for (int c = 0; c < n0; ++c) var += std::pow(static_cast<double>(advantages_(0, c)) - mean, 2);
    const double sd = n0 >= 2 ? std::sqrt(var / (n0 - 1)) : 0.0;  // the unbiased std (torch's .std())
    for (int c = 0; c < n0; ++c) advantages_(0, c) = static_cast<S>((static_cast<double>(advantages_(0, c)) - mean) / (sd + 1e-5));
  }

  /// One Adam step of both networks on the minibatch `mb` (its transition c came from the rollout's
  /// transition_of_[c]).
  void minibatch_step(const EpisodeBatch<S>& mb, Sums& sums) {
    const int n1 = mb.observation_slots, n = mb.transitions;
    const auto obs = mb.observations.leftCols(n1);
    const auto prev = mb.previous_actions.leftCols(n1);
    // the actor and the value network share nothing: on two threads their passes run at once (nn::run_concurrently)
    nn::run_concurrently([&] { actor_.forward(mb.layout, prev, obs, actor_ws_); },
                         [&] { value_.forward(mb.layout, prev, obs, value_ws_); });
    nn::reserve_cols(actor_ws_.d_out, actor_.outputs(), n1);
    nn::reserve_cols(value_ws_.d_out, 1, n1);
    actor_ws_.d_out.leftCols(n1).setZero();
    value_ws_.d_out.leftCols(n1).setZero();
    const auto out = actor_.output(actor_ws_);
    const auto v = value_.output(value_ws_);
    const double inv_n = 1.0 / n, eps = clip_, cv = config_.value_loss_coef, ce = config_.entropy_coef;
    double policy = 0, value = 0, entropy = 0, kl = 0, clipped = 0;
    if constexpr (imitates) imitation_terms(mb, out, sums, inv_n);
    for (int c = 0; c < n; ++c) {
      const int k = mb.now[static_cast<std::size_t>(c)], from = transition_of_[static_cast<std::size_t>(c)];
      const double adv = static_cast<double>(advantages_(0, from)), old_lp = static_cast<double>(old_log_probs_(0, from));
      const double rl = imitates ? 1.0 - static_cast<double>(weight_(0, c)) : 1.0;  // ADV-On's 1 − w_t
      const LogProb lp = log_prob(out.col(k), mb, c);
      const double ratio = std::exp(lp.log_prob - old_lp);
      const double surrogate = std::min(ratio * adv, std::clamp(ratio, 1 - eps, 1 + eps) * adv);
      // the unclipped term is the minimum, or ρ is inside the range (where both terms agree)
      const bool active = adv >= 0 ? ratio < 1 + eps : ratio > 1 - eps;
      lp.add_gradient(actor_ws_.d_out, k, active ? -rl * ratio * adv * inv_n : 0.0, -rl * ce * inv_n);
      policy -= rl * surrogate;
      entropy += lp.entropy;
      kl += old_lp - lp.log_prob;
      clipped += std::abs(ratio - 1) > eps ? 1.0 : 0.0;
      const double V = static_cast<double>(v(0, k)), V_old = static_cast<double>(old_values_(0, from)),
                   R = static_cast<double>(returns_(0, from));
      const double V_clip = V_old + std::clamp(V - V_old, -eps, eps);
      const double l1 = (V - R) * (V - R), l2 = (V_clip - R) * (V_clip - R);
      value += 0.5 * std::max(l1, l2);
      // the clipped term is constant in V where it is the larger one (outside the range): no gradient there
      value_ws_.d_out(0, k) = static_cast<S>(l1 >= l2 ? cv * (V - R) * inv_n : 0.0);
    }
    nn::zero_grad(actor_params_);
    nn::zero_grad(value_params_);
    if constexpr (imitates) nn::zero_grad(auxiliary_params_);
    nn::run_concurrently(
        [&] {
          if constexpr (imitates) {
            // the auxiliary head's d_aux gradient joins the main head's at their shared input (§2.11)
            actor_.backward(mb.layout, prev, obs, actor_ws_, [&](const nn::ConstRef<S>& x, nn::MutRef<S>& dx) {
              auxiliary_.backward(x, auxiliary_ws_, auxiliary_d_out_.leftCols(n1), &dx, true, /*accumulate_input=*/true);
            });
          } else {
            actor_.backward(mb.layout, prev, obs, actor_ws_);
          }
        },
        [&] { value_.backward(mb.layout, prev, obs, value_ws_); });
    double norm2 = 0;
    for (const auto* list : {&actor_params_, &auxiliary_params_, &value_params_})
      for (const auto& ref : *list) norm2 += ref.parameter->grad.template cast<double>().squaredNorm();
    const double norm = std::sqrt(norm2);
    if (config_.max_grad_norm > 0 && norm > config_.max_grad_norm) {  // torch.nn.utils.clip_grad_norm_
      const S scale = static_cast<S>(config_.max_grad_norm / (norm + 1e-6));
      for (const auto* list : {&actor_params_, &auxiliary_params_, &value_params_})
        for (const auto& ref : *list) ref.parameter->grad *= scale;
    }
    actor_adam_.step();
    value_adam_.step();
    sums.policy += policy * inv_n;
    sums.value += value * inv_n;
    sums.entropy += entropy * inv_n;
    sums.kl += kl * inv_n;
    sums.clipped += clipped * inv_n;
    sums.grad_norm += norm;
    ++sums.steps;
  }

  /// ADV-On's imitation terms on the minibatch (before its PPO terms): per transition c, d_t, d_aux,t and the
  /// detached weight w_t (weight_); adds ∂(w_t d_t)/∂(head outputs)/n to actor_ws_.d_out and ∂d_aux,t/∂(auxiliary
  /// outputs)/n to auxiliary_d_out_, and the three means to `sums`.
  template <class Out>
  void imitation_terms(const EpisodeBatch<S>& mb, const Out& out, Sums& sums, double inv_n) {
    const int n1 = mb.observation_slots, n = mb.transitions;
    auxiliary_.forward(actor_ws_.head_input.leftCols(n1), auxiliary_ws_);
    const auto aux = auxiliary_.output(auxiliary_ws_);
    nn::reserve_cols(weight_, 1, n);
    nn::reserve_cols(auxiliary_d_out_, auxiliary_.out(), n1);
    auxiliary_d_out_.leftCols(n1).setZero();
    double imitation = 0, auxiliary = 0, weight = 0;
    const S scale = static_cast<S>(inv_n);
    if constexpr (discrete) {
      main_categorical_.forward(out);
      auxiliary_categorical_.forward(aux);
      for (auto* m : {&d_probs_, &d_log_probs_, &auxiliary_d_probs_, &auxiliary_d_log_probs_}) {
        nn::reserve_cols(*m, action_dim, n1);
        m->leftCols(n1).setZero();
      }
      nn::reserve_cols(d_imitation_, action_dim, n1);
      for (int c = 0; c < n; ++c) {
        const int k = mb.now[static_cast<std::size_t>(c)], expert = mb.expert_index[static_cast<std::size_t>(k)];
        const S d_aux = ImitationT::template value<S>(auxiliary_categorical_.probs.col(k), auxiliary_categorical_.log_probs.col(k), expert);
        const S d = ImitationT::template value<S>(main_categorical_.probs.col(k), main_categorical_.log_probs.col(k), expert);
        const S w = std::exp(-static_cast<S>(config_.advisor_alpha) * d_aux);
        weight_(0, c) = w;
        ImitationT::template gradient<S>(main_categorical_.probs.col(k), main_categorical_.log_probs.col(k), expert, w * scale,
                                         d_probs_.col(k), d_log_probs_.col(k));
        ImitationT::template gradient<S>(auxiliary_categorical_.probs.col(k), auxiliary_categorical_.log_probs.col(k), expert, scale,
                                         auxiliary_d_probs_.col(k), auxiliary_d_log_probs_.col(k));
        imitation += static_cast<double>(d);
        auxiliary += static_cast<double>(d_aux);
        weight += static_cast<double>(w);
      }
      main_categorical_.backward(d_probs_.leftCols(n1), d_log_probs_.leftCols(n1), d_imitation_.leftCols(n1));
      actor_ws_.d_out.leftCols(n1) += d_imitation_.leftCols(n1);
      auxiliary_categorical_.backward(auxiliary_d_probs_.leftCols(n1), auxiliary_d_log_probs_.leftCols(n1), auxiliary_d_out_.leftCols(n1));
    } else {
      nn::reserve_cols(deterministic_, action_dim, 2);
      nn::reserve_cols(d_deterministic_, action_dim, 2);
      for (int c = 0; c < n; ++c) {
        const int k = mb.now[static_cast<std::size_t>(c)];
        const auto expert = mb.expert_actions.col(k);
        // the deterministic actions tanh(m) of both heads [D7]
        deterministic_.col(0) = out.col(k).head(action_dim).array().tanh();
        deterministic_.col(1) = aux.col(k).head(action_dim).array().tanh();
        const S d = ImitationT::template value<S>(deterministic_.col(0), S(0), expert);
        const S d_aux = ImitationT::template value<S>(deterministic_.col(1), S(0), expert);
        const S w = std::exp(-static_cast<S>(config_.advisor_alpha) * d_aux);
        weight_(0, c) = w;
        d_deterministic_.leftCols(2).setZero();
        S unused = 0;
        ImitationT::template gradient<S>(deterministic_.col(0), S(0), expert, w * scale, d_deterministic_.col(0), unused);
        ImitationT::template gradient<S>(deterministic_.col(1), S(0), expert, scale, d_deterministic_.col(1), unused);
        // ∂tanh(m)/∂m = 1 − tanh²(m); the log-std rows get nothing from imitation
        actor_ws_.d_out.col(k).head(action_dim).array() +=
            d_deterministic_.col(0).array() * (S(1) - deterministic_.col(0).array().square());
        auxiliary_d_out_.col(k).head(action_dim) =
            d_deterministic_.col(1).array() * (S(1) - deterministic_.col(1).array().square());
        imitation += static_cast<double>(d);
        auxiliary += static_cast<double>(d_aux);
        weight += static_cast<double>(w);
      }
    }
    sums.imitation += imitation * inv_n;
    sums.auxiliary += auxiliary * inv_n;
    sums.weight += weight * inv_n;
  }

  LearnerConfig config_;
  ObservationShape shape_;
  Rng rng_;  // the minibatches' order
  double clip_;
  Actor<S, Rnn> actor_, value_;
  nn::ParameterList<S> actor_params_, value_params_;
  nn::Adam<S> actor_adam_, value_adam_;
  long updates_ = 0;
  ActorWorkspace<S, Rnn> actor_ws_, value_ws_;
  ActingWorkspace<S, Rnn> acting_;
  nn::Matrix<S> advantages_, returns_, old_values_, old_log_probs_;
  std::vector<int> order_, chunk_, transition_of_, lengths_;
  EpisodeBatch<S> minibatch_;
  // ADV-On
  nn::Mlp<S> auxiliary_;
  nn::ParameterList<S> auxiliary_params_;
  nn::MlpWorkspace<S> auxiliary_ws_;
  nn::Categorical<S> main_categorical_, auxiliary_categorical_;
  nn::Matrix<S> weight_, auxiliary_d_out_, d_probs_, d_log_probs_, auxiliary_d_probs_, auxiliary_d_log_probs_, d_imitation_;
  nn::Matrix<S> deterministic_, d_deterministic_;
};

/// Recurrent PPO; the paper's memory for it is GRU(128) (§2.13).
template <ActionSpace ActionSpaceT, memory::Memory MemoryT = memory::Gru<128>, class S = float>
using Ppo = PolicyOptimisation<NoImitation, ActionSpaceT, MemoryT, S>;

/// ADV-On (PPO-ADVISOR) with the imitation divergence `ImitationT`; LSTM(128) as in the paper (§2.13).
template <class ImitationT, ActionSpace ActionSpaceT, memory::Memory MemoryT = memory::Lstm<128>, class S = float>
using AdvOn = PolicyOptimisation<ImitationT, ActionSpaceT, MemoryT, S>;

}  // namespace cosil
