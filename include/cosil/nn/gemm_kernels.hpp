// cosil/nn/gemm_kernels.hpp — the engine's own float matrix-product kernel, compiled for every instruction set of
// cosil/nn/simd.hpp and chosen at run time (docs/performance.md, "the default build picks the wide kernels").
//
// Why: Eigen's GEBP kernel is compiled for the build's flags. A plain Release build for x86-64 (a downstream
// project's, CI's) gets its SSE2 code — 4 floats per instruction where the CPU has 8 or 16 — and the products of
// the recurrent update, 74 % of its time, then run 2.3× slower than under -march=native (Car-Flag's update,
// measured). This kernel is written once (cosil/nn/gemm_tiles.hpp) and compiled also inside regions for AVX2 + FMA
// and AVX-512, so such a build runs its products on the CPU's widest vectors. Where the build's own flags are as
// wide (-march=native), gemm() keeps Eigen's kernel (cosil/nn/gemm.hpp).
//
// The tile: MP vectors of rows of C × 6 columns of accumulators in registers; each step q loads MP vectors of
// a column of op(A) (contiguous: op(A) is column-major) and broadcasts 6 values of op(B), one FMA per accumulator.
// op(B) is read in place in both orientations (for op(B) = Bᵀ the 6 values of one step are consecutive); op(A) is
// copied block by block (256 rows × 256 steps) into the tiles' order, so that each tile reads one stream of
// consecutive vectors — or packed once for a weight multiplied many times (PackedLhs), or, for products of
// fewer than 16 columns, read in place.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <vector>

#include "cosil/nn/simd.hpp"
#include "cosil/nn/types.hpp"

#define COSIL_SIMD_TILES "cosil/nn/gemm_tiles.hpp"
#include "cosil/nn/simd_tiles.hpp"

namespace cosil::nn::gemm_kernels {

/// The vector size of `isa`'s float kernels (the multiple of rows they take).
template <class S>
int vector_size(simd::Isa isa) {
#ifdef COSIL_ISA_DISPATCH
  if constexpr (simd::avx512::supports<S>) {
    if (isa == simd::Isa::avx512) return simd::avx512::Vec<S>::size;
    if (isa == simd::Isa::avx2) return simd::avx2::Vec<S>::size;
  }
#endif
  (void)isa;
  return simd::portable::Vec<S>::size;
}

/// Calls f(K{}) with the product kernels of `isa` (K: simd::portable::GemmKernels, or the avx2 or avx512 one).
template <class S, class F>
decltype(auto) with_kernels(simd::Isa isa, F&& f) {
#ifdef COSIL_ISA_DISPATCH
  if constexpr (simd::avx512::supports<S>) {
    if (isa == simd::Isa::avx512) return f(simd::avx512::GemmKernels{});
    if (isa == simd::Isa::avx2) return f(simd::avx2::GemmKernels{});
  }
#endif
  (void)isa;
  return f(simd::portable::GemmKernels{});
}

/// C (m × n) = alpha·op(A)·op(B) + beta·C on `isa`'s kernel, beta 1 (accumulate) or 0 (C only written, never
/// read), m a multiple of vector_size<S>(isa). op(A) = A or Aᵀ (trans_a; A with column stride lda), or, when
/// `prepacked` is not null, op(A) as `pack` wrote it (a and lda are then not read); op(B) = B or Bᵀ (trans_b),
/// read in place.
template <class S>
void multiply(simd::Isa isa, bool accumulate, bool trans_a, bool trans_b, Index m, Index n, Index k, S alpha, const S* a,
              Index lda, const S* prepacked, const S* b, Index ldb, S* c, Index ldc) {
  with_kernels<S>(isa, [&]<class K>(K) {
    if (trans_b) K::template multiply<S, true>(accumulate, m, n, k, alpha, a, lda, trans_a, prepacked, b, ldb, c, ldc);
    else K::template multiply<S, false>(accumulate, m, n, k, alpha, a, lda, trans_a, prepacked, b, ldb, c, ldc);
  });
}

/// op(A) (m × k, m a multiple of vector_size<S>(isa)) packed into `packed` (m·k scalars) for `multiply`'s
/// prepacked operand: a weight packed once and multiplied many times (the recurrent step, PackedLhs).
template <class S>
void pack(simd::Isa isa, const S* a, Index lda, bool trans_a, Index m, Index k, S* packed) {
  with_kernels<S>(isa, [&]<class K>(K) { K::template pack<S>(a, lda, trans_a, m, k, packed); });
}

}  // namespace cosil::nn::gemm_kernels
