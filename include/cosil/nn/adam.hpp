// cosil/nn/adam.hpp — Adam, step for step identical to torch.optim.Adam (no weight decay, no amsgrad):
//   m ← β₁m + (1−β₁)g,  v ← β₂v + (1−β₂)g²,  p ← p − (lr / (1−β₁ᵗ)) · m / (√v / √(1−β₂ᵗ) + ε)
// with β = (0.9, 0.999) and ε = 1e-8 by default (docs/algorithms.md §1.5).
#pragma once

#include <cmath>
#include <cstring>
#include <vector>

#include "cosil/core/io.hpp"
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

  /// The optimiser's state for a checkpoint: the step count, the learning rate (a schedule may have changed it)
  /// and both moments of every parameter, in parameters() order, bit for bit.
  void save(io::Bytes& b) const {
    b.put_le<std::int64_t>(steps_);
    b.put_f64(config_.learning_rate);
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(first_.size()));
    for (std::size_t k = 0; k < first_.size(); ++k) {
      b.put_le<std::uint32_t>(static_cast<std::uint32_t>(first_[k].rows()));
      b.put_le<std::uint32_t>(static_cast<std::uint32_t>(first_[k].cols()));
      b.put(first_[k].data(), sizeof(S) * static_cast<std::size_t>(first_[k].size()));
      b.put(second_[k].data(), sizeof(S) * static_cast<std::size_t>(second_[k].size()));
    }
  }
  /// Restores save()'s state; the parameter count and every shape must be this optimiser's (named otherwise).
  /// Nothing changes unless the whole record is valid.
  void load(io::Reader& r) {
    const auto steps = r.get_le<std::int64_t>();
    const double lr = r.get_f64();
    if (steps < 0) throw IoError(r.what + ": an optimiser step count of " + std::to_string(steps) + " (corrupt)");
    if (!(std::isfinite(lr) && lr > 0)) throw IoError(r.what + ": an optimiser learning rate of " + std::to_string(lr) + " (corrupt)");
    const auto count = r.get_le<std::uint32_t>();
    if (count != first_.size())
      throw IoError(r.what + ": moments of " + std::to_string(count) + " parameters, this optimiser has " + std::to_string(first_.size()));
    std::vector<std::size_t> offsets;
    for (std::size_t k = 0; k < first_.size(); ++k) {
      const auto rows = r.get_le<std::uint32_t>(), cols = r.get_le<std::uint32_t>();
      if (rows != first_[k].rows() || cols != first_[k].cols())
        throw IoError(r.what + ": moments of '" + parameters_[k].name + "' are " + std::to_string(rows) + "x" + std::to_string(cols) +
                      ", the parameter is " + std::to_string(first_[k].rows()) + "x" + std::to_string(first_[k].cols()));
      offsets.push_back(r.pos);
      const std::size_t bytes = 2 * sizeof(S) * static_cast<std::size_t>(first_[k].size());
      r.need(bytes);
      r.pos += bytes;
    }
    for (std::size_t k = 0; k < first_.size(); ++k) {
      const std::size_t n = sizeof(S) * static_cast<std::size_t>(first_[k].size());
      std::memcpy(first_[k].data(), r.data.data() + offsets[k], n);
      std::memcpy(second_[k].data(), r.data.data() + offsets[k] + n, n);
    }
    steps_ = static_cast<long>(steps);
    config_.learning_rate = lr;
  }

 private:
  ParameterList<S> parameters_;
  AdamConfig config_;
  std::vector<Matrix<S>> first_, second_;
  long steps_ = 0;
};

}  // namespace cosil::nn
