// cosil/nn/gemm_bf16.hpp — the opt-in reduced-precision matrix product: operands rounded to bfloat16, products and
// sums in float (AVX512-BF16's VDPBF16PS), C = alpha·op(A)·op(B) + beta·C as in cosil/nn/gemm.hpp.
//
// Why: a bf16 × bf16 product is exact in float, and VDPBF16PS performs two of them and their sum per 32-bit lane
// where VFMADD231PS performs one, so the same registers and the same tile do twice the multiply-adds per
// instruction. The price is the operands' precision: bf16 keeps float's exponent and 8 bits of its significand, so
// each operand carries a relative rounding error of up to 2⁻⁸; the sums stay in float. It is off by default
// (`set_bf16_products`, `cosil train --precision bf16`): the fp32 path is the one the fixtures and the
// finite-difference tests check, and a run records its precision (run.cfg) so that it is resumed and evaluated in
// it. docs/design.md ("bf16 products") says what was validated.
//
// What runs in bf16 when it is on: every float product of gemm() and PackedLhs::multiply with at least
// bf16_min_rows (16) rows — the layers' forward passes, their input and weight gradients, the recurrent step,
// acting. Products of fewer rows (the heads' 1–2 outputs, their weight gradients) stay in float: they are bound by
// converting op(B), not by the multiply-adds (bf16_min_rows below says why). The implicit convolutions
// (Block-Picking's encoder, cosil/nn/conv_kernels.hpp) and PackedLhs::multiply_packed stay in float.
//
// The kernel (one instruction set: AVX-512F + BW + BF16, compiled in a `#pragma GCC target` region like the other
// wide kernels, cosil/nn/simd.hpp): the tile is that of the float kernel (gemm_tiles.hpp) — up to 4 vectors of 16
// rows × 6 columns of float accumulators — over *pairs* of depth steps. op(A) is packed one depth block (256 depth
// steps, every row: m × 512 bytes) at a time: for each pair (q, q+1), 16 rows' two values side by side in one 32-bit
// lane; op(B) is packed once per depth block and column block (384 columns), strip by strip (6 columns), one
// 32-bit word (the pair) per column, broadcast to every lane. A tile (64 rows × 128 pairs, 32 KB) stays in L1 while
// it runs over every strip of the column block (192 KB, in L2). Rows are padded to a
// whole vector and the depth to an even count with zeros, so any m, n, k runs here (no Eigen remainder), and
// the padded rows are never stored. Every entry of C sums its pairs in one fixed order whatever the split of C into
// rows (at multiples of 16) or columns, so the threads of gemm() change no bit, as in float.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/nn/kernel_switch.hpp"
#include "cosil/nn/types.hpp"

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(COSIL_NO_BF16)
#define COSIL_BF16_KERNEL 1
#include <immintrin.h>
#endif

