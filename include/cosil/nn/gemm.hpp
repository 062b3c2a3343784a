// cosil/nn/gemm.hpp — the engine's matrix product, C = alpha·op(A)·op(B) + beta·C.
//
// Why not `C.noalias() = A * B`: for large dynamic products Eigen allocates its packing buffers on the heap
// on every call, and the update must not allocate (architecture.md, performance rules). This wrapper calls
// Eigen's own blocked GEMM kernel (the one `operator*` ends in) with packing buffers that belong to the
// calling thread and only ever grow, and splits large products by columns of C over the engine's thread pool.
// op(X) is X or Xᵀ; Eigen's kernel reads a transposed operand in place, cosil's copies op(A) block by block into
// its tiles' order (gemm_tiles.hpp) and reads op(B) in place. beta is 0 (overwrite) or 1 (accumulate).
//
// float products run on cosil's own kernel (cosil/nn/gemm_kernels.hpp) for the CPU's widest instruction set,
// chosen once per process (simd::selected_isa): in a plain Release build on x86-64, whose Eigen kernel is SSE2, it
// runs AVX-512 or AVX2 code; under -march=native it is compiled for the same vectors as Eigen's and measured
// 1.25–1.5× faster on the update's products (docs/performance.md). It takes whole vectors of rows; the rows an
// AVX-512 kernel leaves go to the narrower kernels (AVX2's 8 rows, the portable set's), the last few (≤ 3 in a plain
// build) to an unpacked loop (detail::remainder_gemm); double (the finite-difference tests) and
// `set_eigen_products(true)` use Eigen's kernel.
// With set_bf16_products(true) every float product runs on the bf16 kernel instead (cosil/nn/gemm_bf16.hpp).
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <type_traits>
#include <vector>

#include "cosil/nn/gemm_bf16.hpp"
#include "cosil/nn/gemm_kernels.hpp"
#include "cosil/nn/kernel_switch.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/simd.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

#ifdef COSIL_COUNT_FLOPS
/// Multiply-adds performed by gemm() and PackedLhs::multiply (benchmarks define COSIL_COUNT_FLOPS to report
/// the FLOPs actually performed; off by default, it costs an atomic add per product).
inline std::atomic<long long>& madd_counter() {
  static std::atomic<long long> counter{0};
  return counter;
}
#define COSIL_COUNT_MADDS(m, n, k) ::cosil::nn::madd_counter().fetch_add(static_cast<long long>(m) * (n) * (k), std::memory_order_relaxed)
#else
#define COSIL_COUNT_MADDS(m, n, k) ((void)0)
#endif

/// Process setting (like set_num_threads): whether float products run on Eigen's GEBP kernel instead of cosil's
/// own (false, the default). The two compute the same sums in different orders; the tests compare them and
/// benchmarks time them side by side (`cosil-bench update --products eigen|cosil`, `cosil-bench gemm`).
struct EigenProductsTag {
  static constexpr bool initially = false;
};
inline void set_eigen_products(bool on) { KernelSwitch<EigenProductsTag>::set(on); }
inline bool eigen_products() { return KernelSwitch<EigenProductsTag>::get(); }

/// Whether a product in S runs on cosil's kernel: float, unless set_eigen_products(true).
template <class S>
bool own_products() {
  return std::is_same_v<S, float> && !eigen_products();
}

/// Whether a product's entries are the same wherever gemm() splits C (cosil's float and bf16 kernels sum every
/// entry in one fixed order; Eigen's chooses its blocking from the part's shape): only then may the split follow
/// the threads' measured speeds (nn::SplitBalance), which vary from run to run.
/// `rows`: the product's m, which decides whether it runs on the bf16 kernel (in_bf16_products); without it, a product
/// of at least bf16_min_rows rows (the recurrent layers' time loops).
template <class S>
bool split_independent_products(Index rows = bf16_min_rows) {
  return in_bf16_products<S>(rows) || own_products<S>();
}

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
void eigen_gemm(bool ta, bool tb, Index m, Index n, Index k, S alpha, const S* a, Index lda, const S* b, Index ldb,
                S* c, Index ldc) {
  if (!ta && !tb) gemm_kernel<S, false, false>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else if (ta && !tb) gemm_kernel<S, true, false>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else if (!ta && tb) gemm_kernel<S, false, true>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else gemm_kernel<S, true, true>(m, n, k, alpha, a, lda, b, ldb, c, ldc);
}

/// C (m × n, column stride ldc) = 0.
template <class S>
void zero(Index m, Index n, S* c, Index ldc) {
  for (Index j = 0; j < n; ++j) std::fill_n(c + j * ldc, m, S(0));
}

