// cosil/nn/types.hpp — matrices, views and parameters of the engine.
//
// Layout: one column per sample (MiniDNN's convention), column-major Eigen matrices. A time-major batch of
// sequences is packed (see cosil/nn/packed.hpp): the columns of time step t follow those of t-1, and only
// valid steps have a column, so every layer between the recurrent ones works on a plain (features × N)
// matrix with no padding.
//
// Layers read and write through `ConstRef` / `MutRef` (Eigen::Ref with a dynamic outer stride), which bind to
// whole matrices and to column ranges (`M.leftCols(n)`, `M.middleCols(a, n)`) without a copy. Workspaces
// are matrices sized once to a capacity in columns; a batch uses their left columns, so changing the number
// of valid steps from batch to batch never allocates.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>
#include <new>
#include <string>
#include <string_view>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/nn/parallel.hpp"

namespace cosil::nn {

using Index = Eigen::Index;

template <class S>
using Matrix = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;  // column-major
template <class S>
using Vector = Eigen::Matrix<S, Eigen::Dynamic, 1>;
template <class S>
using MutRef = Eigen::Ref<Matrix<S>, 0, Eigen::OuterStride<>>;
template <class S>
using ConstRef = Eigen::Ref<const Matrix<S>, 0, Eigen::OuterStride<>>;

/// A trainable tensor: its value and the gradient accumulated by backward passes (same shape).
template <class S>
struct Parameter {
  std::string name;  ///< e.g. "weight", "weight_ih_l0" (PyTorch's names); networks prefix their path
  Matrix<S> value;
  Matrix<S> grad;

  Parameter() = default;
  Parameter(std::string n, Index rows, Index cols)
      : name(std::move(n)), value(Matrix<S>::Zero(rows, cols)), grad(Matrix<S>::Zero(rows, cols)) {}
};

/// A flat list of a network's parameters with their full names, collected once (e.g. at a learner's
/// construction) from the network's `for_each_parameter(prefix, f)`; optimisers, Polyak averaging and
/// (de)serialisation iterate over it.
template <class S>
struct ParameterRef {
  std::string name;
  Parameter<S>* parameter;
};
template <class S>
using ParameterList = std::vector<ParameterRef<S>>;

template <class S, class Net>
ParameterList<S> parameters_of(Net& net, const std::string& prefix = "") {
  ParameterList<S> list;
  net.for_each_parameter(prefix, [&](const std::string& name, Parameter<S>& p) { list.push_back({name, &p}); });
  return list;
}

/// The name of the first parameter of `list` holding a NaN or an infinity (empty: all finite). The training loop's
/// guard calls it after every update; a non-finite gradient shows up as the parameter its Adam step corrupted.
template <class S>
std::string_view first_non_finite(const ParameterList<S>& list) {
  for (const auto& ref : list)
    if (!ref.parameter->value.allFinite()) return ref.name;
  return {};
}

template <class S>
void zero_grad(const ParameterList<S>& list) {
  for (auto& ref : list) ref.parameter->grad.setZero();
}

/// Polyak averaging of a target network, φ̄ ← (1 − τ)φ̄ + τφ (docs/algorithms.md §1.5); the lists pair up.
template <class S>
void polyak_average(const ParameterList<S>& target, const ParameterList<S>& online, S tau) {
  for (std::size_t p = 0; p < online.size(); ++p)
    target[p].parameter->value = (S(1) - tau) * target[p].parameter->value + tau * online[p].parameter->value;
}

template <class S>
Index parameter_count(const ParameterList<S>& list) {
  Index n = 0;
  for (auto& ref : list) n += ref.parameter->value.size();
  return n;
}

/// Makes `m` at least rows × cols (rows exact); never shrinks, so a workspace sized to its largest batch once
/// is never reallocated.
template <class S>
void reserve_cols(Matrix<S>& m, Index rows, Index cols) {
  if (m.rows() != rows || m.cols() < cols) m.resize(rows, std::max(cols, m.rows() == rows ? m.cols() : Index{0}));
}

inline std::string join_name(const std::string& prefix, const std::string& name) {
  return prefix.empty() ? name : prefix + "." + name;
}

/// Checks a view's shape and names it in the error.
template <class M>
void require_shape(const M& m, Index rows, Index cols, const char* what) {
  if (m.rows() != rows || m.cols() != cols)
    throw Error(detail::concat(what, " has shape ", m.rows(), "x", m.cols(), ", expected ", rows, "x", cols));
}

/// sum (rows × 1) += Σ_j G[:, j], the bias gradient of a layer whose output gradient is G. Swept column by column,
/// four at a time — contiguous reads, one vectorised add per column — because `G.rowwise().sum()` walks each packet
/// of rows across all columns, G's column stride apart (measured 4–6 % of a Car-Flag update, docs/performance.md).
/// Large sums (an LSTM's 512 × 5,120 gate gradient) split their rows over the threads in blocks of 16 (a cache
/// line of floats, so no two threads write one line); each row is summed in the same order on any split, so the
/// result does not depend on the thread count.
template <class S>
void add_row_sums(const ConstRef<S>& G, MutRef<S> sum) {
  require_shape(sum, G.rows(), 1, "row sums");
  const Index n = G.cols();
  parallel_ranges(G.rows(), static_cast<double>(G.size()), [&](Index r0, Index r1) {
    const Index rows = r1 - r0;
    auto total = sum.col(0).segment(r0, rows);
    const auto g = G.middleRows(r0, rows);
    Index j = 0;
    for (; j + 4 <= n; j += 4) total += (g.col(j) + g.col(j + 1)) + (g.col(j + 2) + g.col(j + 3));
    for (; j < n; ++j) total += g.col(j);
  }, /*block=*/16);
}

/// Allocates on 64-byte boundaries (a cache line, an AVX-512 vector): the kernels' packed operands, whose vector
/// loads would otherwise straddle two lines wherever malloc returns 16-byte alignment (Eigen's aligned_allocator
/// aligns to the build's vectors only: 16 bytes in a plain x86-64 build).
template <class T>
struct CacheAligned {
  using value_type = T;
  static constexpr std::align_val_t alignment{64};
  CacheAligned() = default;
  template <class U>
  CacheAligned(const CacheAligned<U>&) noexcept {}
  T* allocate(std::size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), alignment)); }
  void deallocate(T* p, std::size_t) noexcept { ::operator delete(p, alignment); }
  template <class U>
  bool operator==(const CacheAligned<U>&) const noexcept { return true; }
};

}  // namespace cosil::nn
