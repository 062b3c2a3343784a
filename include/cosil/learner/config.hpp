// cosil/learner/config.hpp — the hyperparameters of a learner, with the paper's defaults (docs/algorithms.md
// §4.1), validated when a learner is built: a bad value names itself in the error.
#pragma once

#include <array>
#include <cmath>
#include <optional>
#include <string>
#include <type_traits>

#include "cosil/core/error.hpp"

namespace cosil {

/// How α is set (docs/algorithms.md §1.6, §2.4).
enum class AlphaMode { adaptive, fixed, linear_decay, exponential_decay };

/// Continuous COSIL's soft value (docs/algorithms.md §2.3, [D2]): the paper's −α·D with D on tanh(m), or the released
/// code's +α·D in the critic target with D on the pre-tanh mean m, kept to measure what the paper's figures
/// depended on.
enum class DivergenceForm { paper, reference };

inline const char* to_string(DivergenceForm f) { return f == DivergenceForm::paper ? "paper" : "reference"; }
inline constexpr std::array<DivergenceForm, 2> all_values(DivergenceForm) {
  return {DivergenceForm::paper, DivergenceForm::reference};
}

/// What the critic reads (docs/algorithms.md §3.2): the history, as in the paper, or the history and the true state
/// of a PrivilegedEnv (an asymmetric critic; the actor and the deployed policy still see only the history).
enum class CriticInput { history, history_and_state };

inline const char* to_string(CriticInput c) { return c == CriticInput::history ? "history" : "history+state"; }
inline constexpr std::array<CriticInput, 2> all_values(CriticInput) {
  return {CriticInput::history, CriticInput::history_and_state};
}

/// PPO's learning rates and clip range over the run (docs/algorithms.md §2.13): constant, or decayed linearly to 0
/// over the step budget.
enum class PpoDecay { constant, linear };

inline const char* to_string(PpoDecay d) { return d == PpoDecay::constant ? "constant" : "linear"; }
inline constexpr std::array<PpoDecay, 2> all_values(PpoDecay) { return {PpoDecay::constant, PpoDecay::linear}; }

inline const char* to_string(AlphaMode m) {
  switch (m) {
    case AlphaMode::adaptive: return "adaptive";
    case AlphaMode::fixed: return "fixed";
    case AlphaMode::linear_decay: return "linear";
    case AlphaMode::exponential_decay: return "exponential";
  }
  return "?";
}
inline constexpr std::array<AlphaMode, 4> all_values(AlphaMode) {
  return {AlphaMode::adaptive, AlphaMode::fixed, AlphaMode::linear_decay, AlphaMode::exponential_decay};
}

struct LearnerConfig {
  double gamma = 0.9;           ///< discount γ
  double tau = 0.005;           ///< Polyak rate of the target critic
  double actor_lr = 3e-4;       ///< Adam learning rate of the actor
  double critic_lr = 3e-4;      ///< Adam learning rate of the critic
  double alpha_lr = 1e-3;       ///< Adam learning rate of ℓ_α = log α
  double target_divergence = 1.0;          ///< D̄ ≥ 0, COSIL (divergence units) [D3]
  std::optional<double> target_entropy;    ///< H̄, SAC; default −|A| (continuous), 0.7·ln|A| (discrete)
  double target_entropy_ratio = 0.7;       ///< β_H of the discrete default H̄ = β_H·ln|A|
  AlphaMode alpha_mode = AlphaMode::adaptive;
  double alpha_fixed = 1.0;     ///< α of AlphaMode::fixed
  double alpha_start = 1.0;     ///< α₀ of the decays
  double alpha_end = 0.0;       ///< α₁ of the decays (exponential: 1e-6 if left at 0)
  int memory_hidden = 128;      ///< LSTM/GRU width
  int mlp_hidden = 128;         ///< actor and critic MLP widths ([h, h])
  int observation_embedding = 32;  ///< vector observations (CNN domains: the CNN's width)
  int action_embedding = 8;
  int critic_shortcut = 40;     ///< continuous / vector critic shortcut width
  // TD3 (§2.7, [D6])
  double exploration_noise = 0.1;  ///< σ of the Gaussian noise on training actions
  double target_noise = 0.2;       ///< σ of the target-policy smoothing noise
  double target_noise_clip = 0.5;  ///< the smoothing noise is clipped to ±this
  int policy_delay = 1;            ///< actor and target steps every this many critic steps (1: the reference)
  CriticInput critic_input = CriticInput::history;  ///< every actor-critic method (§3.2)
  // continuous COSIL (§2.3, [D2])
  DivergenceForm divergence_form = DivergenceForm::paper;
  // the imitation + RL hybrids (§2.9–§2.11)
  double bc_weight = 0.5;       ///< BC+SAC: w_BC in [0, 1]
  double bc_fraction = 0.1;     ///< BC2SAC: p_BC in [0, 1], the share of the step budget spent on pure BC
  double advisor_alpha = 20.0;  ///< ADV-Off, ADV-On: α_adv >= 0 of the weight exp(−α_adv·d_aux) [D7]
  // the on-policy methods (§2.13)
  double gae_lambda = 0.95;     ///< λ of GAE(λ)
  int ppo_epochs = 4;           ///< passes over each rollout
  int ppo_minibatches = 4;      ///< minibatches of whole episodes per pass (at most the rollout's episodes)
  double ppo_clip = 0.2;        ///< ε of the clipped surrogate and of the value clipping
  double value_loss_coef = 0.5;  ///< c_v
  double entropy_coef = 0.01;   ///< c_e
  double max_grad_norm = 0.5;   ///< the global gradient norm is clipped to this (0: no clipping)
  PpoDecay ppo_decay = PpoDecay::constant;