/// Rows left below every vector size of the kernels (at most 3 on a plain build's 4-float vectors) are summed
/// without packing when there are at most this many; more go to Eigen's kernel.
inline constexpr Index few_rows_max = 4;

/// x · y over k entries with 16 partial sums in a fixed order (entry p into sum p mod 16, then a fixed tree), so
/// that the result does not depend on the operands' alignment or on how a product was split over threads.
template <class S>
S fixed_order_dot(const S* x, const S* y, Index k) {
  S part[16] = {};
  Index p = 0;
  for (; p + 16 <= k; p += 16)
    for (int l = 0; l < 16; ++l) part[l] += x[p + l] * y[p + l];
  S tail = 0;
  for (; p < k; ++p) tail += x[p] * y[p];
  for (int w = 8; w >= 1; w /= 2)
    for (int l = 0; l < w; ++l) part[l] += part[l + w];
  return part[0] + tail;
}

/// C(m×n) += alpha·op(A)·op(B) for m ≤ few_rows_max, on the calling thread, without packing op(B) (Eigen's kernel
/// packs all of it, 256 × 5,120 for a critic's Q head, to make one row): op(A)'s rows, read in place where they are
/// contiguous (op(A) = Aᵀ) and copied otherwise, then each entry of C is a dot product with a column of op(B) (B as
/// stored) or, for op(B) = Bᵀ, each row of C sums the rows of op(B) — B's columns — scaled by op(A)'s entries.
/// Every entry is summed in an order fixed by k alone. Buffers are per thread and only ever grow.
template <class S>
void few_rows_gemm(bool ta, bool tb, Index m, Index n, Index k, S alpha, const S* a, Index lda, const S* b, Index ldb,
                   S* c, Index ldc) {
  static thread_local std::vector<S> copied, sums;
  const S* rows = a;  // row r at rows + r · row_stride
  Index row_stride = lda;
  if (!ta) {
    if (copied.size() < static_cast<std::size_t>(m * k)) copied.resize(static_cast<std::size_t>(m * k));
    for (Index r = 0; r < m; ++r)
      for (Index p = 0; p < k; ++p) copied[static_cast<std::size_t>(r * k + p)] = a[r + p * lda];
    rows = copied.data();
    row_stride = k;
  }
  if (!tb) {
    for (Index j = 0; j < n; ++j)
      for (Index r = 0; r < m; ++r) c[r + j * ldc] += alpha * fixed_order_dot(rows + r * row_stride, b + j * ldb, k);
    return;
  }
  if (sums.size() < static_cast<std::size_t>(m * n)) sums.resize(static_cast<std::size_t>(m * n));
  std::fill_n(sums.begin(), m * n, S(0));
  for (Index p = 0; p < k; ++p) {
    const S* row = b + p * ldb;  // op(B)'s row p: B's column p, n values
    for (Index r = 0; r < m; ++r) {
      const S w = rows[r * row_stride + p];
      S* sum = sums.data() + r * n;
      for (Index j = 0; j < n; ++j) sum[j] += w * row[j];
    }
  }
  for (Index j = 0; j < n; ++j)
    for (Index r = 0; r < m; ++r) c[r + j * ldc] += alpha * sums[static_cast<std::size_t>(r * n + j)];
}

/// C(m×n) = alpha·op(A)·op(B) + beta·C (beta 1: accumulate, 0: written) for the rows that `isa`'s kernel leaves
/// (fewer than its vector): the whole vectors of the narrower kernels this CPU runs first — an AVX2 kernel for 8
/// of the 8–15 rows an AVX-512 one leaves, then the portable one — so that a layer of 40 rows (an LSTM's input
/// gradient over a 32 + 8 input) does not send 8 rows × 5,120 columns to Eigen's SSE2 kernel in a plain build;
/// then few_rows_gemm for at most few_rows_max rows, Eigen's kernel for more.
template <class S>
void remainder_gemm(simd::Isa isa, bool accumulate, bool ta, bool tb, Index m, Index n, Index k, S alpha, const S* a,
                    Index lda, const S* b, Index ldb, S* c, Index ldc) {
  int wider = gemm_kernels::vector_size<S>(isa);
  for (const simd::Isa narrower : {simd::Isa::avx2, simd::Isa::portable}) {
    const int v = gemm_kernels::vector_size<S>(narrower);
    if (v >= wider || !simd::runnable<S>(narrower)) continue;
    wider = v;
    const Index rows = m - m % v;
    if (rows == 0) continue;
    gemm_kernels::multiply<S>(narrower, accumulate, ta, tb, rows, n, k, alpha, a, lda, nullptr, b, ldb, c, ldc);
    a += ta ? rows * lda : rows;
    c += rows;
    m -= rows;
  }
  if (m == 0) return;
  if (!accumulate) zero(m, n, c, ldc);
  if (m <= few_rows_max) few_rows_gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, c, ldc);
  else eigen_gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, c, ldc);
}

