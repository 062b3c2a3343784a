// cosil/nn/linear.hpp — the fully connected layer, Y = W·X + b (PyTorch's nn.Linear: W is out × in).
//
// Backward is split in two (as RLtools does): `backward_input` gives dX = Wᵀ·dY without touching the
// parameter gradients, and `accumulate_gradients` adds dW += dY·Xᵀ and db += Σ_columns dY. The actor update
// needs dQ/da through the critic while the critic's gradients stay untouched (docs/algorithms.md §1.5 step 3).
#pragma once

#include <string>

#include "cosil/nn/gemm.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

template <class S>
class Linear {
 public:
  Linear() = default;
  Linear(Index in, Index out) : in_(in), out_(out), weight_("weight", out, in), bias_("bias", out, 1) {
    require(in > 0, "Linear input width", in, "must be > 0");
    require(out > 0, "Linear output width", out, "must be > 0");
  }

  Index in() const { return in_; }
  Index out() const { return out_; }
  Parameter<S>& weight() { return weight_; }
  Parameter<S>& bias() { return bias_; }
  const Parameter<S>& weight() const { return weight_; }
  const Parameter<S>& bias() const { return bias_; }

  /// Y (out × N) = W·X + b for X (in × N), or ReLU(W·X + b) with `relu`: the bias and the ReLU in one pass over Y, its columns split over
  /// the engine's threads like the product's.
  void forward(const ConstRef<S>& X, MutRef<S> Y, bool relu = false) const {
    require_shape(X, in_, X.cols(), "Linear input");
    require_shape(Y, out_, X.cols(), "Linear output");
    gemm<S>(S(1), weight_.value, false, X, false, S(0), Y);
    const auto b = bias_.value.col(0);
    parallel_ranges(Y.cols(), static_cast<double>(Y.size()), [&](Index j0, Index j1) {
      auto part = Y.middleCols(j0, j1 - j0);
      if (relu) part.array() = (part.array().colwise() + b.array()).cwiseMax(S(0));
      else part.colwise() += b;
    });
  }

  /// dX (in × N) = Wᵀ·dY, or dX += Wᵀ·dY with accumulate = true.
  void backward_input(const ConstRef<S>& dY, MutRef<S> dX, bool accumulate = false) const {
    require_shape(dX, in_, dY.cols(), "Linear input gradient");
    gemm<S>(S(1), weight_.value, true, dY, false, accumulate ? S(1) : S(0), dX);
  }

  /// dW += dY·Xᵀ, db += Σ_columns dY.
  void accumulate_gradients(const ConstRef<S>& X, const ConstRef<S>& dY) {
    require_shape(dY, out_, X.cols(), "Linear output gradient");
    gemm<S>(S(1), dY, false, X, true, S(1), weight_.grad);
    add_row_sums<S>(dY, bias_.grad);
  }

  template <class F>
  void for_each_parameter(const std::string& prefix, F&& f) {
    f(join_name(prefix, "weight"), weight_);
    f(join_name(prefix, "bias"), bias_);
  }

 private:
  Index in_ = 0, out_ = 0;
  Parameter<S> weight_, bias_;
};

}  // namespace cosil::nn
