// cosil/nn/gemm.hpp — the engine's matrix product, C = alpha·op(A)·op(B) + beta·C.
//
// Why not `C.noalias() = A * B`: for large dynamic products Eigen allocates its packing buffers on the heap
// on every call, and the update must not allocate (architecture.md, performance rules). This wrapper calls
// Eigen's own blocked GEMM kernel (the one `operator*` ends in) with packing buffers that belong to the
// calling thread and only ever grow, and splits large products by columns of C over the engine's thread pool.
// op(X) is X or Xᵀ; a transposed operand is read in place (no copy). beta is 0 (overwrite) or 1 (accumulate).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstddef>

#include "cosil/nn/parallel.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

namespace detail {

/// Eigen's level-3 blocking with buffers owned here (grow-only), so the kernel never allocates.
template <class S>
class GemmBlocking : public Eigen::internal::level3_blocking<S, S> {
 public:
  void prepare(Index m, Index n, Index k) {
    Index kc = k, mc = m, nc = n;
    Eigen::internal::computeProductBlockingSizes<S, S>(kc, mc, nc, Index{1});
    this->m_kc = kc;
    this->m_mc = mc;
    this->m_nc = nc;
    grow(a_, static_cast<std::size_t>(mc * kc));
    grow(b_, static_cast<std::size_t>(kc * nc));
    this->m_blockA = a_.data();
    this->m_blockB = b_.data();
  }

 private:
  using Buffer = std::vector<S, Eigen::aligned_allocator<S>>;
  static void grow(Buffer& buffer, std::size_t size) {
    if (buffer.size() < size) buffer.resize(size + size / 4 + 64);
  }
  Buffer a_, b_;
};

template <class S>
GemmBlocking<S>& thread_blocking() {
  static thread_local GemmBlocking<S> blocking;
  return blocking;
}

/// Single-threaded C(m×n) += alpha·op(A)·op(B) on raw column-major storage.
template <class S, bool TransA, bool TransB>
void gemm_kernel(Index m, Index n, Index k, S alpha, const S* a, Index lda, const S* b, Index ldb, S* c,
                 Index ldc) {
  if (m == 0 || n == 0 || k == 0) return;
  auto& blocking = thread_blocking<S>();
  blocking.prepare(m, n, k);
  Eigen::internal::general_matrix_matrix_product<Index, S, TransA ? Eigen::RowMajor : Eigen::ColMajor, false, S,
                                                 TransB ? Eigen::RowMajor : Eigen::ColMajor, false, Eigen::ColMajor,
                                                 1>::run(m, n, k, a, lda, b, ldb, c, 1, ldc, alpha, blocking,
                                                         nullptr);
}

template <class S>
void gemm_dispatch(bool ta, bool tb, Index m, Index n, Index k, S alpha, const S* a, Index lda, const S* b,
                   Index ldb, S* c, Index ldc) {
  if (!ta && !tb) gemm_kernel<S, false, false>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else if (ta && !tb) gemm_kernel<S, true, false>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else if (!ta && tb) gemm_kernel<S, false, true>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else gemm_kernel<S, true, true>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
}

}  // namespace detail

/// Below this many multiply-adds a product runs on the calling thread (splitting costs more than it saves).
inline constexpr double parallel_gemm_min_madds = 1.5e6;

/// C = alpha·op(A)·op(B) + beta·C with op(X) = X (trans = false) or Xᵀ (trans = true); beta ∈ {0, 1}.
/// `threads` = 0 uses the engine's pool when the product is large enough; 1 forces the calling thread.
template <class S>
void gemm(S alpha, const ConstRef<S>& A, bool trans_a, const ConstRef<S>& B, bool trans_b, S beta, MutRef<S> C,
          int threads = 0) {
  const Index m = trans_a ? A.cols() : A.rows();
  const Index k = trans_a ? A.rows() : A.cols();
  const Index kb = trans_b ? B.cols() : B.rows();
  const Index n = trans_b ? B.rows() : B.cols();
  if (k != kb || C.rows() != m || C.cols() != n)
    throw Error(cosil::detail::concat("gemm: op(A) is ", m, "x", k, ", op(B) is ", kb, "x", n, ", C is ",
                                      C.rows(), "x", C.cols()));
  if (beta == S(0)) C.setZero();
  if (m == 0 || n == 0 || k == 0) return;
  const S* a = A.data();
  const S* b = B.data();
  S* c = C.data();
  const Index lda = A.outerStride(), ldb = B.outerStride(), ldc = C.outerStride();
  int parts = threads == 0 ? num_threads() : threads;
  if (static_cast<double>(m) * n * k < parallel_gemm_min_madds) parts = 1;
  if (parts > 1 && n >= 2 * parts) {
    // Split the columns of C (and of op(B)); each part writes its own columns, so no synchronisation.
    auto part = [&](int p) {
      const Index j0 = split_begin(n, parts, p), j1 = split_begin(n, parts, p + 1);
      const S* bj = trans_b ? b + j0 : b + j0 * ldb;
      detail::gemm_dispatch(trans_a, trans_b, m, j1 - j0, k, alpha, a, lda, bj, ldb, c + j0 * ldc, ldc);
    };
    thread_pool().run(parts, part);
  } else if (parts > 1 && m >= 16 * parts) {
    // Few columns (a recurrent step): split the rows of C (and of op(A)) instead.
    auto part = [&](int p) {
      const Index i0 = split_begin(m / 8, parts, p) * 8, i1 = p + 1 == parts ? m : split_begin(m / 8, parts, p + 1) * 8;
      const S* ai = trans_a ? a + i0 * lda : a + i0;
      detail::gemm_dispatch(trans_a, trans_b, i1 - i0, n, k, alpha, ai, lda, b, ldb, c + i0, ldc);
    };
    thread_pool().run(parts, part);
  } else {
    detail::gemm_dispatch(trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, c, ldc);
  }
}

}  // namespace cosil::nn