/// Single-threaded C(m×n) = alpha·op(A)·op(B) + beta·C, beta 1 (accumulate) or 0: on cosil's kernel for the CPU's
/// widest set (own_products: float, whole vectors of rows; it writes C without reading it when beta is 0), on
/// Eigen's for the rest (which only accumulates: its rows of C are zeroed first).
/// `in_bf16`: on the bf16 kernel (in_bf16_products(m) of the whole product, decided before any split so that the
/// threads' parts run on the kernel the unsplit product would).
template <class S>
void gemm_dispatch(bool in_bf16, bool accumulate, bool ta, bool tb, Index m, Index n, Index k, S alpha, const S* a,
                   Index lda, const S* b, Index ldb, S* c, Index ldc) {
  if constexpr (std::is_same_v<S, float>) {
    if (in_bf16) {  // every row on the bf16 kernel (it pads a last partial vector itself)
      bf16::multiply(accumulate, ta, tb, m, n, k, alpha, a, lda, nullptr, b, ldb, c, ldc);
      return;
    }
  } else {
    (void)in_bf16;
  }
  if (own_products<S>()) {
    const simd::Isa isa = simd::selected_isa<S>();
    const Index whole = m - m % gemm_kernels::vector_size<S>(isa);
    if (whole > 0) gemm_kernels::multiply<S>(isa, accumulate, ta, tb, whole, n, k, alpha, a, lda, nullptr, b, ldb, c, ldc);
    if (whole == m) return;
    a += ta ? whole * lda : whole;
    c += whole;
    m -= whole;
    remainder_gemm(isa, accumulate, ta, tb, m, n, k, alpha, a, lda, b, ldb, c, ldc);
    return;
  }
  if (!accumulate) zero(m, n, c, ldc);
  eigen_gemm(ta, tb, m, n, k, alpha, a, lda, b, ldb, c, ldc);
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
  if (beta != S(0) && beta != S(1)) throw Error(cosil::detail::concat("gemm: beta is ", beta, "; it must be 0 (overwrite C) or 1 (add to C)"));
  const bool accumulate = beta == S(1);
  if (m == 0 || n == 0 || k == 0) {
    if (!accumulate) C.setZero();
    return;
  }
  COSIL_COUNT_MADDS(m, n, k);
  const S* a = A.data();
  const S* b = B.data();
  S* c = C.data();
  const Index lda = A.outerStride(), ldb = B.outerStride(), ldc = C.outerStride();
  const bool in_bf16 = in_bf16_products<S>(m);
  const bool independent = split_independent_products<S>(m);
  int parts = threads == 0 ? available_threads() : threads;
  if (static_cast<double>(m) * n * k < parallel_gemm_min_madds) parts = 1;
  if (parts > 1 && n >= 2 * parts) {
    // Split the columns of C (and of op(B)), by the threads' speeds where the kernel allows; each part writes its
    // own columns, so no synchronisation.
    run_split(SplitKind::products, n, 1, parts, [&](Index j0, Index j1) {
      const S* bj = trans_b ? b + j0 : b + j0 * ldb;
      detail::gemm_dispatch(in_bf16, accumulate, trans_a, trans_b, m, j1 - j0, k, alpha, a, lda, bj, ldb, c + j0 * ldc, ldc);
    }, independent);
  } else if (parts > 1 && m >= 16 * parts) {
    // Few columns (a recurrent step): split the rows of C (and of op(A)) instead, at multiples of 16 rows (whole
    // vectors of every kernel, so each row is computed as on one thread).
    run_split(SplitKind::products, m, 16, parts, [&](Index i0, Index i1) {
      const S* ai = trans_a ? a + i0 * lda : a + i0;
      detail::gemm_dispatch(in_bf16, accumulate, trans_a, trans_b, i1 - i0, n, k, alpha, ai, lda, b, ldb, c + i0, ldc);
    }, independent);
  } else {
    detail::gemm_dispatch(in_bf16, accumulate, trans_a, trans_b, m, n, k, alpha, a, lda, b, ldb, c, ldc);
  }
}

