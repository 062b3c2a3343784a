// cosil/nn/activation.hpp — elementwise activations as small static policies (MiniDNN's style).
//
// Each policy has forward(Z) → Y in place-friendly form and backward(Y, dY) → dZ written from the *output*
// (ReLU: dZ = dY·[Y > 0]; Tanh: dZ = dY·(1 − Y²); Sigmoid: dZ = dY·Y·(1 − Y)), so only the activation's
// output needs to be kept for the backward pass.
#pragma once

#include <cmath>

#include "cosil/nn/parallel.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

struct Identity {
  template <class S>
  static void forward(MutRef<S>) {}
  template <class S>
  static void backward(const ConstRef<S>&, MutRef<S>) {}
};

struct ReLU {
  template <class S>
  static void forward(MutRef<S> Z) {
    Z = Z.cwiseMax(S(0));
  }
  /// dZ ← dZ·[Y > 0] (dZ holds dY on entry). PyTorch's ReLU backward also passes no gradient at 0.
  /// A plain loop, which the compiler turns into compares and masks: Eigen 3.4's select() is not vectorised and
  /// branched on every entry, mispredicting half the time (measured 9 % of a Car-Flag update, docs/performance.md).
  /// Large passes split their columns over the engine's threads.
  template <class S>
  static void backward(const ConstRef<S>& Y, MutRef<S> dZ) {
    require_shape(dZ, Y.rows(), Y.cols(), "ReLU gradient");
    parallel_ranges(Y.cols(), static_cast<double>(Y.size()), [&](Index j0, Index j1) {
      for (Index j = j0; j < j1; ++j) {
        const S* y = Y.col(j).data();
        S* d = dZ.col(j).data();
        for (Index i = 0; i < Y.rows(); ++i) d[i] = y[i] > S(0) ? d[i] : S(0);
      }
    });
  }
};

struct Tanh {
  template <class S>
  static void forward(MutRef<S> Z) {
    Z = Z.array().tanh();
  }
  template <class S>
  static void backward(const ConstRef<S>& Y, MutRef<S> dZ) {
    dZ.array() *= S(1) - Y.array().square();
  }
};

template <class S>
inline S sigmoid(S x) {
  return S(1) / (S(1) + std::exp(-x));
}

}  // namespace cosil::nn
