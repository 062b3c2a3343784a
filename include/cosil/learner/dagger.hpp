// cosil/learner/dagger.hpp — Dagger<Divergence, ActionSpace, Memory>: behaviour cloning on the learner's own
// rollouts, labelled online by the state expert (docs/algorithms.md §2.8; the paper calls it "DAgger").
//
//   using Bc = cosil::Dagger<cosil::CrossEntropy, cosil::Discrete<3>, cosil::memory::Lstm<128>>;
//   using BcC = cosil::Dagger<cosil::SquaredDistance, cosil::Box<1>>;
//
// Data: after the uniform-random warm-up, episodes with the learner's own stochastic policy (β = 0: the
// expert's actions are never executed); every observation carries μ(s_t). One update on B whole episodes:
//   L_BC = ⟨D(μ_t, π_t)⟩ over the valid transition slots t (masked and aligned [D5]), one Adam step.
// Discrete: the divergence on the categorical (cross-entropy by default, −log π_t(a*_t)). Continuous: the
// squared distance on tanh(m_t) (§5 item 1), so the log-std head gets no gradient and the exploration std stays
// near exp(0). No critic is built or evaluated.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <filesystem>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/divergence/divergence.hpp"
#include "cosil/learner/acting.hpp"
#include "cosil/learner/agent.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/learner/networks.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/serialize.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// @tparam DivergenceT   CrossEntropy / Kl / TotalVariation (Discrete) or SquaredDistance (Box): the imitation loss
/// @tparam ActionSpaceT  Discrete<N> or Box<D>
/// @tparam MemoryT       memory::Lstm<H> (default), memory::Gru<H> or memory::None
/// @tparam S             float (default) or double
template <Divergence DivergenceT, ActionSpace ActionSpaceT, memory::Memory MemoryT = memory::Lstm<128>, class S = float>
class Dagger : public ActorActing<Dagger<DivergenceT, ActionSpaceT, MemoryT, S>, ActionSpaceT, S> {
  friend class ActorActing<Dagger, ActionSpaceT, S>;

 public:
  static_assert(DivergenceT::uses_expert, "DAgger imitates the expert: use CrossEntropy, Kl, TotalVariation or SquaredDistance");
  static_assert(DivergenceT::discrete == ActionSpaceT::is_discrete,
                "this divergence is for the other kind of action space (CrossEntropy/Kl/TotalVariation: Discrete; "
                "SquaredDistance: Box)");
  using Divergence = DivergenceT;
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
  static constexpr const char* method = "dagger";
  static constexpr bool needs_expert = true;
  static constexpr Sampling sampling = MemoryT::markovian ? Sampling::transitions : Sampling::episodes;
  static constexpr Exploration exploration = Exploration::stochastic_policy;
  /// bc_loss ⟨D(μ_t, π_t)⟩, in the divergence's units.
  static constexpr std::array<const char*, 1> statistic_names{"bc_loss"};

  Dagger(const ObservationShape& shape, const LearnerConfig& config, std::uint64_t seed)
      : config_(validated_for<MemoryT>(config)), shape_(shape) {
    require(shape.size >= 1, "observation size", shape.size, "must be >= 1");
    require(config_.critic_input == CriticInput::history, "critic_input", to_string(config_.critic_input),
            "DAgger has no critic (the option is for the actor-critic methods)");
    Rng init(seed ^ 0x5eedULL);
    actor_ = Actor<S, Rnn>(shape, action_dim, discrete ? action_dim : 2 * action_dim, config_, init);
    actor_params_ = nn::parameters_of<S>(actor_, "actor");
    actor_adam_ = nn::Adam<S>(actor_params_, {config_.actor_lr});
  }

  template <class ObservationSpaceT>
  static Dagger for_observations(const LearnerConfig& config, std::uint64_t seed) {
    return Dagger(ObservationShape::of<ObservationSpaceT>(), config, seed);
  }
  /// For environment E: its observations and, with critic_input = history+state, its state's features.
  template <Env E>
  static Dagger for_env(const LearnerConfig& config, std::uint64_t seed) {
    return Dagger(shape_for<E>(config), config, seed);
  }

  Dagger(const Dagger&) = delete;  // the parameter list points into this object
  Dagger& operator=(const Dagger&) = delete;

  const LearnerConfig& config() const { return config_; }
  long updates() const { return updates_; }
  const nn::ParameterList<S>& actor_parameters() const { return actor_params_; }
  /// The first parameter holding a NaN or an infinity, by name; empty when all are finite.
  std::string_view non_finite_parameter() const { return nn::first_non_finite(actor_params_); }

  void reserve(int observation_slots) { reserved_ = std::max(reserved_, observation_slots); }
  void set_progress(long, long) {}

