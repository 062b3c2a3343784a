// cosil/learner/td3.hpp — Td3<ActionSpace, Memory>: recurrent (or, with memory::None, Markovian) TD3
// (docs/algorithms.md §2.7, [D6]).
//
//   using Td3 = cosil::Td3<cosil::Box<1>, cosil::memory::Lstm<128>>;
//
// The actor is deterministic, π(h) = tanh(f(h)); a target actor π̄ and a target critic are full copies made at
// construction. One update on a batch of B whole episodes:
//   1. smoothed target action ã_{t+1} = clip(π̄(h_{t+1}) + clip(ε, −c, c), −1, 1), ε ~ N(0, σ_target²) per
//      dimension (σ_target = 0.2, c = 0.5);
//   2. y_t = r_t + γ(1 − d_t)·min_i Q̄_i(h_{t+1}, ã_{t+1}); no gradient;
//   3. critic loss Σ_i ⟨(Q_i(h_t, a_t) − y_t)²⟩, one Adam step;
//   4. every policy_delay-th update (default 1, the reference): actor loss ⟨−min_i Q_i(h_t, π(h_t))⟩ through the
//      just-updated critic (only ∂Q/∂a), one Adam step; then Polyak averaging of the target actor and the
//      target critic (τ = 0.005).
// No α, no expert. Training episodes act with π(h) + N(0, 0.1²), clipped (rollout::GaussianNoise).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/agent.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/serialize.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// @tparam ActionSpaceT  Box<D> (TD3 is for continuous actions)
/// @tparam MemoryT       memory::Lstm<H> (default), memory::Gru<H>, or memory::None (Markovian TD3, §2.12)
/// @tparam S             float (default) or double
template <ActionSpace ActionSpaceT = Box<1>, memory::Memory MemoryT = memory::Lstm<128>, class S = float>
class Td3 : public ActorActing<Td3<ActionSpaceT, MemoryT, S>, ActionSpaceT, S> {
  friend class ActorActing<Td3, ActionSpaceT, S>;

 public:
  static_assert(!ActionSpaceT::is_discrete, "TD3 is for continuous action spaces (Box<D>)");
  using Space = ActionSpaceT;
  using Memory = MemoryT;
  using Action = typename ActionSpaceT::Action;
  using Rnn = typename MemoryT::template Layer<S>;
  using Scalar = S;
  using ActingState = cosil::ActingState<S>;
  static constexpr int action_dim = ActionSpaceT::size;
  /// The actor's output layer (acting, ActorActing).
  static constexpr PolicyHead policy_head = PolicyHead::deterministic_tanh;
  // The Agent concept (cosil/learner/agent.hpp)
  static constexpr const char* method = "td3";
  static constexpr bool needs_expert = false;
  static constexpr Sampling sampling = MemoryT::markovian ? Sampling::transitions : Sampling::episodes;
  static constexpr Exploration exploration = Exploration::gaussian_noise;
  /// critic_loss Σ_i ⟨(Q_i − y)²⟩; actor_loss ⟨−min_i Q_i(h, π(h))⟩ of the latest actor step; q ⟨min_i Q_i(h_t, a_t)⟩.
  static constexpr std::array<const char*, 3> statistic_names{"critic_loss", "actor_loss", "q"};

  Td3(const ObservationShape& shape, const LearnerConfig& config, std::uint64_t seed)
      : config_(validated_for<MemoryT>(config)), shape_(shape), rng_(seed) {
    require(shape.size >= 1, "observation size", shape.size, "must be >= 1");
    Rng init(seed ^ 0x5eedULL);
    actor_ = Actor<S, Rnn>(shape, action_dim, action_dim, config_, init);
    critic_ = Critic<S, Rnn>(shape, action_dim, false, config_, init);
    actor_target_ = actor_;  // exact copies at construction (§3.4)
    critic_target_ = critic_;
    actor_params_ = nn::parameters_of<S>(actor_, "actor");
    critic_params_ = nn::parameters_of<S>(critic_, "critic");
    actor_target_params_ = nn::parameters_of<S>(actor_target_, "actor_target");
    critic_target_params_ = nn::parameters_of<S>(critic_target_, "critic_target");
    actor_adam_ = nn::Adam<S>(actor_params_, {config_.actor_lr});
    critic_adam_ = nn::Adam<S>(critic_params_, {config_.critic_lr});
  }

  template <class ObservationSpaceT>
  static Td3 for_observations(const LearnerConfig& config, std::uint64_t seed) {
    return Td3(ObservationShape::of<ObservationSpaceT>(), config, seed);
  }
  /// For environment E: its observations and, with critic_input = history+state, its state's features.
  template <Env E>
  static Td3 for_env(const LearnerConfig& config, std::uint64_t seed) {
    return Td3(shape_for<E>(config), config, seed);
  }

  Td3(const Td3&) = delete;  // the parameter lists point into this object
  Td3& operator=(const Td3&) = delete;

