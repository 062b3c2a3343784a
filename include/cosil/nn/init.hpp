// cosil/nn/init.hpp — the initialisations of docs/algorithms.md §3.4, seeded and deterministic.
//
// The distributions are PyTorch's (the values are not: they come from cosil::Rng, not torch's generator).
#pragma once

#include <Eigen/QR>
#include <cmath>

#include "cosil/core/rng.hpp"
#include "cosil/nn/conv.hpp"
#include "cosil/nn/linear.hpp"
#include "cosil/nn/lstm.hpp"

namespace cosil::nn {

template <class S>
void fill_uniform(Matrix<S>& m, double bound, Rng& rng) {
  for (Index j = 0; j < m.cols(); ++j)
    for (Index i = 0; i < m.rows(); ++i) m(i, j) = static_cast<S>(rng.uniform(-bound, bound));
}

/// PyTorch's default for nn.Linear / nn.Conv2d: kaiming_uniform(a = √5) on the weight, i.e.
/// U(±1/√fan_in), and the bias U(±1/√fan_in); fan_in = input width (× kernel area).
template <class S>
void init_pytorch_default(Parameter<S>& weight, Parameter<S>& bias, Index fan_in, Rng& rng) {
  const double bound = 1.0 / std::sqrt(static_cast<double>(fan_in));
  fill_uniform(weight.value, bound, rng);
  fill_uniform(bias.value, bound, rng);
}
template <class S>
void init_pytorch_default(Linear<S>& layer, Rng& rng) {
  init_pytorch_default(layer.weight(), layer.bias(), layer.in(), rng);
}
template <class S>
void init_pytorch_default(Conv2d<S>& layer, Rng& rng) {
  init_pytorch_default(layer.weight(), layer.bias(), layer.weight().value.cols(), rng);
}

/// rlkit's fanin_init for the hidden layers of the MLP heads: weight U(±1/√n) with n the weight's FIRST
/// dimension (the output width of an out × in weight), bias 0.1.
template <class S>
void init_fan_in(Linear<S>& layer, Rng& rng) {
  fill_uniform(layer.weight().value, 1.0 / std::sqrt(static_cast<double>(layer.out())), rng);
  layer.bias().value.setConstant(S(0.1));
}

/// Weight and bias U(±bound): policy output layers (1e-3) and Q output layers (3e-3).
template <class S>
void init_uniform(Linear<S>& layer, double bound, Rng& rng) {
  fill_uniform(layer.weight().value, bound, rng);
  fill_uniform(layer.bias().value, bound, rng);
}

/// (Semi-)orthogonal matrix with the given gain, as torch.nn.init.orthogonal_: QR of a standard normal
/// matrix (transposed when it is wide), with the signs of R's diagonal folded into Q.
template <class S>
void init_orthogonal(Matrix<S>& m, Rng& rng, double gain = 1.0) {
  const Index rows = m.rows(), cols = m.cols();
  const bool wide = rows < cols;
  Eigen::MatrixXd flat(wide ? cols : rows, wide ? rows : cols);
  for (Index i = 0; i < flat.rows(); ++i)
    for (Index j = 0; j < flat.cols(); ++j) flat(i, j) = rng.normal();
  Eigen::HouseholderQR<Eigen::MatrixXd> qr(flat);
  Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(flat.rows(), flat.cols());
  const Eigen::MatrixXd r = qr.matrixQR();
  for (Index j = 0; j < q.cols(); ++j)
    if (r(j, j) < 0) q.col(j) *= -1.0;
  if (wide) q.transposeInPlace();
  m = (gain * q).template cast<S>();
}

/// The memory's initialisation: every stacked weight matrix orthogonal with gain 1, all biases 0.
template <class Recurrent>
void init_recurrent(Recurrent& layer, Rng& rng) {
  init_orthogonal(layer.weight_ih().value, rng);
  init_orthogonal(layer.weight_hh().value, rng);
  layer.bias_ih().value.setZero();
  layer.bias_hh().value.setZero();
}

}  // namespace cosil::nn
