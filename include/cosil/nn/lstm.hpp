// cosil/nn/lstm.hpp — one-layer LSTM over a packed batch of sequences, forward and backward through time.
//
// PyTorch's nn.LSTM layout, so weights can be exchanged: weight_ih (4H × in), weight_hh (4H × H), bias_ih
// and bias_hh (4H), gates stacked i, f, g, o:
//   i = σ(·), f = σ(·), g = tanh(·), o = σ(·)  of  W_ih·x_t + b_ih + W_hh·h_{t-1} + b_hh
//   c_t = f ⊙ c_{t-1} + i ⊙ g,    h_t = o ⊙ tanh(c_t),    h_{-1} = c_{-1} = 0 (training; docs/algorithms.md §1.3)
//
// Cost structure (architecture.md, performance rules): the input projections of all steps are one product
// before the time loop; inside the loop only the recurrent product W_hh·h_{t-1} of the running sequences;
// the weight gradients are one product each after the loop. Padded steps do not exist (packed layout).
// The time loop runs in parallel over groups of sequences (their recurrences are independent), with no
// synchronisation between steps.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "cosil/nn/packed.hpp"
#include "cosil/nn/activation.hpp"
#include "cosil/nn/gemm.hpp"
#include "cosil/nn/lstm_cell.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

template <class S>
struct RecurrentWorkspace {
  Matrix<S> gates;        // activated gates per column (LSTM: i f g o, 4H; GRU: r z n, 3H)
  Matrix<S> hidden;       // h_t per column (H) — the layer's output
  Matrix<S> previous;     // h_{t-1} per column (H), zero at t = 0
  Matrix<S> cell;         // LSTM: c_t; GRU: W_hn·h_{t-1} + b_hn (H)
  Matrix<S> tanh_cell;    // LSTM: tanh(c_t)
  Matrix<S> dgates;       // gradient w.r.t. the gate pre-activations of the input projection
  Matrix<S> dgates_hh;    // GRU: gradient w.r.t. the recurrent pre-activations
  Matrix<S> dh_carry;     // (H × B) gradient flowing to h_{t-1}, by rank
  Matrix<S> dc_carry;     // (H × B) LSTM: gradient flowing to c_{t-1}, by rank
  Matrix<S> bias_sum;     // (4H × 1) LSTM: Σ over columns of dgates, the gradient of both biases
  Matrix<S> bias;         // (4H × 1) LSTM: b_ih + b_hh, added by the fused cell
  std::vector<int> bounds;  // rank ranges per thread
  PackedLhs<S> recurrent;   // W_hh (forward) or W_hhᵀ (backward), packed once per pass
  Index columns = 0;
};

/// Carried state for acting step by step (one column per environment).
template <class S>
struct RecurrentState {
  Matrix<S> h, c;
  void reset(Index hidden, Index batch) {
    h.setZero(hidden, batch);
    c.setZero(hidden, batch);
  }
};

namespace detail {
/// Runs f(r0, r1) for each thread's rank range of the layout, in parallel, the ranges' total lengths in
/// proportion to the threads' speeds on time loops (SplitBalance) where a step's products do not depend on
/// which sequences share them (split_independent_products); even otherwise and while balanced_splits() is off.
template <class S, class F>
void for_each_sequence_group(const nn::PackedLayout& layout, std::vector<int>& bounds, F&& f) {
  const int threads = std::min(available_threads(), layout.sequences());
  std::array<double, SplitBalance::max_threads + 1> shares;  // written by cumulative() where read
  const bool balanced = threads > 1 && balanced_splits() && split_independent_products<S>();
  if (balanced) SplitState::balance(SplitKind::time_loops).cumulative(threads, shares.data());
  nn::partition_by_length(layout, threads, bounds, balanced ? shares.data() : nullptr);
  const int parts = static_cast<int>(bounds.size()) - 1;
  std::array<double, SplitBalance::max_threads> units;  // each range's total length: its work
  for (int p = 0; p < parts; ++p) {
    units[static_cast<std::size_t>(p)] = 0;
    for (int r = bounds[static_cast<std::size_t>(p)]; r < bounds[static_cast<std::size_t>(p) + 1]; ++r)
      units[static_cast<std::size_t>(p)] += layout.sorted_length(r);
  }
  run_balanced(SplitKind::time_loops, parts, units.data(),
               [&](int p) { f(bounds[static_cast<std::size_t>(p)], bounds[static_cast<std::size_t>(p) + 1]); }, balanced);
}
}  // namespace detail