  void validate() const {
    require(std::isfinite(gamma) && gamma >= 0 && gamma <= 1, "gamma", gamma, "must be in [0, 1]");
    require(std::isfinite(tau) && tau > 0 && tau <= 1, "tau", tau, "must be in (0, 1]");
    require(std::isfinite(actor_lr) && actor_lr > 0, "actor_lr", actor_lr, "must be > 0");
    require(std::isfinite(critic_lr) && critic_lr > 0, "critic_lr", critic_lr, "must be > 0");
    require(std::isfinite(alpha_lr) && alpha_lr > 0, "alpha_lr", alpha_lr, "must be > 0");
    require(std::isfinite(target_divergence) && target_divergence >= 0, "target_divergence", target_divergence,
            "must be >= 0 (a target divergence, in the divergence's units)");
    if (target_entropy) require(std::isfinite(*target_entropy), "target_entropy", *target_entropy, "must be finite");
    require(alpha_fixed >= 0 && std::isfinite(alpha_fixed), "alpha_fixed", alpha_fixed, "must be >= 0");
    require(alpha_start > 0 && std::isfinite(alpha_start), "alpha_start", alpha_start, "must be > 0");
    require(alpha_end >= 0 && std::isfinite(alpha_end), "alpha_end", alpha_end, "must be >= 0");
    require(memory_hidden >= 1, "memory_hidden", memory_hidden, "must be >= 1");
    require(mlp_hidden >= 1, "mlp_hidden", mlp_hidden, "must be >= 1");
    require(observation_embedding >= 1, "observation_embedding", observation_embedding, "must be >= 1");
    require(action_embedding >= 1, "action_embedding", action_embedding, "must be >= 1");
    require(critic_shortcut >= 1, "critic_shortcut", critic_shortcut, "must be >= 1");
    require(std::isfinite(exploration_noise) && exploration_noise >= 0, "exploration_noise", exploration_noise, "must be >= 0");
    require(std::isfinite(target_noise) && target_noise >= 0, "target_noise", target_noise, "must be >= 0");
    require(std::isfinite(target_noise_clip) && target_noise_clip >= 0, "target_noise_clip", target_noise_clip, "must be >= 0");
    require(policy_delay >= 1, "policy_delay", policy_delay, "must be >= 1");
    require(std::isfinite(bc_weight) && bc_weight >= 0 && bc_weight <= 1, "bc_weight", bc_weight, "must be in [0, 1]");
    require(std::isfinite(bc_fraction) && bc_fraction >= 0 && bc_fraction <= 1, "bc_fraction", bc_fraction, "must be in [0, 1]");
    require(std::isfinite(advisor_alpha) && advisor_alpha >= 0, "advisor_alpha", advisor_alpha, "must be >= 0");
    require(std::isfinite(gae_lambda) && gae_lambda >= 0 && gae_lambda <= 1, "gae_lambda", gae_lambda, "must be in [0, 1]");
    require(ppo_epochs >= 1, "ppo_epochs", ppo_epochs, "must be >= 1");
    require(ppo_minibatches >= 1, "ppo_minibatches", ppo_minibatches, "must be >= 1");
    require(std::isfinite(ppo_clip) && ppo_clip > 0, "ppo_clip", ppo_clip, "must be > 0");
    require(std::isfinite(value_loss_coef) && value_loss_coef >= 0, "value_loss_coef", value_loss_coef, "must be >= 0");
    require(std::isfinite(entropy_coef) && entropy_coef >= 0, "entropy_coef", entropy_coef, "must be >= 0");
    require(std::isfinite(max_grad_norm) && max_grad_norm >= 0, "max_grad_norm", max_grad_norm, "must be >= 0 (0: no clipping)");
  }
};

/// Every field of a LearnerConfig, in one place: `v(name, member, help)` for each. It drives the program's
/// command-line flags and --help, run.cfg, summary.json and reloading a run (cosil/train/run_record.hpp).
template <class C, class V>
  requires std::is_same_v<std::remove_const_t<C>, LearnerConfig>
void visit_fields(C& c, V&& v) {
  v("gamma", c.gamma, "discount gamma in [0, 1]");
  v("tau", c.tau, "Polyak rate of the target networks");
  v("actor_lr", c.actor_lr, "Adam learning rate of the actor");
  v("critic_lr", c.critic_lr, "Adam learning rate of the critic");
  v("alpha_lr", c.alpha_lr, "Adam learning rate of log alpha");
  v("target_divergence", c.target_divergence, "COSIL's target divergence D-bar >= 0, in the divergence's units");
  v("target_entropy", c.target_entropy, "SAC's target entropy H-bar (empty: -|A|, or ratio x ln|A| for discrete actions)");
  v("target_entropy_ratio", c.target_entropy_ratio, "discrete SAC: H-bar = ratio x ln|A|");
  v("alpha_mode", c.alpha_mode, "adaptive | fixed | linear | exponential");
  v("alpha_fixed", c.alpha_fixed, "alpha of the fixed mode");
  v("alpha_start", c.alpha_start, "alpha at the start of the decays");
  v("alpha_end", c.alpha_end, "alpha at the end of the decays (exponential: 1e-6 if 0)");
  v("memory_hidden", c.memory_hidden, "LSTM/GRU width (set by the memory type)");
  v("mlp_hidden", c.mlp_hidden, "actor and critic MLP widths");
  v("observation_embedding", c.observation_embedding, "observation embedding width (vector observations)");
  v("action_embedding", c.action_embedding, "previous-action embedding width");
  v("critic_shortcut", c.critic_shortcut, "critic shortcut width (vector observations)");
  v("exploration_noise", c.exploration_noise, "TD3: sigma of the exploration noise");
  v("target_noise", c.target_noise, "TD3: sigma of the target-policy smoothing noise");
  v("target_noise_clip", c.target_noise_clip, "TD3: clip of the smoothing noise");
  v("policy_delay", c.policy_delay, "TD3: actor and target steps every this many critic steps");
  v("critic_input", c.critic_input, "history | history+state: an asymmetric critic also reads the true state (training only)");
  v("divergence_form", c.divergence_form, "continuous COSIL: paper (-alpha D on tanh(m)) | reference (+alpha D on the pre-tanh mean)");
  v("bc_weight", c.bc_weight, "BC+SAC: weight w_BC in [0, 1] of the imitation loss");
  v("bc_fraction", c.bc_fraction, "BC2SAC: share p_BC in [0, 1] of the step budget spent on pure BC");
  v("advisor_alpha", c.advisor_alpha, "ADV-Off, ADV-On: alpha_adv >= 0 of the ADVISOR weight exp(-alpha_adv d_aux)");
  v("gae_lambda", c.gae_lambda, "PPO: lambda of GAE(lambda) in [0, 1]");
  v("ppo_epochs", c.ppo_epochs, "PPO: passes over each rollout");
  v("ppo_minibatches", c.ppo_minibatches, "PPO: minibatches of whole episodes per pass");
  v("ppo_clip", c.ppo_clip, "PPO: epsilon of the clipped surrogate and of the value clipping");
  v("value_loss_coef", c.value_loss_coef, "PPO: value-loss coefficient c_v");
  v("entropy_coef", c.entropy_coef, "PPO: entropy-bonus coefficient c_e");
  v("max_grad_norm", c.max_grad_norm, "PPO: clip of the global gradient norm (0: none)");
  v("ppo_decay", c.ppo_decay, "PPO: constant | linear (learning rates and epsilon decay linearly to 0 over the budget)");
}

}  // namespace cosil
