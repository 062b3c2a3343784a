// cosil/learner/networks.hpp — the recurrent actor and twin critic of docs/algorithms.md §3.1–§3.4.
//
//   history   x_k = [ReLU(Linear(|A| → 8))(ā_k), encoder(o_k)] → LSTM/GRU(128), zero initial state
//   actor     MLP [128, 128] on [h_k, shortcut(o_k)] → logits (discrete) or [mean; log-std] (continuous)
//   critic    own history; shortcut ReLU(Linear(obs + |A| → 40))([o_k, a]) (continuous) or encoder(o_k)
//             (discrete); with an asymmetric critic also ReLU(Linear(|s| → 32))(s_k), the true state's
//             features; two Q heads MLP [128, 128] → 1 (continuous) or |A| (discrete)
// Actor and critic have separate memories and encoders (no sharing). Encoders: ReLU(Linear(obs → 32)) for
// vectors, the Minigrid CNN (64) for 7×7×3 grids (§3.3).
#pragma once

#include <span>
#include <string>
#include <type_traits>
#include <vector>

#include "cosil/core/concepts.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/state_features.hpp"
#include "cosil/learner/config.hpp"
#include "cosil/memory/memory.hpp"
#include "cosil/nn/encoder.hpp"
#include "cosil/nn/init.hpp"
#include "cosil/nn/mlp.hpp"
#include "cosil/replay/batch.hpp"

namespace cosil {

/// The observation's structure as the networks see it: a flat vector, or an image (HWC); and the number of
/// features of the true state an asymmetric critic reads (0: none).
struct ObservationShape {
  int size = 0;
  nn::ImageShape image{};  ///< all zero for vector observations
  int state_size = 0;      ///< critic_input = history+state only
  bool is_image() const { return image.size() > 0; }

  template <class ObservationSpaceT>
  static ObservationShape of() {
    ObservationShape s;
    s.size = ObservationSpaceT::size;
    constexpr auto shape = ObservationSpaceT::shape;
    if constexpr (shape.size() == 3) s.image = {shape[0], shape[1], shape[2]};
    return s;
  }
};

/// The shapes an agent for environment E needs under `config`: E's observations, and with
/// critic_input = history+state the size of E's state features (refused, naming critic_input, when E has none).
template <Env E>
ObservationShape shape_for(const LearnerConfig& config) {
  ObservationShape s = ObservationShape::of<observation_space_t<E>>();
  if (config.critic_input == CriticInput::history_and_state) {
    if constexpr (FeaturedEnv<E>) s.state_size = state_feature_size_v<E>;
    else
      require(false, "critic_input", to_string(config.critic_input),
              "this environment exposes no state with features (an asymmetric critic needs a PrivilegedEnv whose "
              "State has features(), cosil/core/state_features.hpp)");
  }
  return s;
}

/// `config` validated (a bad value names itself), with the memory width of M: the memory type decides it.
template <memory::Memory M>
LearnerConfig validated_for(const LearnerConfig& config) {
  config.validate();
  LearnerConfig c = config;
  c.memory_hidden = M::hidden;
  return c;
}

/// Refuses a batch that networks for `shape` cannot take: no transition, or observations of another size.
template <class S>
void require_batch_fits(const EpisodeBatch<S>& b, const ObservationShape& shape) {
  require(b.transitions >= 1, "batch transitions", b.transitions, "must be >= 1");
  require(b.observations.rows() == shape.size, "batch observation size", b.observations.rows(),
          "does not match the agent's observation size");
}

template <class S>
struct EncoderWorkspace {
  nn::MlpWorkspace<S> mlp;
  nn::ConvEncoderWorkspace<S> conv;
  nn::MlpWorkspace<S> extra;  // an image encoder's extra inputs (the pixel critic's action)
  nn::Matrix<S> joined;       // [CNN(o); ReLU(Linear(extra))]
  nn::Matrix<S> gathered, d_gathered;  // forward_columns' input: [o; extra] at the columns (vector), the extra (image)
  nn::Index columns = 0, extra_rows = 0;
};

/// The observation encoders of §3.3: ReLU(Linear(in → width)) for vectors (the extra inputs, a continuous critic's
/// action, join the observation's); for images the Minigrid CNN (7×7×3 → 64) or the Block-Picking CNN (84×84×3 →
/// `width`, 128 by default). An image encoder takes extra inputs as a branch of its own, ReLU(Linear(extra →
/// extra_width)), joined below the CNN's features: the pixel critic's shortcut [CNN(o), ReLU(Linear(|A| → 16))(a)]
/// (§3.2, 144 wide).
template <class S>
class ObservationEncoder {
 public:
  ObservationEncoder() = default;
  ObservationEncoder(const ObservationShape& shape, int vector_width, Rng& rng, int extra_inputs = 0, int extra_width = 0) {
    if (shape.is_image()) {
      if (shape.image == nn::ImageShape{7, 7, 3}) conv_ = nn::ConvEncoder<S>::minigrid();
      else if (shape.image == nn::ImageShape{84, 84, 3}) conv_ = nn::ConvEncoder<S>::pixels(vector_width);
      else
        require(false, "image observation size", shape.size,
                "the learner's CNN encoders take 7x7x3 Minigrid views or 84x84x3 Block-Picking images");
      for (auto& c : conv_.convolutions()) nn::init_pytorch_default(c, rng);
      if (auto* l = conv_.linear()) nn::init_pytorch_default(*l, rng);
      image_ = true;
      if (extra_inputs > 0) {
        require(extra_width >= 1, "encoder extra width", extra_width, "an image encoder's extra inputs need a width >= 1");
        extra_ = nn::Mlp<S>(extra_inputs, {}, extra_width, true);
        nn::init_pytorch_default(extra_.layer(0), rng);
        extra_inputs_ = extra_inputs;
      }
    } else {
      mlp_ = nn::Mlp<S>(shape.size + extra_inputs, {}, vector_width, true);
      nn::init_pytorch_default(mlp_.layer(0), rng);
    }
  }
  int out() const { return static_cast<int>(image_ ? conv_.out() + (extra_inputs_ > 0 ? extra_.out() : 0) : mlp_.out()); }
  int in() const { return static_cast<int>(image_ ? conv_.in() + extra_inputs_ : mlp_.in()); }