/// A left operand packed once into a GEMM kernel's format, for products repeated with many small right operands:
/// the recurrent product W_hh·h_{t-1} of every time step (and W_hhᵀ·δ in the backward pass). A product that packed
/// it would repack the 512 × 128 weight at every step — as much memory traffic as the step's arithmetic.
/// `pack` prepares `multiply`, on the kernel gemm() uses (the bf16 kernel while bf16_products, cosil's where
/// own_products, else Eigen's);
/// `pack_for_packed_rhs` prepares `multiply_packed`, Eigen's kernel on a right operand already in Eigen's panel
/// format (Conv2d's packed path). Both multiplies are thread-safe (read-only on the packed panels), so the threads
/// of a time loop share one PackedLhs.
template <class S>
class PackedLhs {
 public:
  /// Packs op(A) = A (trans = false) or Aᵀ (m × k) for `multiply`.
  void pack(const ConstRef<S>& A, bool trans) {
    set_shape(A, trans);
    if constexpr (std::is_same_v<S, float>) {
      if (in_bf16_products<S>(m_)) {  // packed for the bf16 kernel, every row (set_bf16_products)
        packing_ = Packing::bf16;
        const auto words = static_cast<std::size_t>(bf16::packed_words(m_, k_));
        if (bf16_block_.size() < words) bf16_block_.resize(words);
        bf16::pack(A.data(), A.outerStride(), trans, m_, k_, bf16_block_.data());
        return;
      }
    }
    if (!own_products<S>()) {
      pack_eigen(A, trans);
      return;
    }
    // op(A)'s whole vectors of rows packed for cosil's kernel, the last m mod 8 (or 16) rows kept column-major for
    // the narrower kernels and the unpacked loop, as gemm() splits a product (detail::remainder_gemm).
    packing_ = Packing::own;
    isa_ = simd::selected_isa<S>();
    whole_ = m_ - m_ % gemm_kernels::vector_size<S>(isa_);
    if (own_block_.size() < static_cast<std::size_t>(m_ * k_)) own_block_.resize(static_cast<std::size_t>(m_ * k_));
    gemm_kernels::pack<S>(isa_, A.data(), A.outerStride(), trans, whole_, k_, own_block_.data());
    Eigen::Map<Matrix<S>> rest(own_block_.data() + whole_ * k_, m_ - whole_, k_);
    if (trans) rest = A.rightCols(m_ - whole_).transpose();
    else rest = A.bottomRows(m_ - whole_);
  }
  /// Packs op(A) in Eigen's panel format for `multiply_packed`.
  void pack_for_packed_rhs(const ConstRef<S>& A, bool trans) {
    set_shape(A, trans);
    pack_eigen(A, trans);
  }
  Index rows() const { return m_; }
  Index depth() const { return k_; }

  /// C (m × n) += alpha·op(A)·B for a right operand already packed in Eigen's panel format (rhs_panel_width below
  /// describes it), after pack_for_packed_rhs; runs on the calling thread.
  void multiply_packed(S alpha, const S* packed_rhs, Index n, S* c, Index ldc) const {
    if (packing_ != Packing::eigen) throw Error("PackedLhs::multiply_packed: op(A) was packed by pack(), not pack_for_packed_rhs()");
    if (n == 0 || m_ == 0 || k_ == 0) return;
    COSIL_COUNT_MADDS(m_, n, k_);
    using Traits = Eigen::internal::gebp_traits<S, S>;
    using ResMapper = Eigen::internal::blas_data_mapper<S, Index, Eigen::ColMajor, Eigen::Unaligned, 1>;
    Eigen::internal::gebp_kernel<S, S, Index, ResMapper, Traits::mr, Traits::nr, false, false> gebp;
    gebp(ResMapper(c, ldc), block_.data(), packed_rhs, m_, k_, n, alpha);
  }

