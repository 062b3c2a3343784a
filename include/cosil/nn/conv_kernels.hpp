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
// The tiles are written once (cosil/nn/conv_tiles.hpp) over the vector interface of cosil/nn/simd.hpp and
// compiled for each of its instruction sets: Eigen's packets (the build's own flags) and, in GCC builds for x86-64
// whose flags do not enable AVX-512, AVX2 + FMA and AVX-512 too. The best set the CPU has is chosen at run time
// (`simd::selected_isa`), so a plain Release build — a downstream project's, or CI's — gets the wide kernels too. The float path is dispatched; double (the
// finite-difference tests) runs on Eigen's packets. Conv2d falls back to the packed path where a shape does not
// fit (out_channels not a whole number of vectors; for dX, run_length not one) and where nothing vectorises.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <type_traits>

#include "cosil/nn/kernel_switch.hpp"
#include "cosil/nn/simd.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// Process setting (like set_num_threads): whether Conv2d runs its products on the implicit-GEMM kernels below
/// where a layer's shape allows (true, the default) or on Eigen's kernel with packed patches everywhere. The
/// two compute the same sums in different orders; tests compare them and benchmarks time them side by side.
struct ImplicitConvolutionsTag {
  static constexpr bool initially = true;
};
inline void set_implicit_convolutions(bool on) { KernelSwitch<ImplicitConvolutionsTag>::set(on); }
inline bool implicit_convolutions() { return KernelSwitch<ImplicitConvolutionsTag>::get(); }

}  // namespace cosil::nn

namespace cosil::nn::conv_kernels {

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

}  // namespace cosil::nn::conv_kernels

#define COSIL_SIMD_TILES "cosil/nn/conv_tiles.hpp"
#include "cosil/nn/simd_tiles.hpp"

namespace cosil::nn::conv_kernels {

/// Calls f(K{}) with the convolution kernels of `isa` (K: simd::portable::ConvKernels, or the avx2 or avx512 one).
template <class F>
decltype(auto) with_kernels(simd::Isa isa, F&& f) {
#ifdef COSIL_ISA_DISPATCH
  if (isa == simd::Isa::avx512) return f(simd::avx512::ConvKernels{});
  if (isa == simd::Isa::avx2) return f(simd::avx2::ConvKernels{});
#endif
  (void)isa;
  return f(simd::portable::ConvKernels{});
}

}  // namespace cosil::nn::conv_kernels