namespace cosil::nn {

namespace bf16 {

/// Whether this build and this CPU can run the bf16 products: a GCC build for x86-64 on a CPU with AVX-512F, BW and
/// BF16 (AMD Zen 4 and later, Intel Cooper Lake and Sapphire Rapids and later).
inline bool available() {
#ifdef COSIL_BF16_KERNEL
  static const bool yes = __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw") &&
                          __builtin_cpu_supports("avx512bf16");
  return yes;
#else
  return false;
#endif
}

/// x rounded to the nearest bfloat16 (ties to even), as a float; NaN stays NaN. The tests' reference for what the
/// kernel's conversion (VCVTNE2PS2BF16) does to a normal number.
inline float round_to_bf16(float x) {
  std::uint32_t u;
  std::memcpy(&u, &x, sizeof u);
  if ((u & 0x7F800000u) == 0x7F800000u && (u & 0x007FFFFFu) != 0) {
    u |= 0x00400000u;  // a quiet NaN
  } else {
    u += 0x7FFFu + ((u >> 16) & 1u);
  }
  u &= 0xFFFF0000u;
  float y;
  std::memcpy(&y, &u, sizeof y);
  return y;
}

/// Depth steps per block (128 pairs: a strip's 6 packed columns take 3 KB, in L1) and rows per block of op(A)
/// (256 rows × 128 pairs × 4 bytes = 128 KB, in L2).
inline constexpr Index depth_block = 256;
inline constexpr Index row_block = 256;
/// Columns of op(B) per column block: 64 strips of 6 (their packed pairs take 192 KB, in L2 beside a row block of
/// op(A)). Measured on Zen 5 (cosil-bench gemm --kernel bf16, one thread): a 128 × 5120 × 130 product ran at
/// 349 GFLOP/s with all 5,120 columns' strips packed at once (1.3 MB, read back from L3) and 394 at 256 columns.
inline constexpr Index column_block = 384;

/// n rounded up to a whole number of 16-row vectors.
inline Index padded_rows(Index n) { return (n + 15) / 16 * 16; }

/// 32-bit words `pack` writes for op(A) of m × k: the rows padded to whole vectors, the depth to whole pairs (every
/// depth block but the last is 256 steps, every row block but the last 256 rows).
inline Index packed_words(Index m, Index k) { return padded_rows(m) * ((k + 1) / 2); }

#ifdef COSIL_BF16_KERNEL
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512bf16")
namespace kernel {

/// Columns per tile (narrower strips take the last columns) and the largest tile's vectors of rows:
/// 4 × 6 accumulators + 4 vectors of op(A) + a broadcast = 29 of the 32 registers.
inline constexpr int columns = 6;
inline constexpr int row_vectors = 4;

/// Rows of the tile that starts i rows into a block of mp rows (mp a whole number of vectors): row_vectors vectors
/// while they fit, then 2, then 1.
inline Index tile_rows(Index mp, Index i) {
  constexpr Index full = 16 * row_vectors;
  const Index left = mp - i;
  return left >= full ? full : left >= 32 ? 32 : 16;
}

/// The mask of the first `count` of 16 lanes (count in [0, 16]).
inline __mmask16 first_lanes(Index count) {
  return count >= 16 ? __mmask16(0xFFFF) : count <= 0 ? __mmask16(0) : static_cast<__mmask16>((1u << count) - 1u);
}

/// 16 words, word r = (bf16(x[r]) in its low half, bf16(y[r]) in its high half).
inline __m512i interleave_pairs(__m512 x, __m512 y) {
  // cvtne2ps_pbh(y, x) holds x's 16 bf16 then y's 16; the permutation takes x[r], y[r] for r = 0..15
  const __m512i order = _mm512_set_epi16(31, 15, 30, 14, 29, 13, 28, 12, 27, 11, 26, 10, 25, 9, 24, 8, 23, 7, 22, 6,
                                                21, 5, 20, 4, 19, 3, 18, 2, 17, 1, 16, 0);
  return _mm512_permutexvar_epi16(order, reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(y, x)));
}

/// 16 words of consecutive pairs of p[0 .. count) (count ≤ 32; missing values are 0): word t = (p[2t], p[2t+1]).
inline __m512i consecutive_pairs(const float* p, Index count) {
  const __m512 lo = _mm512_maskz_loadu_ps(first_lanes(count), p);
  const __m512 hi = _mm512_maskz_loadu_ps(first_lanes(count - 16), p + 16);
  return reinterpret_cast<__m512i>(_mm512_cvtne2ps_pbh(hi, lo));
}

/// Rows [i0, i0 + mc) × depth [q0, q0 + kc) of op(A) = A (ta false) or Aᵀ (A with column stride lda) packed into
/// `out`: padded to mp = padded_rows(mc) rows and tp = ⌈kc / 2⌉ pairs; the tile at row i (height h = tile_rows)
/// starts at out + i·tp, its pair t at + t·h, one word per row.
inline void pack_block(const float* a, Index lda, bool ta, Index i0, Index q0, Index mc, Index kc, std::uint32_t* out) {
  const Index mp = padded_rows(mc), tp = (kc + 1) / 2;
  for (Index i = 0, h = 0; i < mp; i += h) {
    h = tile_rows(mp, i);
    std::uint32_t* tile = out + i * tp;
    if (!ta) {  // op(A)[r, q] = a[q·lda + r]: a column's rows are contiguous
      for (Index t = 0; t < tp; ++t) {
        const float* x = a + (q0 + 2 * t) * lda + i0 + i;
        const bool second = 2 * t + 1 < kc;
        for (Index v = 0; v < h; v += 16) {
          const __mmask16 rows = first_lanes(mc - i - v);
          const __m512 lo = _mm512_maskz_loadu_ps(rows, x + v);
          const __m512 hi = second ? _mm512_maskz_loadu_ps(rows, x + lda + v) : _mm512_setzero_ps();
          _mm512_storeu_si512(tile + t * h + v, interleave_pairs(lo, hi));
        }
      }
    } else {  // op(A)[r, q] = a[r·lda + q]: a row's depth steps are contiguous
      alignas(64) std::uint32_t words[16];
      for (Index r = 0; r < h; ++r) {
        const bool real = i + r < mc;
        const float* row = a + (i0 + i + r) * lda + q0;
        for (Index t0 = 0; t0 < tp; t0 += 16) {
          _mm512_store_si512(words, real ? consecutive_pairs(row + 2 * t0, kc - 2 * t0) : _mm512_setzero_si512());
          const Index count = std::min<Index>(16, tp - t0);
          for (Index t = 0; t < count; ++t) tile[(t0 + t) * h + r] = words[t];
        }
      }
    }
  }
}

/// Pairs per strip column in the strip buffer: a depth block's pairs (a whole number of vectors of 16 words).
inline constexpr Index strip_pairs = depth_block / 2;

/// NP columns of op(B) from its column j over depth [q0, q0 + kc), packed as one word per pair and column, in the
/// order its reads are cheapest: op(B)[q, j] = b[j·ldb + q] (tb false: a column's depth steps are contiguous) goes
/// column by column, word (t, c) at out[c·strip_pairs + t]; b[q·ldb + j] (tb true: a step's columns are contiguous)
/// goes step by step, word (t, c) at out[t·NP + c]. strip_strides says which (the tile reads both).
struct StripStrides {
  Index pair, column;
};
inline StripStrides strip_strides(bool tb, Index np) { return tb ? StripStrides{np, 1} : StripStrides{1, strip_pairs}; }
template <int NP>
void pack_strip(const float* b, Index ldb, bool tb, Index q0, Index kc, std::uint32_t* out) {
  const Index tp = (kc + 1) / 2;
  if (!tb) {
    for (int c = 0; c < NP; ++c) {
      const float* src = b + c * ldb + q0;
      for (Index t0 = 0; t0 < tp; t0 += 16) _mm512_storeu_si512(out + c * strip_pairs + t0, consecutive_pairs(src + 2 * t0, kc - 2 * t0));
    }
    return;
  }
  const __mmask16 cols = first_lanes(NP);
  for (Index t = 0; t < tp; ++t) {
    const float* row = b + (q0 + 2 * t) * ldb;
    const __m512 x = _mm512_maskz_loadu_ps(cols, row);
    const __m512 y = 2 * t + 1 < kc ? _mm512_maskz_loadu_ps(cols, row + ldb) : _mm512_setzero_ps();
    _mm512_mask_storeu_epi32(out + t * NP, cols, interleave_pairs(x, y));
  }
}

/// C[:, j] (+)= alpha·Σ_t pairs for MP vectors of rows × NP columns over tp pairs; `rows` of the tile's 16·MP rows
/// are real (the rest are padding, not stored). ap: the tile's packed op(A) (pair t at ap + t·16·MP), bp: the
/// strip, word (t, c) at bp[t·s.pair + c·s.column].
template <int MP, int NP>
void tile(const std::uint32_t* ap, const std::uint32_t* bp, StripStrides s, Index tp, float alpha, bool add, Index rows,
          float* c, Index ldc) {
  __m512 acc[MP][NP];
  for (int p = 0; p < MP; ++p)
    for (int j = 0; j < NP; ++j) acc[p][j] = _mm512_setzero_ps();
  for (Index t = 0; t < tp; ++t, ap += 16 * MP, bp += s.pair) {
    __m512bh av[MP];
    for (int p = 0; p < MP; ++p) av[p] = reinterpret_cast<__m512bh>(_mm512_loadu_si512(ap + 16 * p));
    for (int j = 0; j < NP; ++j) {
      const __m512bh bb = reinterpret_cast<__m512bh>(_mm512_set1_epi32(static_cast<int>(bp[j * s.column])));
      for (int p = 0; p < MP; ++p) acc[p][j] = _mm512_dpbf16_ps(acc[p][j], av[p], bb);
    }
  }
  const __m512 al = _mm512_set1_ps(alpha);
  for (int j = 0; j < NP; ++j)
    for (int p = 0; p < MP; ++p) {
      float* cj = c + j * ldc + 16 * p;
      const Index real = rows - 16 * p;
      if (real >= 16) {
        _mm512_storeu_ps(cj, _mm512_fmadd_ps(acc[p][j], al, add ? _mm512_loadu_ps(cj) : _mm512_setzero_ps()));
      } else if (real > 0) {
        const __mmask16 m = first_lanes(real);
        _mm512_mask_storeu_ps(cj, m, _mm512_fmadd_ps(acc[p][j], al, add ? _mm512_maskz_loadu_ps(m, cj) : _mm512_setzero_ps()));
      }
    }
}

/// One tile of h = 16, 32 or 64 rows (`rows` of them real) of a packed block against one packed strip of NP columns.
template <int NP>
void tile_of_height(Index h, const std::uint32_t* at, const std::uint32_t* bp, StripStrides s, Index tp, float alpha, bool add,
                    Index rows, float* c, Index ldc) {
  if (h == 64) tile<4, NP>(at, bp, s, tp, alpha, add, rows, c, ldc);
  else if (h == 32) tile<2, NP>(at, bp, s, tp, alpha, add, rows, c, ldc);
  else tile<1, NP>(at, bp, s, tp, alpha, add, rows, c, ldc);
}

/// A strip's width as a type (the third argument for_each_strip passes to f).
template <int W>
using Width = std::integral_constant<int, W>;

/// The strips over columns [j0, j1) of n in order — 6 columns while they fit in n, then 4, 2, 1 — as f(s, j, W):
/// the block's strip s starts at column j and is W::value wide (a compile-time width, for the templates above).
/// j0 is a multiple of 6 (a column block's start), so a block's strips are those of the whole n.
template <class F>
void for_each_strip(Index j0, Index j1, Index n, F&& f) {
  for (Index j = j0, s = 0; j < j1; ++s) {
    const Index left = n - j;
    if (left >= columns) f(s, j, Width<columns>{}), j += columns;
    else if (left >= 4) f(s, j, Width<4>{}), j += 4;
    else if (left >= 2) f(s, j, Width<2>{}), j += 2;
    else f(s, j, Width<1>{}), j += 1;
  }
}

inline void pack(const float* a, Index lda, bool ta, Index m, Index k, std::uint32_t* out) {
  const Index mp_all = padded_rows(m);
  for (Index q0 = 0; q0 < k; q0 += depth_block) {
    const Index kc = std::min(depth_block, k - q0), tp = (kc + 1) / 2;
    for (Index i0 = 0; i0 < m; i0 += row_block)
      pack_block(a, lda, ta, i0, q0, std::min(row_block, m - i0), kc, out + (q0 / 2) * mp_all + i0 * tp);
  }
}

inline void multiply(bool accumulate, bool ta, bool tb, Index m, Index n, Index k, float alpha, const float* a, Index lda,
                     const std::uint32_t* prepacked, const float* b, Index ldb, float* c, Index ldc) {
  // grow-only: op(A)'s whole depth block (every row block, in pack's layout; unless prepacked), and the strips of
  // one column block of op(B) (strip s of the block at s·strip_words)
  static thread_local std::vector<std::uint32_t, CacheAligned<std::uint32_t>> block, strips;
  constexpr Index strip_words = strip_pairs * columns;
  const Index mp_all = padded_rows(m);
  const Index nc = std::min(n, column_block);
  const auto strip_count = static_cast<std::size_t>(nc / columns + 3);
  if (strips.size() < strip_count * strip_words) strips.resize(strip_count * strip_words);
  if (prepacked == nullptr && block.size() < static_cast<std::size_t>(mp_all * (depth_block / 2)))
    block.resize(static_cast<std::size_t>(mp_all * (depth_block / 2)));
  for (Index q0 = 0; q0 < k; q0 += depth_block) {
    const Index kc = std::min(depth_block, k - q0), tp = (kc + 1) / 2;
    const bool add = accumulate || q0 > 0;
    const std::uint32_t* ablocks = prepacked != nullptr ? prepacked + (q0 / 2) * mp_all : block.data();
    if (prepacked == nullptr)
      for (Index i0 = 0; i0 < m; i0 += row_block) pack_block(a, lda, ta, i0, q0, std::min(row_block, m - i0), kc, block.data() + i0 * tp);
    // column block by column block (its strips, nc·512 bytes at most, stay in L2 while every tile of op(A) runs
    // over them); the order of the pairs summed into each entry of C is the same whatever the blocks
    for (Index j0 = 0; j0 < n; j0 += column_block) {
      const Index j1 = std::min(n, j0 + column_block);
      for_each_strip(j0, j1, n, [&]<class W>(Index s, Index j, W) {
        pack_strip<W::value>(tb ? b + j : b + j * ldb, ldb, tb, q0, kc, strips.data() + s * strip_words);
      });
      for (Index i0 = 0; i0 < m; i0 += row_block) {
        const Index mc = std::min(row_block, m - i0), mp = padded_rows(mc);
        const std::uint32_t* ablock = ablocks + i0 * tp;
        // tile by tile (a tile's 64 rows × 128 pairs, 32 KB, stay in L1), each over every strip of the block
        for (Index i = 0, h = 0; i < mp; i += h) {
          h = tile_rows(mp, i);
          const std::uint32_t* at = ablock + i * tp;
          for_each_strip(j0, j1, n, [&]<class W>(Index s, Index j, W) {
            tile_of_height<W::value>(h, at, strips.data() + s * strip_words, strip_strides(tb, W::value), tp, alpha, add, mc - i,
                                     c + j * ldc + i0 + i, ldc);
          });
        }
      }
    }
  }
}

}  // namespace kernel
#pragma GCC pop_options
#endif

/// C (m × n) = alpha·op(A)·op(B) + beta·C with the operands rounded to bf16, beta 1 (`accumulate`) or 0 (C only
/// written); op(A) = A or Aᵀ (ta; column stride lda) or, when `prepacked` is not null, op(A) as `pack` wrote it;
/// op(B) = B or Bᵀ (tb), read in place. Needs available().
inline void multiply(bool accumulate, bool ta, bool tb, Index m, Index n, Index k, float alpha, const float* a, Index lda,
                     const std::uint32_t* prepacked, const float* b, Index ldb, float* c, Index ldc) {
  if (m == 0 || n == 0) return;
  if (k == 0) {
    if (!accumulate)
      for (Index j = 0; j < n; ++j) std::fill_n(c + j * ldc, m, 0.0f);
    return;
  }
#ifdef COSIL_BF16_KERNEL
  kernel::multiply(accumulate, ta, tb, m, n, k, alpha, a, lda, prepacked, b, ldb, c, ldc);
#else
  (void)ta, (void)tb, (void)alpha, (void)a, (void)lda, (void)prepacked, (void)b, (void)ldb, (void)c, (void)ldc;
  throw Error("bf16 products: this build has no bf16 kernel (GCC on x86-64 only)");
#endif
}

/// op(A) (m × k) packed into `out` (packed_words(m, k) words) for multiply's `prepacked` operand. Needs available().
inline void pack(const float* a, Index lda, bool ta, Index m, Index k, std::uint32_t* out) {
#ifdef COSIL_BF16_KERNEL
  kernel::pack(a, lda, ta, m, k, out);
#else
  (void)a, (void)lda, (void)ta, (void)m, (void)k, (void)out;
  throw Error("bf16 products: this build has no bf16 kernel (GCC on x86-64 only)");
#endif
}

}  // namespace bf16

