// cosil/nn/gru.hpp — one-layer GRU over a packed batch of sequences, forward and backward through time.
//
// PyTorch's nn.GRU layout: weight_ih (3H × in), weight_hh (3H × H), bias_ih, bias_hh (3H), gates r, z, n:
//   r = σ(W_ir x + b_ir + W_hr h + b_hr),   z = σ(W_iz x + b_iz + W_hz h + b_hz)
//   n = tanh(W_in x + b_in + r ⊙ (W_hn h + b_hn)),   h' = (1 − z) ⊙ n + z ⊙ h,   h_{-1} = 0
// Same cost structure as cosil/nn/lstm.hpp: one input-projection product before the loop, the recurrent
// product of the running sequences inside it, one product per weight gradient after it.
#pragma once

#include "cosil/nn/lstm.hpp"

namespace cosil::nn {

template <class S>
class Gru : public RecurrentParameters<S, 3> {
  using Base = RecurrentParameters<S, 3>;
  using Base::in_, Base::hidden_, Base::weight_ih_, Base::weight_hh_, Base::bias_ih_, Base::bias_hh_;

 public:
  Gru() = default;
  Gru(Index in, Index hidden) : Base(in, hidden, "GRU") {}

  void reserve(RecurrentWorkspace<S>& ws, Index columns, Index sequences) const {
    const Index H = hidden_;
    reserve_cols(ws.gates, 3 * H, columns);
    reserve_cols(ws.dgates, 3 * H, columns);
    reserve_cols(ws.dgates_hh, 3 * H, columns);
    reserve_cols(ws.hidden, H, columns);
    reserve_cols(ws.previous, H, columns);
    reserve_cols(ws.cell, 3 * H, columns);  // the recurrent pre-activations W_hh·h + b_hh
    reserve_cols(ws.dh_carry, H, sequences);
    ws.bounds.reserve(257);
  }

  void forward(const nn::PackedLayout& layout, const ConstRef<S>& X, RecurrentWorkspace<S>& ws) const {
    const Index n = layout.total(), H = hidden_;
    require_shape(X, in_, n, "GRU input");
    reserve(ws, n, layout.sequences());
    ws.columns = n;
    auto G = ws.gates.leftCols(n);
    gemm<S>(S(1), weight_ih_.value, false, X, false, S(0), G);
    G.colwise() += bias_ih_.value.col(0);
    ws.recurrent.pack(weight_hh_.value, false);
    detail::for_each_sequence_group<S>(layout, ws.bounds, [&](int r0, int r1) {
      for (int t = 0; t < layout.steps(); ++t) {
        const int r_end = std::min(r1, layout.batch_size(t));
        if (r_end <= r0) break;
        const Index c0 = layout.column(t, r0), nb = r_end - r0;
        auto prev = ws.previous.middleCols(c0, nb);
        auto gh = ws.cell.middleCols(c0, nb);
        if (t == 0) {
          prev.setZero();
          gh.colwise() = bias_hh_.value.col(0);
        } else {
          prev = ws.hidden.middleCols(layout.column(t - 1, r0), nb);
          ws.recurrent.multiply(S(1), prev, S(0), gh);
          gh.colwise() += bias_hh_.value.col(0);
        }
        auto g = ws.gates.middleCols(c0, nb);
        auto r = g.topRows(H).array();
        auto z = g.middleRows(H, H).array();
        auto nn = g.bottomRows(H).array();
        r = (r + gh.topRows(H).array()).logistic();
        z = (z + gh.middleRows(H, H).array()).logistic();
        nn = (nn + r * gh.bottomRows(H).array()).tanh();
        ws.hidden.middleCols(c0, nb).array() = (S(1) - z) * nn + z * prev.array();
      }
    });
  }

  auto output(RecurrentWorkspace<S>& ws) const { return ws.hidden.leftCols(ws.columns); }

