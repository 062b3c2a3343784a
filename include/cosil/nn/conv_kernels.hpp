// cosil/nn/conv_kernels.hpp — implicit-GEMM micro-kernels for Conv2d (docs/performance.md, "implicit GEMM").
//
// A convolution is the product Y = W'·P of the permuted weight W' (out_channels × C·k·k, patch order (i, j, c))
// and the patch matrix P (C·k·k × positions). Conv2d used to write P block by block into Eigen's packed format
// and call Eigen's kernel; the packing cost about a quarter of a Block-Picking update. These kernels read the
// patches where they are, in the HWC input: with the channel fastest, patch row q = (i, r) of output column c is
// input value x_c[i·row_stride + r], where x_c is the column's first input value (run_start), i the kernel row
// and r < run_length = k·C an offset inside that row's run of consecutive values. Nothing is packed:
//
//   forward   the vector dimension is the output channel. W'[:, q] is contiguous (W' is column-major), so a tile
//             of OCP packets of channels × NP columns keeps OCP·NP accumulators in registers, and each step q
//             loads OCP weight packets and broadcasts NP input values (one FMA per accumulator). The bias is the
//             accumulators' start and the ReLU is applied at the store: Y is written once, in its HWC layout.
//   dW        dW'[:, q] += Σ_c dY[:, c]·P[q, c]: the same vector dimension; a tile of NQ consecutive q of one run
//             × OCP packets of channels stays in registers over a block of columns, each column loading OCP
//             packets of dY and broadcasting NQ consecutive input values.
//   dX        dP[q, c] = Σ_o W'[o, q]·dY[o, c], vectorised along q inside a run (a packet of consecutive q is a
//             packet of consecutive input positions): QP packets × NP columns of accumulators over the output
//             channels, then added into dX where the patch lies (col2im fused into the product's store).
//
// The tiles are written once (cosil/nn/conv_tiles.hpp) over a small vector interface, and compiled for Eigen's
// packets (the build's own instruction set: SSE2, AVX, AVX-512 or NEON, per its flags) and, in GCC builds for
// x86-64 whose flags do not enable AVX-512, also for AVX2 + FMA and for AVX-512 inside regions compiled for those
// targets. The best set the CPU has is chosen at run time (`selected_isa`), so a plain Release build — a
// downstream project's, or CI's — gets the wide kernels too. The float path is dispatched; double (the
// finite-difference tests) runs on Eigen's packets. Conv2d falls back to the packed path where a shape does not
// fit (out_channels not a whole number of vectors; for dX, run_length not one) and where nothing vectorises.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// Process setting (like set_num_threads): whether Conv2d runs its products on the implicit-GEMM kernels below
/// where a layer's shape allows (true, the default) or on Eigen's kernel with packed patches everywhere. The
/// two compute the same sums in different orders; tests compare them and benchmarks time them side by side.
inline std::atomic<bool>& implicit_convolutions_setting() {
  static std::atomic<bool> on{true};
  return on;
}
inline void set_implicit_convolutions(bool on) { implicit_convolutions_setting().store(on, std::memory_order_relaxed); }
inline bool implicit_convolutions() { return implicit_convolutions_setting().load(std::memory_order_relaxed); }

}  // namespace cosil::nn

namespace cosil::nn::conv_kernels {

/// The instruction sets the tiles are compiled for.
enum class Isa { portable, avx2, avx512 };
inline const char* isa_name(Isa isa) { return isa == Isa::avx512 ? "avx512" : isa == Isa::avx2 ? "avx2" : "portable"; }

/// Tile shapes for vectors of `Size` scalars and `Registers` vector registers.
template <int Size, int Registers>
struct Shape {
  static constexpr int vector_size = Size;
  /// The widest channel tile, in vectors: 4 with 32 registers (4 × 6 accumulators + 4 weights + a broadcast =
  /// 29), else 2 (2 × 6 + 2 + 1 = 15).
  static constexpr int max_tile = Registers >= 32 ? 4 : 2;
  /// Columns per forward tile for a channel tile of `ocp` vectors (≤ 24 or 12 accumulators; at most 12 columns,
  /// whose input pointers must also stay in general-purpose registers).
  static constexpr int forward_columns(int ocp) { return std::min(12, (Registers >= 32 ? 24 : 12) / ocp); }
  /// Consecutive patch rows per dW tile for a channel tile of `ocp` vectors (16 or 8 accumulators).
  static constexpr int gradient_rows(int ocp) { return (Registers >= 32 ? 16 : 8) / ocp; }
  /// Columns per dX tile (of up to max_tile vectors of patch rows).
  static constexpr int input_gradient_columns = 6;
  /// The channel tile (vectors) for `channels` output channels: the widest of 4, 2, 1 that divides them; 0 when
  /// the channels are not a whole number of vectors or there are no vectors (the packed path is used).
  static int channel_tile(Index channels) {
    if (Size == 1 || channels % Size != 0) return 0;
    const Index vectors = channels / Size;
    for (int t = max_tile; t > 1; t /= 2)
      if (vectors % t == 0) return t;
    return 1;
  }
};

namespace portable {
/// Eigen's packets: the instruction set of the build's flags.
template <class S>
struct Vec {
  using Type = typename Eigen::internal::packet_traits<S>::type;
  static constexpr int size = Eigen::internal::unpacket_traits<Type>::size;
  static Type load(const S* p) { return Eigen::internal::ploadu<Type>(p); }
  static Type broadcast(S x) { return Eigen::internal::pset1<Type>(x); }
  static Type fma(Type a, Type b, Type c) { return Eigen::internal::pmadd(a, b, c); }
  static Type max(Type a, Type b) { return Eigen::internal::pmax(a, b); }
  static Type add(Type a, Type b) { return Eigen::internal::padd(a, b); }
  static void store(S* p, Type v) { Eigen::internal::pstoreu(p, v); }
};
#include "cosil/nn/conv_tiles.hpp"
}  // namespace portable

/// The portable kernel set, for scalar S (float or double).
struct Portable {
  static constexpr Isa isa = Isa::portable;
  template <class S>
  static constexpr bool supports = true;
  template <class S>
  using ShapeFor = Shape<portable::Vec<S>::size, EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS>;
  template <class S, int OCP, int NP, class... A>
  static void forward_tile(A... a) { portable::forward_tile<S, OCP, NP>(a...); }
  template <class S, int OCP, int NQ, class... A>
  static void weight_gradient_tile(A... a) { portable::weight_gradient_tile<S, OCP, NQ>(a...); }
  template <class S, int QP, int NP, class... A>
  static void input_gradient_tile(A... a) { portable::input_gradient_tile<S, QP, NP>(a...); }
};

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX512F__) && !defined(COSIL_NO_ISA_DISPATCH)
#define COSIL_CONV_ISA_DISPATCH 1
#include <immintrin.h>

