// cosil/nn/kernel_switch.hpp — the process-wide switches between the engine's own kernels and the code they
// replaced (like set_num_threads: set once, read on every call). Tests compare the two sides and benchmarks time them
// in one binary: set_eigen_products (cosil/nn/gemm.hpp), set_implicit_convolutions (cosil/nn/conv_kernels.hpp),
// set_eigen_lstm_cell (cosil/nn/lstm_cell.hpp).
#pragma once

#include <atomic>

namespace cosil::nn {

/// One switch per Tag (a type with `static constexpr bool initially`), shared by every thread.
template <class Tag>
struct KernelSwitch {
  static void set(bool on) { value().store(on, std::memory_order_relaxed); }
  static bool get() { return value().load(std::memory_order_relaxed); }

 private:
  static std::atomic<bool>& value() {
    static std::atomic<bool> on{Tag::initially};
    return on;
  }
};

}  // namespace cosil::nn
