// cosil/nn/gradcheck.hpp — central finite differences, for checking every backward pass (in double).
//
//   ∂L/∂x_i ≈ (L(x + h·e_i) − L(x − h·e_i)) / 2h
//
// The comparison is norm-wise per tensor, ‖analytic − numeric‖ / max(‖analytic‖ + ‖numeric‖, floor), which
// stays meaningful when individual entries are tiny.
#pragma once

#include <cmath>
#include <functional>

#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// Numerical gradient of `loss` w.r.t. every entry of `x` (x is perturbed in place and restored).
template <class S, class Loss>
Matrix<S> numerical_gradient(Matrix<S>& x, Loss&& loss, S h = S(1e-6)) {
  Matrix<S> g(x.rows(), x.cols());
  for (Index j = 0; j < x.cols(); ++j)
    for (Index i = 0; i < x.rows(); ++i) {
      const S saved = x(i, j);
      x(i, j) = saved + h;
      const S up = static_cast<S>(loss());
      x(i, j) = saved - h;
      const S down = static_cast<S>(loss());
      x(i, j) = saved;
      g(i, j) = (up - down) / (S(2) * h);
    }
  return g;
}

template <class S>
S relative_error(const Matrix<S>& analytic, const Matrix<S>& numeric, S floor = S(1e-12)) {
  const S diff = (analytic - numeric).norm();
  return diff / std::max(analytic.norm() + numeric.norm(), floor);
}

}  // namespace cosil::nn