  /// The encoder on X's columns: a vector encoder on [o; extra inputs], an image encoder on the images alone — one
  /// with extra inputs (the pixel critic's shortcut) runs through forward_columns, which reads the images in place
  /// and joins the extra branch.
  void forward(const nn::ConstRef<S>& X, EncoderWorkspace<S>& ws) const {
    if (!image_) return mlp_.forward(X, ws.mlp);
    require(extra_inputs_ == 0, "image encoder extra inputs", extra_inputs_,
            "are joined by forward_columns (the pixel critic's shortcut), not by forward");
    conv_.forward(X.topRows(conv_.in()), ws.conv);
  }
  nn::ConstRef<S> output(EncoderWorkspace<S>& ws) const {
    if (!image_) return mlp_.output(ws.mlp);
    if (extra_inputs_ == 0) return conv_.output(ws.conv);
    return ws.joined.leftCols(ws.conv.columns);
  }
  /// The backward of forward: parameter gradients (when `params`), and dX when given — a vector encoder's inputs
  /// only: an image encoder has no input gradient, the pixels being data.
  void backward(const nn::ConstRef<S>& X, EncoderWorkspace<S>& ws, const nn::ConstRef<S>& dOut,
                nn::MutRef<S>* dX = nullptr, bool params = true) {
    if (!image_) return mlp_.backward(X, ws.mlp, dOut, dX, params);
    require(extra_inputs_ == 0, "image encoder extra inputs", extra_inputs_,
            "are joined by forward_columns, whose backward is backward_columns");
    if (params) conv_.backward(ws.conv, dOut);
  }
  /// The encoder at X's columns `cols` (sample c is X(:, cols[c])), with `extra` (its extra inputs × n) as the
  /// extra inputs of an encoder that takes them (null otherwise). An image encoder reads the images in place — the
  /// pixel critic's shortcut at the transition slots copies no image — and keeps a copy of the small extra block;
  /// a vector encoder gathers [X(:, cols); extra] into ws.gathered. backward_columns is the matching backward.
  void forward_columns(const nn::ConstRef<S>& X, std::span<const int> cols, const nn::Matrix<S>* extra,
                       EncoderWorkspace<S>& ws) const {
    const nn::Index n = static_cast<nn::Index>(cols.size()), o = X.rows();
    const nn::Index extra_rows = image_ ? extra_inputs_ : mlp_.in() - o;
    require(extra_rows >= 0, "encoder input size", o, "is larger than the encoder's input");
    require(extra_rows == 0 ? extra == nullptr : extra != nullptr && extra->rows() == extra_rows && extra->cols() >= n,
            "encoder extra inputs", extra ? extra->rows() : 0, "do not match the encoder's extra inputs");
    ws.columns = n;
    ws.extra_rows = extra_rows;
    if (!image_) {
      nn::reserve_cols(ws.gathered, mlp_.in(), n);
      for (nn::Index c = 0; c < n; ++c) ws.gathered.col(c).head(o) = X.col(cols[static_cast<std::size_t>(c)]);
      if (extra_rows > 0) ws.gathered.bottomRows(extra_rows).leftCols(n) = extra->leftCols(n);
      return mlp_.forward(ws.gathered.leftCols(n), ws.mlp);
    }
    conv_.forward(X, ws.conv, cols);
    if (extra_rows == 0) return;
    nn::reserve_cols(ws.gathered, extra_rows, n);
    ws.gathered.leftCols(n) = extra->leftCols(n);
    extra_.forward(ws.gathered.leftCols(n), ws.extra);
    nn::reserve_cols(ws.joined, out(), n);
    ws.joined.topRows(conv_.out()).leftCols(n) = conv_.output(ws.conv);
    ws.joined.bottomRows(extra_.out()).leftCols(n) = extra_.output(ws.extra);
  }
  /// The backward of forward_columns: parameter gradients when `params`; with `extra_gradient`, the gradient
  /// w.r.t. the extra inputs too, returned as a block of ws.d_gathered (extra rows × n; empty without).
  auto backward_columns(EncoderWorkspace<S>& ws, const nn::ConstRef<S>& dOut, bool extra_gradient, bool params = true) {
    const nn::Index n = ws.columns, e = ws.extra_rows;
    const nn::Index rows = image_ ? e : mlp_.in();  // ws.gathered's rows
    nn::reserve_cols(ws.d_gathered, rows, n);
    nn::MutRef<S> dx = ws.d_gathered.leftCols(n);
    nn::MutRef<S>* want = extra_gradient && e > 0 ? &dx : nullptr;
    if (!image_) {
      mlp_.backward(ws.gathered.leftCols(n), ws.mlp, dOut, want, params);
    } else {
      if (params) conv_.backward(ws.conv, dOut.topRows(conv_.out()));
      if (e > 0) extra_.backward(ws.gathered.leftCols(n), ws.extra, dOut.bottomRows(extra_.out()), want, params);
    }
    return ws.d_gathered.bottomRows(e).leftCols(n);
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    if (!image_) return mlp_.for_each_parameter(prefix, f);
    conv_.for_each_parameter(prefix, f);
    if (extra_inputs_ > 0) extra_.for_each_parameter(nn::join_name(prefix, "action"), f);
  }