  const LearnerConfig& config() const { return config_; }
  long updates() const { return updates_; }
  double exploration_noise() const { return config_.exploration_noise; }
  const nn::ParameterList<S>& actor_parameters() const { return actor_params_; }
  const nn::ParameterList<S>& critic_parameters() const { return critic_params_; }
  const nn::ParameterList<S>& actor_target_parameters() const { return actor_target_params_; }
  const nn::ParameterList<S>& critic_target_parameters() const { return critic_target_params_; }
  /// The first parameter holding a NaN or an infinity, by name; empty when all are finite.
  std::string_view non_finite_parameter() const {
    for (const auto* list : {&actor_params_, &critic_params_, &actor_target_params_, &critic_target_params_})
      if (const auto name = nn::first_non_finite(*list); !name.empty()) return name;
    return {};
  }
  /// Features of the true state the critic reads (critic_input = history+state); 0 for the history-only critic.
  int critic_state_size() const { return critic_.state_size(); }

  void reserve(int observation_slots) { reserved_ = std::max(reserved_, observation_slots); }
  void set_progress(long, long) {}  // no step-dependent schedule

  /// One update. `noise` (|A| × N_obs), when given, holds the standard-normal draws z of the smoothing noise
  /// ε = σ_target·z instead of drawing them (reference checks).
  Statistics update(const EpisodeBatch<S>& b, const nn::Matrix<S>* noise = nullptr) {
    const int n1 = b.observation_slots, n0 = b.transitions, B = b.episodes();
    require_batch_fits(b, shape_);
    if (noise != nullptr)
      require(noise->rows() == action_dim && noise->cols() >= n1, "update noise columns", noise->cols(),
              "must cover every observation slot of the batch");
    const int cap = std::max(reserved_, n1);
    const auto obs = b.observations.leftCols(n1);
    const auto prev = b.previous_actions.leftCols(n1);
    const S inv_n = S(1) / static_cast<S>(n0);

    // 1.–2. target with the target actor (smoothed) and the target critic at the next observations; the two
    // memories read the batch and nothing of each other, so on two threads they run at once (nn::run_concurrently)
    nn::run_concurrently(
        [&] {
          actor_target_.forward(b.layout, prev, obs, target_actor_ws_);
          nn::reserve_cols(actions_, action_dim, cap);
          const auto out = actor_target_.output(target_actor_ws_);
          const S sigma = static_cast<S>(config_.target_noise), clip = static_cast<S>(config_.target_noise_clip);
          for (int c = 0; c < n0; ++c)
            for (int j = 0; j < action_dim; ++j) {
              const int k = c + B;
              const S z = noise != nullptr ? (*noise)(j, k) : static_cast<S>(rng_.normal());
              const S eps = std::clamp(sigma * z, -clip, clip);
              actions_(j, c) = std::clamp(std::tanh(out(j, k)) + eps, S(-1), S(1));
            }
        },
        [&] { critic_target_.forward_history(b.layout, prev, obs, target_ws_); });
    next_cols_.resize(static_cast<std::size_t>(n0));
    for (int c = 0; c < n0; ++c) next_cols_[static_cast<std::size_t>(c)] = c + B;
    critic_target_.forward_heads(obs, next_cols_, &actions_, target_ws_, &b.states);
    nn::reserve_cols(y_, 1, cap);
    {
      const auto q1 = critic_target_.q_output(target_ws_, 0), q2 = critic_target_.q_output(target_ws_, 1);
      for (int c = 0; c < n0; ++c)
        y_(0, c) = b.rewards(0, c) + static_cast<S>(config_.gamma) * (S(1) - b.terminals(0, c)) * std::min(q1(0, c), q2(0, c));
    }

    // 3. critic step
    critic_.forward_history(b.layout, prev, obs, critic_ws_);
    critic_.forward_heads(obs, b.now, &b.actions, critic_ws_, &b.states);
    double critic_loss = 0, q_mean = 0;
    {
      const auto q1 = critic_.q_output(critic_ws_, 0), q2 = critic_.q_output(critic_ws_, 1);
      for (int i = 0; i < 2; ++i) {
        nn::reserve_cols(critic_ws_.dq[i], 1, cap);
        const auto q = critic_.q_output(critic_ws_, i);
        for (int c = 0; c < n0; ++c) {
          const S err = q(0, c) - y_(0, c);
          critic_loss += static_cast<double>(err) * err;
          critic_ws_.dq[i](0, c) = S(2) * err * inv_n;
        }
      }
      for (int c = 0; c < n0; ++c) q_mean += static_cast<double>(std::min(q1(0, c), q2(0, c)));
    }
    nn::zero_grad(critic_params_);
    critic_.backward(b.layout, prev, obs, b.now, critic_ws_);
    critic_adam_.step();

    // 4. delayed actor step through the just-updated critic, then the target networks
    ++updates_;
    if (updates_ % config_.policy_delay == 0) {
      actor_loss_ = actor_step(b, n1, n0, cap, inv_n);
      nn::polyak_average(critic_target_params_, critic_params_, static_cast<S>(config_.tau));
      nn::polyak_average(actor_target_params_, actor_params_, static_cast<S>(config_.tau));
    }
    Statistics stats;
    stats.add("critic_loss", critic_loss / n0);
    stats.add("actor_loss", actor_loss_);
    stats.add("q", q_mean / n0);
    return stats;
  }

