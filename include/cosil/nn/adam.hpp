// cosil/nn/adam.hpp — Adam, step for step identical to torch.optim.Adam (no weight decay, no amsgrad):
//   m ← β₁m + (1−β₁)g,  v ← β₂v + (1−β₂)g²,  p ← p − (lr / (1−β₁ᵗ)) · m / (√v / √(1−β₂ᵗ) + ε)
// with β = (0.9, 0.999) and ε = 1e-8 by default (docs/algorithms.md §1.5).
#pragma once

#include <cmath>
#include <vector>

#include "cosil/nn/types.hpp"

namespace cosil::nn {

struct AdamConfig {
  double learning_rate = 3e-4;
  double beta1 = 0.9;
  double beta2 = 0.999;
  double epsilon = 1e-8;

  void validate(const char* who = "Adam") const {
    const std::string w(who);
    require(std::isfinite(learning_rate) && learning_rate > 0, w + " learning_rate", learning_rate, "must be > 0");
    require(beta1 >= 0 && beta1 < 1, w + " beta1", beta1, "must be in [0, 1)");
    require(beta2 >= 0 && beta2 < 1, w + " beta2", beta2, "must be in [0, 1)");
    require(epsilon > 0, w + " epsilon", epsilon, "must be > 0");
  }
};

template <class S>
class Adam {
 public:
  Adam() = default;
  Adam(ParameterList<S> parameters, AdamConfig config) : parameters_(std::move(parameters)), config_(config) {
    config_.validate();
    for (auto& ref : parameters_) {
      first_.push_back(Matrix<S>::Zero(ref.parameter->value.rows(), ref.parameter->value.cols()));
      second_.push_back(Matrix<S>::Zero(ref.parameter->value.rows(), ref.parameter->value.cols()));
    }
  }

  const AdamConfig& config() const { return config_; }
  void set_learning_rate(double lr) {
    require(std::isfinite(lr) && lr > 0, "Adam learning_rate", lr, "must be > 0");
    config_.learning_rate = lr;
  }
  long steps() const { return steps_; }
  const ParameterList<S>& parameters() const { return parameters_; }

  /// One step on the accumulated gradients (which are left as they are: zero them before the next pass).
  void step() {
    ++steps_;
    const S b1 = static_cast<S>(config_.beta1), b2 = static_cast<S>(config_.beta2);
    const S bias1 = static_cast<S>(1.0 - std::pow(config_.beta1, static_cast<double>(steps_)));
    const S bias2_sqrt = static_cast<S>(std::sqrt(1.0 - std::pow(config_.beta2, static_cast<double>(steps_))));
    const S step_size = static_cast<S>(config_.learning_rate) / bias1;
    const S eps = static_cast<S>(config_.epsilon);
    for (std::size_t k = 0; k < parameters_.size(); ++k) {
      auto& p = *parameters_[k].parameter;
      auto m = first_[k].array();
      auto v = second_[k].array();
      const auto g = p.grad.array();
      m = b1 * m + (S(1) - b1) * g;
      v = b2 * v + (S(1) - b2) * g.square();
      p.value.array() -= step_size * m / (v.sqrt() / bias2_sqrt + eps);
    }
  }

  /// Moments, for checkpoints (same order as parameters()).
  std::vector<Matrix<S>>& first_moments() { return first_; }
  std::vector<Matrix<S>>& second_moments() { return second_; }
  void set_steps(long steps) { steps_ = steps; }

 private:
  ParameterList<S> parameters_;
  AdamConfig config_;
  std::vector<Matrix<S>> first_, second_;
  long steps_ = 0;
};

}  // namespace cosil::nn