 private:
  bool image_ = false;
  int extra_inputs_ = 0;
  nn::Mlp<S> mlp_, extra_;
  nn::ConvEncoder<S> conv_;
};

template <class S, class Rnn>
struct HistoryWorkspace {
  nn::MlpWorkspace<S> action;
  EncoderWorkspace<S> observation;
  nn::Matrix<S> input, d_input;
  nn::RecurrentWorkspace<S> memory;
};

/// [previous-action embedding, observation encoding] → recurrent memory (§3.1, [D8]: no reward input).
/// With memory::None (Rnn = memory::NoLayer) there is no history branch: no parameters, a 0-row output.
template <class S, class Rnn>
class History {
 public:
  static constexpr bool markovian = std::is_same_v<Rnn, memory::NoLayer<S>>;

  History() = default;
  History(const ObservationShape& shape, int action_dim, const LearnerConfig& cfg, Rng& rng) {
    if constexpr (!markovian) {
      action_ = nn::Mlp<S>(action_dim, {}, cfg.action_embedding, true);
      observation_ = ObservationEncoder<S>(shape, cfg.observation_embedding, rng);
      memory_ = Rnn(cfg.action_embedding + observation_.out(), cfg.memory_hidden);
      nn::init_pytorch_default(action_.layer(0), rng);
      nn::init_recurrent(memory_, rng);
    } else {
      (void)shape, (void)action_dim, (void)cfg, (void)rng;
    }
  }
  int hidden() const {
    if constexpr (markovian) return 0;
    else return static_cast<int>(memory_.hidden());
  }