  void backward(const nn::PackedLayout& layout, const ConstRef<S>& X, RecurrentWorkspace<S>& ws,
                const ConstRef<S>& dH, MutRef<S>* dX, bool parameter_gradients = true) {
    const Index n = ws.columns, H = hidden_;
    require_shape(dH, H, n, "GRU output gradient");
    ws.dh_carry.leftCols(layout.sequences()).setZero();
    ws.recurrent.pack(weight_hh_.value, true);
    detail::for_each_sequence_group<S>(layout, ws.bounds, [&](int r0, int r1) {
      for (int t = layout.steps() - 1; t >= 0; --t) {
        const int r_end = std::min(r1, layout.batch_size(t));
        if (r_end <= r0) continue;
        const Index c0 = layout.column(t, r0), nb = r_end - r0;
        auto g = ws.gates.middleCols(c0, nb);
        const auto r = g.topRows(H).array();
        const auto z = g.middleRows(H, H).array();
        const auto nn = g.bottomRows(H).array();
        const auto ghn = ws.cell.middleCols(c0, nb).bottomRows(H).array();
        const auto prev = ws.previous.middleCols(c0, nb).array();
        auto dh = ws.dh_carry.middleCols(r0, nb).array();
        auto dx = ws.dgates.middleCols(c0, nb);
        auto dhh = ws.dgates_hh.middleCols(c0, nb);
        dh += dH.middleCols(c0, nb).array();
        auto dn = dx.bottomRows(H).array();
        dn = dh * (S(1) - z) * (S(1) - nn.square());                    // ∂L/∂(n pre-activation)
        dx.middleRows(H, H).array() = dh * (prev - nn) * z * (S(1) - z);  // ∂L/∂(z pre-activation)
        dx.topRows(H).array() = dn * ghn * r * (S(1) - r);              // ∂L/∂(r pre-activation)
        dhh.topRows(2 * H) = dx.topRows(2 * H);
        dhh.bottomRows(H).array() = dn * r;
        if (t > 0) {
          dh *= z;  // the direct path h' = … + z ⊙ h
          auto dh_prev = ws.dh_carry.middleCols(r0, nb);
          ws.recurrent.multiply(S(1), dhh, S(1), dh_prev);
        }
      }
    });
    const ConstRef<S> dGh = ws.dgates_hh.leftCols(n);
    this->finish_backward(layout, X, ws, ws.dgates.leftCols(n), &dGh, dX, parameter_gradients);
  }

  /// One step for acting: x (in × B); state.h carried (state.c unused). `scratch` avoids allocation.
  void step(const ConstRef<S>& x, RecurrentState<S>& state, Matrix<S>& scratch) const {
    const Index H = hidden_, b = x.cols();
    require_shape(x, in_, b, "GRU step input");
    require_shape(state.h, H, b, "GRU state");
    reserve_cols(scratch, 6 * H, b);
    auto gx = scratch.topRows(3 * H).leftCols(b);
    auto gh = scratch.bottomRows(3 * H).leftCols(b);
    gemm<S>(S(1), weight_ih_.value, false, x, false, S(0), gx, 1);
    gemm<S>(S(1), weight_hh_.value, false, state.h, false, S(0), gh, 1);
    gx.colwise() += bias_ih_.value.col(0);
    gh.colwise() += bias_hh_.value.col(0);
    gx.topRows(H).array() = (gx.topRows(H).array() + gh.topRows(H).array()).logistic();             // r
    gx.middleRows(H, H).array() = (gx.middleRows(H, H).array() + gh.middleRows(H, H).array()).logistic();  // z
    gx.bottomRows(H).array() = (gx.bottomRows(H).array() + gx.topRows(H).array() * gh.bottomRows(H).array()).tanh();
    state.h.array() = (S(1) - gx.middleRows(H, H).array()) * gx.bottomRows(H).array() +
                      gx.middleRows(H, H).array() * state.h.array();
  }

};

}  // namespace cosil::nn