namespace avx2 {
#pragma GCC push_options
#pragma GCC target("avx2,fma")
template <class S>
struct Vec;
template <>
struct Vec<float> {
  using Type = __m256;
  static constexpr int size = 8;
  static Type load(const float* p) { return _mm256_loadu_ps(p); }
  static Type broadcast(float x) { return _mm256_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm256_fmadd_ps(a, b, c); }
  static Type max(Type a, Type b) { return _mm256_max_ps(a, b); }
  static Type add(Type a, Type b) { return _mm256_add_ps(a, b); }
  static void store(float* p, Type v) { _mm256_storeu_ps(p, v); }
};
#include "cosil/nn/conv_tiles.hpp"
#pragma GCC pop_options
}  // namespace avx2

namespace avx512 {
#pragma GCC push_options
#pragma GCC target("avx512f")
template <class S>
struct Vec;
template <>
struct Vec<float> {
  using Type = __m512;
  static constexpr int size = 16;
  static Type load(const float* p) { return _mm512_loadu_ps(p); }
  static Type broadcast(float x) { return _mm512_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm512_fmadd_ps(a, b, c); }
  static Type max(Type a, Type b) { return _mm512_max_ps(a, b); }
  static Type add(Type a, Type b) { return _mm512_add_ps(a, b); }
  static void store(float* p, Type v) { _mm512_storeu_ps(p, v); }
};
#include "cosil/nn/conv_tiles.hpp"
#pragma GCC pop_options
}  // namespace avx512

/// The AVX2 + FMA and AVX-512 kernel sets (float only), called from code compiled for the build's flags.
struct Avx2 {
  static constexpr Isa isa = Isa::avx2;
  template <class S>
  static constexpr bool supports = std::is_same_v<S, float>;
  template <class S>
  using ShapeFor = Shape<8, 16>;
  template <class S, int OCP, int NP, class... A>
  static void forward_tile(A... a) { avx2::forward_tile<S, OCP, NP>(a...); }
  template <class S, int OCP, int NQ, class... A>
  static void weight_gradient_tile(A... a) { avx2::weight_gradient_tile<S, OCP, NQ>(a...); }
  template <class S, int QP, int NP, class... A>
  static void input_gradient_tile(A... a) { avx2::input_gradient_tile<S, QP, NP>(a...); }
};
struct Avx512 {
  static constexpr Isa isa = Isa::avx512;
  template <class S>
  static constexpr bool supports = std::is_same_v<S, float>;
  template <class S>
  using ShapeFor = Shape<16, 32>;
  template <class S, int OCP, int NP, class... A>
  static void forward_tile(A... a) { avx512::forward_tile<S, OCP, NP>(a...); }
  template <class S, int OCP, int NQ, class... A>
  static void weight_gradient_tile(A... a) { avx512::weight_gradient_tile<S, OCP, NQ>(a...); }
  template <class S, int QP, int NP, class... A>
  static void input_gradient_tile(A... a) { avx512::input_gradient_tile<S, QP, NP>(a...); }
};
#endif

/// The widest kernel set this CPU runs for scalar S: on a dispatching build, AVX-512 or AVX2 + FMA when the CPU
/// has them and they are wider than the build's own vectors; otherwise the portable set. `COSIL_CONV_ISA` in the
/// environment (portable, avx2 or avx512) lowers the choice, for benchmarks and tests; a set the CPU lacks is
/// never chosen.
template <class S>
Isa selected_isa() {
#ifdef COSIL_CONV_ISA_DISPATCH
  if constexpr (std::is_same_v<S, float>) {
    static const Isa chosen = [] {
      const char* cap = std::getenv("COSIL_CONV_ISA");
      const bool allow512 = cap == nullptr || std::strcmp(cap, "avx512") == 0;
      const bool allow2 = allow512 || std::strcmp(cap, "avx2") == 0;
      constexpr int own = portable::Vec<float>::size;
      if (allow512 && own < 16 && __builtin_cpu_supports("avx512f")) return Isa::avx512;
      if (allow2 && own < 8 && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return Isa::avx2;
      return Isa::portable;
    }();
    return chosen;
  }
#endif
  return Isa::portable;
}

/// Calls f(K{}) with the kernel set of `isa` (K: Portable, Avx2 or Avx512).
template <class F>
decltype(auto) with_kernels(Isa isa, F&& f) {
#ifdef COSIL_CONV_ISA_DISPATCH
  if (isa == Isa::avx512) return f(Avx512{});
  if (isa == Isa::avx2) return f(Avx2{});
#endif
  (void)isa;
  return f(Portable{});
}

}  // namespace cosil::nn::conv_kernels