/// The four parameters of a one-layer PyTorch recurrent layer with `Gates` stacked gates, and their names.
template <class S, int Gates>
class RecurrentParameters {
 public:
  static constexpr int gate_count = Gates;

  RecurrentParameters() = default;
  RecurrentParameters(Index in, Index hidden, const char* kind)
      : in_(in), hidden_(hidden), weight_ih_("weight_ih_l0", Gates * hidden, in),
        weight_hh_("weight_hh_l0", Gates * hidden, hidden), bias_ih_("bias_ih_l0", Gates * hidden, 1),
        bias_hh_("bias_hh_l0", Gates * hidden, 1) {
    require(in > 0, std::string(kind) + " input width", in, "must be > 0");
    require(hidden > 0, std::string(kind) + " hidden width", hidden, "must be > 0");
  }

  Index in() const { return in_; }
  Index hidden() const { return hidden_; }
  Parameter<S>& weight_ih() { return weight_ih_; }
  Parameter<S>& weight_hh() { return weight_hh_; }
  Parameter<S>& bias_ih() { return bias_ih_; }
  Parameter<S>& bias_hh() { return bias_hh_; }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    f(join_name(prefix, weight_ih_.name), weight_ih_);
    f(join_name(prefix, weight_hh_.name), weight_hh_);
    f(join_name(prefix, bias_ih_.name), bias_ih_);
    f(join_name(prefix, bias_hh_.name), bias_hh_);
  }

 protected:
  /// After the time loop: dW_ih += dGx·Xᵀ, dW_hh += dGh·h_{t-1}ᵀ (steps t ≥ 1 only: h_{-1} = 0), the biases, and
  /// dX = W_ihᵀ·dGx — one product each (dGx, dGh: gradients w.r.t. the input and recurrent pre-activations; dGh
  /// null where they are the same, the LSTM's, whose one bias-gradient sum then serves both biases).
  void finish_backward(const nn::PackedLayout& layout, const ConstRef<S>& X, RecurrentWorkspace<S>& ws,
                       const ConstRef<S>& dGx, const ConstRef<S>* dGh, MutRef<S>* dX, bool parameter_gradients) {
    const Index n = ws.columns;
    if (parameter_gradients) {
      gemm<S>(S(1), dGx, false, X, true, S(1), weight_ih_.grad);
      const Index b0 = layout.batch_size(0);  // steps t ≥ 1 start at column B
      if (n > b0) gemm<S>(S(1), (dGh != nullptr ? *dGh : dGx).rightCols(n - b0), false, ws.previous.middleCols(b0, n - b0), true, S(1), weight_hh_.grad);
      if (dGh == nullptr) {
        // The LSTM's gates take b_ih + b_hh together (one dG for both): the sum once, added to each.
        auto sum = ws.bias_sum.leftCols(1);
        sum.setZero();
        add_row_sums<S>(dGx, sum);
        bias_ih_.grad += sum;
        bias_hh_.grad += sum;
      } else {
        add_row_sums<S>(dGx, bias_ih_.grad);
        add_row_sums<S>(*dGh, bias_hh_.grad);
      }
    }
    if (dX != nullptr) gemm<S>(S(1), weight_ih_.value, true, dGx, false, S(0), *dX);
  }

  Index in_ = 0, hidden_ = 0;
  Parameter<S> weight_ih_, weight_hh_, bias_ih_, bias_hh_;
};

template <class S>
class Lstm : public RecurrentParameters<S, 4> {
  using Base = RecurrentParameters<S, 4>;
  using Base::in_, Base::hidden_, Base::weight_ih_, Base::weight_hh_, Base::bias_ih_, Base::bias_hh_;

 public:
  Lstm() = default;
  Lstm(Index in, Index hidden) : Base(in, hidden, "LSTM") {}

  void reserve(RecurrentWorkspace<S>& ws, Index columns, Index sequences) const {
    const Index H = hidden_;
    reserve_cols(ws.gates, 4 * H, columns);
    reserve_cols(ws.dgates, 4 * H, columns);
    reserve_cols(ws.hidden, H, columns);
    reserve_cols(ws.previous, H, columns);
    reserve_cols(ws.cell, H, columns);
    reserve_cols(ws.tanh_cell, H, columns);
    reserve_cols(ws.dh_carry, H, sequences);
    reserve_cols(ws.dc_carry, H, sequences);
    reserve_cols(ws.bias_sum, 4 * H, 1);
    reserve_cols(ws.bias, 4 * H, 1);
    ws.bounds.reserve(257);
  }