  // ---- acting: initial_state, act, act_batch, save_policy and load_policy come from ActorActing
  // (cosil/learner/acting.hpp), over actor_ with policy_head.

  // ---- persistence ---------------------------------------------------------------------------------------
  /// Actor, critic and both target networks; both Adam states; the update count (the policy delay's phase),
  /// the last actor loss (reported until the next actor step) and the target smoothing noise's random stream.
  void write_checkpoint(CheckpointWriter& w) const {
    using C = detail::AgentCheckpoint;
    C::write_identity(w, identity());
    C::write_parameters(w, all_parameters());
    C::write_optimiser(w, "actor", actor_adam_);
    C::write_optimiser(w, "critic", critic_adam_);
    io::Bytes& st = w.section("agent.state");
    st.put_le<std::int64_t>(updates_);
    st.put_f64(actor_loss_);
    put_rng(st, rng_);
  }
  void read_checkpoint(const CheckpointReader& r) {
    using C = detail::AgentCheckpoint;
    C::check_identity(r, identity());
    io::Reader st = r.section("agent.state");
    const auto updates = st.get_le<std::int64_t>();
    const double actor_loss = st.get_f64();
    Rng rng;
    get_rng(st, rng);
    st.expect_end();
    if (updates < 0) throw IoError(st.what + ": an update count of " + std::to_string(updates) + " (corrupt)");
    C::read_parameters(r, all_parameters());
    C::read_optimiser(r, "actor", actor_adam_);
    C::read_optimiser(r, "critic", critic_adam_);
    updates_ = static_cast<long>(updates);
    actor_loss_ = actor_loss;
    rng_ = rng;
  }

 private:
  static std::string identity() {
    return detail::AgentCheckpoint::identity(method, sizeof(S), false, action_dim, MemoryT::name);
  }
  nn::ParameterList<S> all_parameters() const {
    nn::ParameterList<S> all = actor_params_;
    for (const auto* list : {&critic_params_, &actor_target_params_, &critic_target_params_}) all.insert(all.end(), list->begin(), list->end());
    return all;
  }

  /// L_π = ⟨−min_i Q_i(h_t, π(h_t))⟩ (min of both heads [D6]); one Adam step on the actor. Returns L_π.
  double actor_step(const EpisodeBatch<S>& b, int n1, int n0, int cap, S inv_n) {
    const auto obs = b.observations.leftCols(n1);
    const auto prev = b.previous_actions.leftCols(n1);
    actor_.forward(b.layout, prev, obs, actor_ws_);
    const auto out = actor_.output(actor_ws_);
    for (int c = 0; c < n0; ++c)
      for (int j = 0; j < action_dim; ++j) actions_(j, c) = std::tanh(out(j, b.now[static_cast<std::size_t>(c)]));
    critic_.forward_history(b.layout, prev, obs, critic_ws_);
    critic_.forward_heads(obs, b.now, &actions_, critic_ws_, &b.states);
    double loss = 0;
    const auto q1 = critic_.q_output(critic_ws_, 0), q2 = critic_.q_output(critic_ws_, 1);
    for (int i = 0; i < 2; ++i) critic_ws_.dq[i].leftCols(n0).setZero();
    for (int c = 0; c < n0; ++c) {
      const int i = q1(0, c) <= q2(0, c) ? 0 : 1;  // ∂ min(Q1, Q2) goes to the smaller head
      critic_ws_.dq[i](0, c) = -inv_n;
      loss -= static_cast<double>(std::min(q1(0, c), q2(0, c)));
    }
    const auto dA = critic_.action_gradient(critic_ws_, n0);
    nn::reserve_cols(actor_ws_.d_out, action_dim, cap);
    actor_ws_.d_out.leftCols(n1).setZero();
    for (int c = 0; c < n0; ++c) {
      const int k = b.now[static_cast<std::size_t>(c)];
      for (int j = 0; j < action_dim; ++j) actor_ws_.d_out(j, k) = dA(j, c) * (S(1) - actions_(j, c) * actions_(j, c));
    }
    nn::zero_grad(actor_params_);
    actor_.backward(b.layout, prev, obs, actor_ws_);
    actor_adam_.step();
    return loss / n0;
  }

  LearnerConfig config_;
  ObservationShape shape_;
  Rng rng_;  // the target-policy smoothing noise
  Actor<S, Rnn> actor_, actor_target_;
  Critic<S, Rnn> critic_, critic_target_;
  nn::ParameterList<S> actor_params_, critic_params_, actor_target_params_, critic_target_params_;
  nn::Adam<S> actor_adam_, critic_adam_;
  long updates_ = 0;
  int reserved_ = 0;
  double actor_loss_ = std::nan("");  // until the first actor step

  ActorWorkspace<S, Rnn> actor_ws_, target_actor_ws_;
  CriticWorkspace<S, Rnn> critic_ws_, target_ws_;
  ActingWorkspace<S, Rnn> acting_;
  nn::Matrix<S> actions_, y_;
  std::vector<int> next_cols_;
};

}  // namespace cosil