  void forward(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs,
               HistoryWorkspace<S, Rnn>& ws) const {
    if constexpr (markovian) {
      (void)layout, (void)prev_actions;
      ws.memory.hidden.resize(0, obs.cols());  // no elements: never allocates
      ws.memory.columns = obs.cols();
    } else {
      embed(prev_actions, obs, ws);
      memory_.forward(layout, ws.input.leftCols(obs.cols()), ws.memory);
    }
  }
  auto output(HistoryWorkspace<S, Rnn>& ws) const {
    if constexpr (markovian) return ws.memory.hidden.leftCols(ws.memory.columns);
    else return memory_.output(ws.memory);
  }

  /// Parameter gradients from dH (hidden × N_obs). The inputs are batch data: no input gradient.
  void backward(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs,
                HistoryWorkspace<S, Rnn>& ws, const nn::ConstRef<S>& dH) {
    if constexpr (!markovian) {
      const nn::Index n = obs.cols(), ea = action_.out();
      nn::reserve_cols(ws.d_input, ws.input.rows(), n);
      nn::MutRef<S> dx = ws.d_input.leftCols(n);
      memory_.backward(layout, ws.input.leftCols(n), ws.memory, dH, &dx);
      action_.backward(prev_actions, ws.action, ws.d_input.topRows(ea).leftCols(n), nullptr);
      observation_.backward(obs, ws.observation, ws.d_input.bottomRows(observation_.out()).leftCols(n));
    } else {
      (void)layout, (void)prev_actions, (void)obs, (void)ws, (void)dH;
    }
  }

  /// One acting step: embeds (ā, o) of B environments and advances the carried state.
  void step(const nn::ConstRef<S>& prev_action, const nn::ConstRef<S>& obs, nn::RecurrentState<S>& state,
            HistoryWorkspace<S, Rnn>& ws, nn::Matrix<S>& scratch) const {
    if constexpr (!markovian) {
      embed(prev_action, obs, ws);
      memory_.step(ws.input.leftCols(obs.cols()), state, scratch);
    } else {
      (void)prev_action, (void)obs, (void)state, (void)ws, (void)scratch;
    }
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    if constexpr (!markovian) {
      action_.for_each_parameter(nn::join_name(prefix, "action_embedder"), f);
      observation_.for_each_parameter(nn::join_name(prefix, "observation_embedder"), f);
      memory_.for_each_parameter(nn::join_name(prefix, "memory"), f);
    } else {
      (void)prefix, (void)f;
    }
  }

 private:
  /// ws.input = [ReLU(Linear(ā)), encoder(o)], the memory's input (§3.1).
  void embed(const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs, HistoryWorkspace<S, Rnn>& ws) const {
    const nn::Index n = obs.cols(), ea = action_.out();
    action_.forward(prev_actions, ws.action);
    observation_.forward(obs, ws.observation);
    nn::reserve_cols(ws.input, ea + observation_.out(), n);
    ws.input.topRows(ea).leftCols(n) = action_.output(ws.action);
    ws.input.bottomRows(observation_.out()).leftCols(n) = observation_.output(ws.observation);
  }