  /// X: (in × layout.total()) packed inputs. Output: ws.hidden.leftCols(total).
  void forward(const nn::PackedLayout& layout, const ConstRef<S>& X, RecurrentWorkspace<S>& ws) const {
    const Index n = layout.total(), H = hidden_;
    require_shape(X, in_, n, "LSTM input");
    reserve(ws, n, layout.sequences());
    ws.columns = n;
    auto G = ws.gates.leftCols(n);
    gemm<S>(S(1), weight_ih_.value, false, X, false, S(0), G);  // all steps' input projections at once
    const bool fused = lstm_cell::fused<S>(H);
    // the fused cell adds the biases as it reads each column (inside the threads' loop); else one pass here
    if (fused) ws.bias.col(0) = bias_ih_.value.col(0) + bias_hh_.value.col(0);
    else G.colwise() += bias_ih_.value.col(0) + bias_hh_.value.col(0);
    ws.recurrent.pack(weight_hh_.value, false);
    const simd::Isa isa = simd::selected_isa<S>();
    detail::for_each_sequence_group<S>(layout, ws.bounds, [&](int r0, int r1) {
      for (int t = 0; t < layout.steps(); ++t) {
        const int r_end = std::min(r1, layout.batch_size(t));
        if (r_end <= r0) break;
        const Index c0 = layout.column(t, r0), nb = r_end - r0;
        auto prev = ws.previous.middleCols(c0, nb);
        auto g = ws.gates.middleCols(c0, nb);
        if (t == 0) {
          prev.setZero();
        } else {
          prev = ws.hidden.middleCols(layout.column(t - 1, r0), nb);
          ws.recurrent.multiply(S(1), prev, S(1), g);  // the recurrent product
        }
        if constexpr (std::is_same_v<S, float>) {
          if (fused) {  // the cell in one pass per column (cosil/nn/lstm_cell.hpp)
            const float* c_prev = t == 0 ? nullptr : ws.cell.col(layout.column(t - 1, r0)).data();
            lstm_cell::forward(isa, H, nb, g.data(), g.outerStride(), ws.bias.data(), c_prev, ws.cell.col(c0).data(),
                               ws.tanh_cell.col(c0).data(), ws.hidden.col(c0).data(), H);
            continue;
          }
        }
        auto i = g.topRows(H).array();
        auto f = g.middleRows(H, H).array();
        auto gg = g.middleRows(2 * H, H).array();
        auto o = g.bottomRows(H).array();
        i = i.logistic();
        f = f.logistic();
        gg = gg.tanh();
        o = o.logistic();
        auto c = ws.cell.middleCols(c0, nb).array();
        if (t == 0) c = i * gg;
        else c = f * ws.cell.middleCols(layout.column(t - 1, r0), nb).array() + i * gg;
        auto tc = ws.tanh_cell.middleCols(c0, nb).array();
        tc = c.tanh();
        ws.hidden.middleCols(c0, nb).array() = o * tc;
      }
    });
  }

  auto output(RecurrentWorkspace<S>& ws) const { return ws.hidden.leftCols(ws.columns); }