  Statistics update(const EpisodeBatch<S>& b) {
    const int n1 = b.observation_slots, n0 = b.transitions;
    require_batch_fits(b, shape_);
    const int cap = std::max(reserved_, n1);
    const auto obs = b.observations.leftCols(n1);
    const auto prev = b.previous_actions.leftCols(n1);
    const S inv_n = S(1) / static_cast<S>(n0);
    actor_.forward(b.layout, prev, obs, actor_ws_);
    const auto out = actor_.output(actor_ws_);
    nn::reserve_cols(actor_ws_.d_out, actor_.outputs(), cap);
    actor_ws_.d_out.leftCols(n1).setZero();
    double loss = 0;
    if constexpr (discrete) {
      categorical_.forward(out);
      nn::reserve_cols(d_probs_, action_dim, cap);
      nn::reserve_cols(d_log_probs_, action_dim, cap);
      d_probs_.leftCols(n1).setZero();
      d_log_probs_.leftCols(n1).setZero();
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)], expert = b.expert_index[static_cast<std::size_t>(k)];
        loss += static_cast<double>(DivergenceT::template value<S>(categorical_.probs.col(k), categorical_.log_probs.col(k), expert));
        DivergenceT::template gradient<S>(categorical_.probs.col(k), categorical_.log_probs.col(k), expert, inv_n, d_probs_.col(k),
                                          d_log_probs_.col(k));
      }
      categorical_.backward(d_probs_.leftCols(n1), d_log_probs_.leftCols(n1), actor_ws_.d_out.leftCols(n1));
    } else {
      nn::reserve_cols(deterministic_, action_dim, cap);
      nn::reserve_cols(d_deterministic_, action_dim, cap);
      for (int c = 0; c < n0; ++c) {
        const int k = b.now[static_cast<std::size_t>(c)];
        deterministic_.col(k) = out.col(k).head(action_dim).array().tanh();
        d_deterministic_.col(k).setZero();
        S unused = 0;
        loss += static_cast<double>(DivergenceT::template value<S>(deterministic_.col(k), S(0), b.expert_actions.col(k)));
        DivergenceT::template gradient<S>(deterministic_.col(k), S(0), b.expert_actions.col(k), inv_n, d_deterministic_.col(k), unused);
        // ∂tanh(m)/∂m = 1 − tanh²(m); the log-std rows of d_out stay zero
        actor_ws_.d_out.col(k).head(action_dim) =
            d_deterministic_.col(k).array() * (S(1) - deterministic_.col(k).array().square());
      }
    }
    nn::zero_grad(actor_params_);
    actor_.backward(b.layout, prev, obs, actor_ws_);
    actor_adam_.step();
    ++updates_;
    Statistics stats;
    stats.add("bc_loss", loss / n0);
    return stats;
  }

  // ---- acting: initial_state, act, act_batch, save_policy and load_policy come from ActorActing
  // (cosil/learner/acting.hpp), over actor_ with policy_head.

  // ---- persistence ---------------------------------------------------------------------------------------
  /// The actor (DAgger has no other network), its Adam state and the update count.
  void write_checkpoint(CheckpointWriter& w) const {
    using C = detail::AgentCheckpoint;
    C::write_identity(w, identity());
    C::write_parameters(w, actor_params_);
    C::write_optimiser(w, "actor", actor_adam_);
    w.section("agent.state").put_le<std::int64_t>(updates_);
  }
  void read_checkpoint(const CheckpointReader& r) {
    using C = detail::AgentCheckpoint;
    C::check_identity(r, identity());
    io::Reader st = r.section("agent.state");
    const auto updates = st.get_le<std::int64_t>();
    st.expect_end();
    if (updates < 0) throw IoError(st.what + ": an update count of " + std::to_string(updates) + " (corrupt)");
    C::read_parameters(r, actor_params_);
    C::read_optimiser(r, "actor", actor_adam_);
    updates_ = static_cast<long>(updates);
  }

 private:
  static std::string identity() {
    return detail::AgentCheckpoint::identity(std::string(method) + " (" + DivergenceT::name + ")", sizeof(S), discrete, action_dim, MemoryT::name);
  }

  LearnerConfig config_;
  ObservationShape shape_;
  Actor<S, Rnn> actor_;
  nn::ParameterList<S> actor_params_;
  nn::Adam<S> actor_adam_;
  long updates_ = 0;
  int reserved_ = 0;
  ActorWorkspace<S, Rnn> actor_ws_;
  ActingWorkspace<S, Rnn> acting_;
  nn::Categorical<S> categorical_;
  nn::Matrix<S> d_probs_, d_log_probs_, deterministic_, d_deterministic_;
};

}  // namespace cosil