  struct Empty {};
  nn::Mlp<S> action_;
  ObservationEncoder<S> observation_;
  std::conditional_t<markovian, Empty, Rnn> memory_;
};

template <class S, class Rnn>
struct ActorWorkspace {
  HistoryWorkspace<S, Rnn> history;
  EncoderWorkspace<S> shortcut;
  nn::Matrix<S> head_input, d_head_input, d_hidden;
  nn::MlpWorkspace<S> mlp;
  nn::Matrix<S> d_out;  // gradient w.r.t. the head's outputs (logits, or mean and log-std)
};

/// The history policy: its output layer gives logits (discrete, |A|), [mean; log-std] (continuous, 2|A|) or
/// the pre-tanh deterministic action (TD3, |A|).
template <class S, class Rnn>
class Actor {
 public:
  Actor() = default;
  /// `outputs`: |A| logits (discrete), 2|A| for [mean; log-std] (squashed Gaussian) or |A| (TD3's tanh actor).
  Actor(const ObservationShape& shape, int action_dim, int outputs, const LearnerConfig& cfg, Rng& rng)
      : history_(shape, action_dim, cfg, rng), shortcut_(shape, cfg.observation_embedding, rng),
        mlp_(history_.hidden() + shortcut_.out(), {cfg.mlp_hidden, cfg.mlp_hidden}, outputs) {
    nn::init_fan_in(mlp_.layer(0), rng);
    nn::init_fan_in(mlp_.layer(1), rng);
    nn::init_uniform(mlp_.layer(2), 1e-3, rng);  // policy output layer
  }
  History<S, Rnn>& history() { return history_; }
  int outputs() const { return static_cast<int>(mlp_.out()); }
  /// Rows of the head's input [h_k, shortcut(o_k)].
  int head_width() const { return history_.hidden() + shortcut_.out(); }

  void forward(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs,
               ActorWorkspace<S, Rnn>& ws) const {
    const nn::Index n = obs.cols(), H = history_.hidden();
    history_.forward(layout, prev_actions, obs, ws.history);
    shortcut_.forward(obs, ws.shortcut);
    nn::reserve_cols(ws.head_input, H + shortcut_.out(), n);
    ws.head_input.topRows(H).leftCols(n) = history_.output(ws.history);
    ws.head_input.bottomRows(shortcut_.out()).leftCols(n) = shortcut_.output(ws.shortcut);
    mlp_.forward(ws.head_input.leftCols(n), ws.mlp);
  }
  auto output(ActorWorkspace<S, Rnn>& ws) const { return mlp_.output(ws.mlp); }

  /// Parameter gradients from ws.d_out (outputs × N_obs). `extra_head(head_input, d_head_input)` may add the
  /// gradient of an extra head on ws.head_input (ADV-Off's auxiliary imitation head, §2.11) to d_head_input,
  /// before it flows into the shortcut and the memory.
  template <class ExtraHead = void (*)(const nn::ConstRef<S>&, nn::MutRef<S>&)>
  void backward(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs,
                ActorWorkspace<S, Rnn>& ws, ExtraHead&& extra_head = [](const nn::ConstRef<S>&, nn::MutRef<S>&) {}) {
    const nn::Index n = obs.cols(), H = history_.hidden();
    nn::reserve_cols(ws.d_head_input, H + shortcut_.out(), n);
    nn::MutRef<S> dx = ws.d_head_input.leftCols(n);
    mlp_.backward(ws.head_input.leftCols(n), ws.mlp, ws.d_out.leftCols(n), &dx);
    extra_head(ws.head_input.leftCols(n), dx);
    shortcut_.backward(obs, ws.shortcut, ws.d_head_input.bottomRows(shortcut_.out()).leftCols(n));
    history_.backward(layout, prev_actions, obs, ws.history, ws.d_head_input.topRows(H).leftCols(n));
  }

  /// One acting step for B environments; the head's outputs are `output(ws)` (outputs × B).
  void step(const nn::ConstRef<S>& prev_action, const nn::ConstRef<S>& obs, nn::RecurrentState<S>& state,
            ActorWorkspace<S, Rnn>& ws, nn::Matrix<S>& scratch) const {
    const nn::Index n = obs.cols(), H = history_.hidden();
    history_.step(prev_action, obs, state, ws.history, scratch);
    shortcut_.forward(obs, ws.shortcut);
    nn::reserve_cols(ws.head_input, H + shortcut_.out(), n);
    ws.head_input.topRows(H).leftCols(n) = state.h;
    ws.head_input.bottomRows(shortcut_.out()).leftCols(n) = shortcut_.output(ws.shortcut);
    mlp_.forward(ws.head_input.leftCols(n), ws.mlp);
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    history_.for_each_parameter(nn::join_name(prefix, "history"), f);
    shortcut_.for_each_parameter(nn::join_name(prefix, "shortcut"), f);
    mlp_.for_each_parameter(nn::join_name(prefix, "mlp"), f);
  }