/// Process setting (like set_num_threads): whether float products round their operands to bf16 (true) or run in
/// float (false, the default). Turning it on where bf16::available() is false is refused. Set it before packing
/// weights (a PackedLhs keeps the precision it was packed in).
struct Bf16ProductsTag {
  static constexpr bool initially = false;
};
inline void set_bf16_products(bool on) {
  if (on && !bf16::available())
    throw Error("bf16 products: this CPU has no AVX512-BF16 (or this build is not GCC on x86-64); the products stay in fp32");
  KernelSwitch<Bf16ProductsTag>::set(on);
}
inline bool bf16_products() { return KernelSwitch<Bf16ProductsTag>::get(); }

/// Products of fewer rows than one vector stay in float while the bf16 products are on. Why: the kernel converts and
/// packs all of op(B) (k × n) for any m, and each packed column then serves only m rows — 2m flops per converted
/// value, 2 for a head's m = 1 (a critic's Q head over 5,120 replayed steps packs 256 × 5,120 values for 2.6 MFLOP).
/// Those products are bound by the conversion, not by the multiply-adds, so VDPBF16PS gains nothing there and float
/// costs nothing more; they keep float's precision. Measured on the bf16 updates, 0.97–1.06×: no speed-up the VM
/// resolves (docs/performance.md, "bf16: the heads stay in float", session 22). Decided on the whole product, before
/// the threads split it, so that a split never moves rows between the kernels.
inline constexpr Index bf16_min_rows = 16;
template <class S>
bool in_bf16_products(Index m) {
  if constexpr (std::is_same_v<S, float>) return bf16_products() && m >= bf16_min_rows;
  else return false;
}

}  // namespace cosil::nn