  /// C (m × n) = alpha·op(A)·B + beta·C, with B (k × n); runs on the calling thread.
  void multiply(S alpha, const ConstRef<S>& B, S beta, MutRef<S> C) const {
    if (B.rows() != k_ || C.rows() != m_ || C.cols() != B.cols())
      throw Error(cosil::detail::concat("PackedLhs: op(A) is ", m_, "x", k_, ", B is ", B.rows(), "x", B.cols(), ", C is ", C.rows(), "x", C.cols()));
    if (beta != S(0) && beta != S(1)) throw Error(cosil::detail::concat("PackedLhs: beta is ", beta, "; it must be 0 or 1"));
    const Index n = B.cols();
    if (n == 0 || m_ == 0 || k_ == 0) {
      if (beta == S(0)) C.setZero();
      return;
    }
    COSIL_COUNT_MADDS(m_, n, k_);
    if constexpr (std::is_same_v<S, float>) {
      if (packing_ == Packing::bf16) {
        bf16::multiply(beta == S(1), false, false, m_, n, k_, alpha, nullptr, 0, bf16_block_.data(), B.data(), B.outerStride(),
                       C.data(), C.outerStride());
        return;
      }
    }
    if (packing_ == Packing::own) {  // C is written, not read, where beta is 0 (as in gemm())
      if (whole_ > 0)
        gemm_kernels::multiply<S>(isa_, beta == S(1), false, false, whole_, n, k_, alpha, nullptr, 0, own_block_.data(), B.data(),
                                  B.outerStride(), C.data(), C.outerStride());
      if (whole_ < m_)
        detail::remainder_gemm(isa_, beta == S(1), false, false, m_ - whole_, n, k_, alpha, own_block_.data() + whole_ * k_,
                               m_ - whole_, B.data(), B.outerStride(), C.data() + whole_, C.outerStride());
      return;
    }
    if (beta == S(0)) C.setZero();
    using Traits = Eigen::internal::gebp_traits<S, S>;
    using RhsMapper = Eigen::internal::const_blas_data_mapper<S, Index, Eigen::ColMajor>;
    using ResMapper = Eigen::internal::blas_data_mapper<S, Index, Eigen::ColMajor, Eigen::Unaligned, 1>;
    static thread_local std::vector<S, Eigen::aligned_allocator<S>> rhs_block;
    if (rhs_block.size() < static_cast<std::size_t>(k_ * n + 64)) rhs_block.resize(static_cast<std::size_t>(k_ * n + 64) * 2);
    Eigen::internal::gemm_pack_rhs<S, Index, RhsMapper, Traits::nr, Eigen::ColMajor> pack_rhs;
    pack_rhs(rhs_block.data(), RhsMapper(B.data(), B.outerStride()), k_, n);
    Eigen::internal::gebp_kernel<S, S, Index, ResMapper, Traits::mr, Traits::nr, false, false> gebp;
    gebp(ResMapper(C.data(), C.outerStride()), block_.data(), rhs_block.data(), m_, k_, n, alpha);
  }

 private:
  void set_shape(const ConstRef<S>& A, bool trans) {
    m_ = trans ? A.cols() : A.rows();
    k_ = trans ? A.rows() : A.cols();
  }
  void pack_eigen(const ConstRef<S>& A, bool trans) {
    if (block_.size() < static_cast<std::size_t>(m_ * k_ + 64)) block_.resize(static_cast<std::size_t>(m_ * k_ + 64));
    if (trans) pack_impl<Eigen::RowMajor>(A);
    else pack_impl<Eigen::ColMajor>(A);
    packing_ = Packing::eigen;
  }
  template <int Order>
  void pack_impl(const ConstRef<S>& A) {
    using Traits = Eigen::internal::gebp_traits<S, S>;
    using LhsMapper = Eigen::internal::const_blas_data_mapper<S, Index, Order>;
    Eigen::internal::gemm_pack_lhs<S, Index, LhsMapper, Traits::mr, Traits::LhsProgress, typename Traits::LhsPacket4Packing, Order> pack_lhs;
    pack_lhs(block_.data(), LhsMapper(A.data(), A.outerStride()), k_, m_);
  }

  std::vector<S, Eigen::aligned_allocator<S>> block_;  // Eigen's panel format (multiply_packed; multiply on Eigen's kernel)
  std::vector<S, CacheAligned<S>> own_block_;  // cosil's kernel's packing of op(A), then its last rows column-major
  std::vector<std::uint32_t, CacheAligned<std::uint32_t>> bf16_block_;  // the bf16 kernel's packing of op(A)
  /// Which format the last pack wrote, and so which kernel `multiply` runs: Eigen's panels in block_ (pack() on
  /// Eigen's products, or pack_for_packed_rhs), cosil's in own_block_ (own_products), bf16 pairs in bf16_block_
  /// (bf16_products).
  enum class Packing { none, eigen, own, bf16 };
  Packing packing_ = Packing::none;
  simd::Isa isa_ = simd::Isa::portable;
  Index m_ = 0, k_ = 0, whole_ = 0;
};

/// Columns per panel of the kernel's packed right operand (Eigen's gebp_traits::nr). The layout multiply_packed
/// reads, as Eigen 3.4's gemm_pack_rhs writes it for a column-major k × n operand with nr = 4: panels of 4 columns,
/// each stored row by row (the panel's 4 values of row 0, then of row 1, …), then the remaining columns one after
/// the other. Conv2d writes its implicit patch matrix straight into it (cosil/nn/conv.hpp).
template <class S>
inline constexpr Index rhs_panel_width = Eigen::internal::gebp_traits<S, S>::nr;

}  // namespace cosil::nn