 private:
  History<S, Rnn> history_;
  ObservationEncoder<S> shortcut_;
  nn::Mlp<S> mlp_;
};

template <class S, class Rnn>
struct CriticWorkspace {
  HistoryWorkspace<S, Rnn> history;
  EncoderWorkspace<S> shortcut;  // the shortcut at the transition columns: [o; a] (continuous) or o
  nn::Matrix<S> state_input;  // the true state's features at those columns (asymmetric critic)
  nn::MlpWorkspace<S> state;
  nn::Matrix<S> head_input, d_head_input, d_hidden;
  nn::MlpWorkspace<S> q[2];
  nn::Matrix<S> dq[2];
};

/// The twin critic: own history, a shortcut, two Q heads. Q at the transition columns of a batch. With
/// critic_input = history+state the heads also read an embedding of the true state's features (an asymmetric
/// critic, beyond the paper): Q_i(h_t, s_t, a_t).
template <class S, class Rnn>
class Critic {
 public:
  Critic() = default;
  Critic(const ObservationShape& shape, int action_dim, bool discrete, const LearnerConfig& cfg, Rng& rng)
      : discrete_(discrete), action_dim_(action_dim), history_(shape, action_dim, cfg, rng),
        shortcut_(shape, shape.is_image() ? cfg.observation_embedding : cfg.critic_shortcut, rng, discrete ? 0 : action_dim,
                  cfg.action_embedding) {
    if (cfg.critic_input == CriticInput::history_and_state) {
      require(shape.state_size >= 1, "critic_input", to_string(cfg.critic_input),
              "needs the size of the true state's features: build the agent with for_env<Env>() (a PrivilegedEnv)");
      state_ = nn::Mlp<S>(shape.state_size, {}, cfg.observation_embedding, true);
      state_size_ = shape.state_size;
      state_width_ = cfg.observation_embedding;
    }
    const int in = history_.hidden() + shortcut_.out() + state_width(), out = discrete ? action_dim : 1;
    for (auto& q : q_) {
      q = nn::Mlp<S>(in, {cfg.mlp_hidden, cfg.mlp_hidden}, out);
      nn::init_fan_in(q.layer(0), rng);
      nn::init_fan_in(q.layer(1), rng);
      nn::init_uniform(q.layer(2), 3e-3, rng);  // Q output layer
    }
    if (state_width() > 0) nn::init_pytorch_default(state_.layer(0), rng);  // after the heads: history-only critics keep their draws
  }
  History<S, Rnn>& history() { return history_; }
  bool discrete() const { return discrete_; }
  /// Features of the true state it reads (0: the paper's history-only critic).
  int state_size() const { return state_size_; }

  /// The memory over all observation slots.
  void forward_history(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions,
                       const nn::ConstRef<S>& obs, CriticWorkspace<S, Rnn>& ws) const {
    history_.forward(layout, prev_actions, obs, ws.history);
  }

  /// Q_1, Q_2 at N selected observation columns `cols` (the memory must have run), with the observations
  /// there and, for continuous actions, the actions `actions` (|A| × N). `states` (|s| × N_obs, EpisodeBatch::
  /// states) is read by an asymmetric critic only. Outputs: q_output(ws, i).
  template <class Cols>
  void forward_heads(const nn::ConstRef<S>& obs, const Cols& cols, const nn::Matrix<S>* actions, CriticWorkspace<S, Rnn>& ws,
                     const nn::Matrix<S>* states = nullptr) const {
    const nn::Index n = static_cast<nn::Index>(cols.size()), H = history_.hidden(), E = state_width();
    nn::reserve_cols(ws.head_input, H + shortcut_.out() + E, n);
    const auto memory = history_.output(ws.history);
    if (E > 0) {
      require(states != nullptr && states->rows() == state_size_ && states->cols() >= obs.cols(), "batch state features",
              states ? states->rows() : 0,
              "do not match the critic's (critic_input = history+state: the training loop must record the state)");
      nn::reserve_cols(ws.state_input, state_size_, n);
    }
    for (nn::Index c = 0; c < n; ++c) {
      const auto src = static_cast<nn::Index>(cols[static_cast<std::size_t>(c)]);
      ws.head_input.col(c).head(H) = memory.col(src);
      if (E > 0) ws.state_input.col(c) = states->col(src);
    }
    shortcut_.forward_columns(obs, std::span<const int>(cols.data(), cols.size()), discrete_ ? nullptr : actions, ws.shortcut);
    ws.head_input.middleRows(H, shortcut_.out()).leftCols(n) = shortcut_.output(ws.shortcut);
    if (E > 0) {
      state_.forward(ws.state_input.leftCols(n), ws.state);
      ws.head_input.bottomRows(E).leftCols(n) = state_.output(ws.state);
    }
    for (int i = 0; i < 2; ++i) q_[i].forward(ws.head_input.leftCols(n), ws.q[i]);
  }
  auto q_output(CriticWorkspace<S, Rnn>& ws, int i) const { return q_[i].output(ws.q[i]); }

