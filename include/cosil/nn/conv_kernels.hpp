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
// Written with Eigen's packet primitives (ploadu, pset1, pmadd, pstoreu), so one source serves SSE, AVX, AVX-512
// and NEON; tile sizes follow the register count Eigen reports. Conv2d falls back to the packed path where a
// shape does not fit (out_channels not a multiple of the packet size; for dX, run_length not one), and where
// Eigen does not vectorise at all.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <atomic>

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

template <class S>
using Packet = typename Eigen::internal::packet_traits<S>::type;
template <class S>
inline constexpr int packet_size = Eigen::internal::unpacket_traits<Packet<S>>::size;
/// Vector registers of the target (Eigen's figure): 32 on AVX-512 and NEON/AArch64, 16 on AVX and x86-64 SSE.
inline constexpr int vector_registers = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
/// The widest channel tile, in packets: 4 where there are 32 registers (4 × 6 accumulators + 4 weights + a
/// broadcast = 29), else 2 (2 × 6 + 2 + 1 = 15).
inline constexpr int max_tile_packets = vector_registers >= 32 ? 4 : 2;

/// Columns per forward tile for a channel tile of `ocp` packets (accumulators ≤ 24 or 12; at most 12 columns,
/// whose input pointers must also stay in general-purpose registers).
constexpr int forward_columns(int ocp) { return std::min(12, (vector_registers >= 32 ? 24 : 12) / ocp); }
/// Consecutive patch rows per dW tile for a channel tile of `ocp` packets (16 or 8 accumulators).
constexpr int gradient_rows(int ocp) { return (vector_registers >= 32 ? 16 : 8) / ocp; }
/// Columns per dX tile (QP ≤ max_tile_packets packets of patch rows).
inline constexpr int input_gradient_columns = 6;

/// The channel tile (packets) for `channels` output channels: the widest of 4, 2, 1 that divides them; 0 when
/// the channels are not a whole number of packets or Eigen does not vectorise (the packed path is used).
template <class S>
int channel_tile(Index channels) {
  constexpr int ps = packet_size<S>;
  if (ps == 1 || channels % ps != 0) return 0;
  const Index packets = channels / ps;
  for (int t = max_tile_packets; t > 1; t /= 2)
    if (packets % t == 0) return t;
  return 1;
}

/// y_j = [ReLU](b + Σ_q W'[:, q]·x_j[(q / L)·row_stride + q % L]) for j < valid, OCP packets of channels.
/// w: W' at the tile's first channel (column stride `oc`); x: NP column pointers (entries ≥ valid repeat a valid
/// one); y: NP output pointers at the tile's first channel.
template <class S, int OCP, int NP>
inline void forward_tile(const S* w, const S* bias, Index oc, Index kernel, Index L, Index row_stride, const S* const* x,
                         int valid, S* const* y, bool relu) {
  using P = Packet<S>;
  constexpr int ps = packet_size<S>;
  P acc[OCP][NP];
  for (int p = 0; p < OCP; ++p) {
    const P b = Eigen::internal::ploadu<P>(bias + p * ps);
    for (int j = 0; j < NP; ++j) acc[p][j] = b;
  }
  const S* xs[NP];
  for (int j = 0; j < NP; ++j) xs[j] = x[j];
  const S* wq = w;
  for (Index i = 0; i < kernel; ++i) {
    for (Index r = 0; r < L; ++r, wq += oc) {
      P wv[OCP];
      for (int p = 0; p < OCP; ++p) wv[p] = Eigen::internal::ploadu<P>(wq + p * ps);
      for (int j = 0; j < NP; ++j) {
        const P xb = Eigen::internal::pset1<P>(xs[j][r]);
        for (int p = 0; p < OCP; ++p) acc[p][j] = Eigen::internal::pmadd(wv[p], xb, acc[p][j]);
      }
    }
    for (int j = 0; j < NP; ++j) xs[j] += row_stride;
  }
  const P zero = Eigen::internal::pset1<P>(S(0));
  for (int j = 0; j < NP; ++j) {
    if (j >= valid) break;
    for (int p = 0; p < OCP; ++p) Eigen::internal::pstoreu(y[j] + p * ps, relu ? Eigen::internal::pmax(acc[p][j], zero) : acc[p][j]);
  }
}

/// dw[:, jq] += Σ_c dy[:, c]·x[c][jq] for jq < NQ (NQ consecutive patch rows of one run, x[c] already at the
/// tile's first row), c < cols; OCP packets of channels. dy: the block's output gradient at the tile's first
/// channel (column stride `oc`); dw: dW' at (tile's first channel, first row) (column stride `oc`).
template <class S, int OCP, int NQ>
inline void weight_gradient_tile(const S* dy, Index oc, const S* const* x, Index offset, Index cols, S* dw) {
  using P = Packet<S>;
  constexpr int ps = packet_size<S>;
  P acc[OCP][NQ];
  for (int q = 0; q < NQ; ++q)
    for (int p = 0; p < OCP; ++p) acc[p][q] = Eigen::internal::ploadu<P>(dw + q * oc + p * ps);
  for (Index c = 0; c < cols; ++c, dy += oc) {
    P d[OCP];
    for (int p = 0; p < OCP; ++p) d[p] = Eigen::internal::ploadu<P>(dy + p * ps);
    const S* xc = x[c] + offset;
    for (int q = 0; q < NQ; ++q) {
      const P xb = Eigen::internal::pset1<P>(xc[q]);
      for (int p = 0; p < OCP; ++p) acc[p][q] = Eigen::internal::pmadd(d[p], xb, acc[p][q]);
    }
  }
  for (int q = 0; q < NQ; ++q)
    for (int p = 0; p < OCP; ++p) Eigen::internal::pstoreu(dw + q * oc + p * ps, acc[p][q]);
}

/// dx_j[0 … QP·ps) += Σ_o wt[o·ckk + …]·dy_j[o] for j < valid: QP packets of consecutive patch rows (of one run)
/// × NP columns. wt: W'ᵀ (ckk × oc, column-major) at the tile's first row; dy: NP column pointers into dY
/// (entries ≥ valid repeat a valid one); dx: NP pointers to where the rows' input gradients lie.
template <class S, int QP, int NP>
inline void input_gradient_tile(const S* wt, Index ckk, Index oc, const S* const* dy, int valid, S* const* dx) {
  using P = Packet<S>;
  constexpr int ps = packet_size<S>;
  P acc[QP][NP];
  for (int p = 0; p < QP; ++p)
    for (int j = 0; j < NP; ++j) acc[p][j] = Eigen::internal::pset1<P>(S(0));
  const S* ds[NP];
  for (int j = 0; j < NP; ++j) ds[j] = dy[j];
  for (Index o = 0; o < oc; ++o, wt += ckk) {
    P wv[QP];
    for (int p = 0; p < QP; ++p) wv[p] = Eigen::internal::ploadu<P>(wt + p * ps);
    for (int j = 0; j < NP; ++j) {
      const P b = Eigen::internal::pset1<P>(ds[j][o]);
      for (int p = 0; p < QP; ++p) acc[p][j] = Eigen::internal::pmadd(wv[p], b, acc[p][j]);
    }
  }
  // Neighbouring patches overlap where stride < kernel: the columns are added one after the other.
  for (int j = 0; j < NP; ++j) {
    if (j >= valid) break;
    for (int p = 0; p < QP; ++p) {
      S* d = dx[j] + p * ps;
      Eigen::internal::pstoreu(d, Eigen::internal::padd(Eigen::internal::ploadu<P>(d), acc[p][j]));
    }
  }
}

}  // namespace cosil::nn::conv_kernels