  /// Back-propagation through time for the last forward pass on `ws`, given dH = ∂L/∂h_t per column.
  /// Accumulates parameter gradients if `parameter_gradients`; writes dX (in × total) if given.
  void backward(const nn::PackedLayout& layout, const ConstRef<S>& X, RecurrentWorkspace<S>& ws,
                const ConstRef<S>& dH, MutRef<S>* dX, bool parameter_gradients = true) {
    const Index n = ws.columns, H = hidden_;
    require_shape(dH, H, n, "LSTM output gradient");
    ws.dh_carry.leftCols(layout.sequences()).setZero();
    ws.dc_carry.leftCols(layout.sequences()).setZero();
    ws.recurrent.pack(weight_hh_.value, true);
    const bool fused = lstm_cell::fused<S>(H);
    const simd::Isa isa = simd::selected_isa<S>();
    detail::for_each_sequence_group<S>(layout, ws.bounds, [&](int r0, int r1) {
      for (int t = layout.steps() - 1; t >= 0; --t) {
        const int r_end = std::min(r1, layout.batch_size(t));
        if (r_end <= r0) continue;
        const Index c0 = layout.column(t, r0), nb = r_end - r0;
        auto g = ws.gates.middleCols(c0, nb);
        if constexpr (std::is_same_v<S, float>) {
          if (fused) {  // the cell's gradients in one pass per column (cosil/nn/lstm_cell.hpp)
            auto d = ws.dgates.middleCols(c0, nb);
            const float* c_prev = t == 0 ? nullptr : ws.cell.col(layout.column(t - 1, r0)).data();
            lstm_cell::backward(isa, H, nb, g.data(), d.data(), g.outerStride(), ws.tanh_cell.col(c0).data(), c_prev,
                                ws.dh_carry.col(r0).data(), ws.dc_carry.col(r0).data(), H, dH.col(c0).data(), dH.outerStride());
            if (t > 0) {
              auto dh_prev = ws.dh_carry.middleCols(r0, nb);
              ws.recurrent.multiply(S(1), d, S(0), dh_prev);
            }
            continue;
          }
        }
        auto i = g.topRows(H).array();
        auto f = g.middleRows(H, H).array();
        auto gg = g.middleRows(2 * H, H).array();
        auto o = g.bottomRows(H).array();
        auto tc = ws.tanh_cell.middleCols(c0, nb).array();
        auto dh_carry = ws.dh_carry.middleCols(r0, nb).array();
        auto dc_carry = ws.dc_carry.middleCols(r0, nb).array();
        auto d = ws.dgates.middleCols(c0, nb);
        // dh and dc at this step: from the output plus what step t+1 sent back (zero at a sequence's end).
        dh_carry += dH.middleCols(c0, nb).array();
        dc_carry += dh_carry * o * (S(1) - tc.square());
        d.bottomRows(H).array() = dh_carry * tc * o * (S(1) - o);             // do
        d.topRows(H).array() = dc_carry * gg * i * (S(1) - i);                 // di
        d.middleRows(2 * H, H).array() = dc_carry * i * (S(1) - gg.square());  // dg
        if (t > 0) {
          const auto c_prev = ws.cell.middleCols(layout.column(t - 1, r0), nb).array();
          d.middleRows(H, H).array() = dc_carry * c_prev * f * (S(1) - f);  // df
          dc_carry *= f;
          auto dh_prev = ws.dh_carry.middleCols(r0, nb);
          ws.recurrent.multiply(S(1), d, S(0), dh_prev);
        } else {
          d.middleRows(H, H).setZero();  // c_{-1} = 0
        }
      }
    });
    // the LSTM's input and recurrent pre-activations are the same sum: one gradient serves both (dGh null)
    this->finish_backward(layout, X, ws, ws.dgates.leftCols(n), nullptr, dX, parameter_gradients);
  }

  /// One step for acting: x (in × B), state (h, c) carried; the output is state.h.
  /// `scratch` (4H × B) avoids allocation.
  void step(const ConstRef<S>& x, RecurrentState<S>& state, Matrix<S>& scratch) const {
    const Index H = hidden_, b = x.cols();
    require_shape(x, in_, x.cols(), "LSTM step input");
    require_shape(state.h, H, b, "LSTM state");
    reserve_cols(scratch, 4 * H, b);
    auto g = scratch.leftCols(b);
    gemm<S>(S(1), weight_ih_.value, false, x, false, S(0), g, 1);
    gemm<S>(S(1), weight_hh_.value, false, state.h, false, S(1), g, 1);
    g.colwise() += bias_ih_.value.col(0) + bias_hh_.value.col(0);
    if constexpr (std::is_same_v<S, float>) {
      if (lstm_cell::fused<S>(H)) {  // the cell kernel of forward(), so acting computes what training does
        lstm_cell::forward(simd::selected_isa<S>(), H, b, g.data(), g.outerStride(), nullptr, state.c.data(), state.c.data(),
                           nullptr, state.h.data(), H);
        return;
      }
    }
    auto i = g.topRows(H).array().logistic();
    auto f = g.middleRows(H, H).array().logistic();
    auto gg = g.middleRows(2 * H, H).array().tanh();
    auto o = g.bottomRows(H).array().logistic();
    state.c.array() = f * state.c.array() + i * gg;
    state.h.array() = o * state.c.array().tanh();
  }

};

}  // namespace cosil::nn