  /// Critic-loss backward: ws.dq[i] (q_out × N) → all critic parameter gradients (heads, shortcut, memory).
  template <class Cols>
  void backward(const nn::PackedLayout& layout, const nn::ConstRef<S>& prev_actions, const nn::ConstRef<S>& obs,
                const Cols& cols, CriticWorkspace<S, Rnn>& ws) {
    const nn::Index n = static_cast<nn::Index>(cols.size()), H = history_.hidden();
    head_input_gradient(ws, n, true);
    shortcut_.backward_columns(ws.shortcut, ws.d_head_input.middleRows(H, shortcut_.out()).leftCols(n), false);
    if (state_width() > 0)  // the features are data: parameter gradients only
      state_.backward(ws.state_input.leftCols(n), ws.state, ws.d_head_input.bottomRows(state_width()).leftCols(n), nullptr);
    nn::reserve_cols(ws.d_hidden, H, obs.cols());
    auto dH = ws.d_hidden.leftCols(obs.cols());
    dH.setZero();
    for (nn::Index c = 0; c < n; ++c) dH.col(cols[static_cast<std::size_t>(c)]) += ws.d_head_input.col(c).head(H);
    history_.backward(layout, prev_actions, obs, ws.history, dH);
  }

  /// ∂(Σ dq_i·Q_i)/∂a for the actions of the last forward_heads (continuous), without touching parameter
  /// gradients (the actor update, §1.5 step 3). Returns the |A| × N gradient block.
  auto action_gradient(CriticWorkspace<S, Rnn>& ws, nn::Index n) {
    head_input_gradient(ws, n, false);
    return shortcut_.backward_columns(ws.shortcut, ws.d_head_input.middleRows(history_.hidden(), shortcut_.out()).leftCols(n),
                                      true, false);
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    history_.for_each_parameter(nn::join_name(prefix, "history"), f);
    shortcut_.for_each_parameter(nn::join_name(prefix, "shortcut"), f);
    if (state_width() > 0) state_.for_each_parameter(nn::join_name(prefix, "state_embedder"), f);
    q_[0].for_each_parameter(nn::join_name(prefix, "q1"), f);
    q_[1].for_each_parameter(nn::join_name(prefix, "q2"), f);
  }

 private:
  void head_input_gradient(CriticWorkspace<S, Rnn>& ws, nn::Index n, bool params) {
    nn::reserve_cols(ws.d_head_input, ws.head_input.rows(), n);
    for (int i = 0; i < 2; ++i) {
      nn::MutRef<S> dx = ws.d_head_input.leftCols(n);
      q_[i].backward(ws.head_input.leftCols(n), ws.q[i], ws.dq[i].leftCols(n), &dx, params, /*accumulate_input=*/i == 1);
    }
  }

  int state_width() const { return state_width_; }

  bool discrete_ = false;
  int action_dim_ = 0, state_size_ = 0, state_width_ = 0;
  History<S, Rnn> history_;
  ObservationEncoder<S> shortcut_;
  nn::Mlp<S> state_;  // ReLU(Linear(|s| → 32)); empty (0 wide) for the history-only critic
  nn::Mlp<S> q_[2];
};

}  // namespace cosil
