// A matrix of independent uniform(−1, 1) entries, filled column by column from `gen` (the product tests' operands).
#pragma once

#include <random>

#include "cosil/nn/types.hpp"

namespace cosil::test {

template <class S>
nn::Matrix<S> uniform_matrix(nn::Index rows, nn::Index cols, std::mt19937& gen) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  nn::Matrix<S> m(rows, cols);
  for (nn::Index j = 0; j < cols; ++j)
    for (nn::Index i = 0; i < rows; ++i) m(i, j) = static_cast<S>(u(gen));
  return m;
}

}  // namespace cosil::test
