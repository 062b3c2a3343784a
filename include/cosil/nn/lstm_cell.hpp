// cosil/nn/lstm_cell.hpp — the LSTM cell's element-wise work (the gates' σ and tanh, c, tanh c, h and their
// derivatives), fused into one pass per column and compiled for every instruction set of cosil/nn/simd.hpp.
//
// Why: written as Eigen expressions, one time step's cell is seven passes over its columns, and Eigen's σ and tanh
// run on the build's vectors — SSE2 in a plain Release build, where they made the vector domains' update 1.3–1.4×
// slower than under -march=native (docs/performance.md). The tiles (cosil/nn/lstm_cell_tiles.hpp) evaluate eˣ, σ
// and tanh themselves (a Taylor polynomial after range reduction; accuracy tested against double in
// tests/nn/test_lstm_cell.cpp) on the CPU's widest vectors, and read and write each value once.
//
// float only, and only for a hidden width that is a whole number of vectors (128: yes); otherwise, in double (the
// finite-difference tests) and under set_eigen_lstm_cell(true), the layer keeps its Eigen expressions.
#pragma once

#include "cosil/nn/kernel_switch.hpp"
#include "cosil/nn/simd.hpp"
#include "cosil/nn/types.hpp"

namespace cosil::nn {

/// Process setting (like set_eigen_products): whether the LSTM runs its cell as Eigen expressions instead of the
/// fused kernel (false, the default). Tests compare the two; `cosil-bench update --cell eigen|fused` times them.
struct EigenLstmCellTag {
  static constexpr bool initially = false;
};
inline void set_eigen_lstm_cell(bool on) { KernelSwitch<EigenLstmCellTag>::set(on); }
inline bool eigen_lstm_cell() { return KernelSwitch<EigenLstmCellTag>::get(); }

/// The element-wise functions of the cell kernels (LstmCellKernels::map).
enum class CellFunction { exp, logistic, tanh };

}  // namespace cosil::nn

#define COSIL_SIMD_TILES "cosil/nn/lstm_cell_tiles.hpp"
#include "cosil/nn/simd_tiles.hpp"

namespace cosil::nn::lstm_cell {

/// Calls f(K{}) with the cell kernels of `isa` (K: simd::portable::LstmCellKernels, or the avx2 or avx512 one).
template <class F>
decltype(auto) with_kernels(simd::Isa isa, F&& f) {
#ifdef COSIL_ISA_DISPATCH
  if (isa == simd::Isa::avx512) return f(simd::avx512::LstmCellKernels{});
  if (isa == simd::Isa::avx2) return f(simd::avx2::LstmCellKernels{});
#endif
  (void)isa;
  return f(simd::portable::LstmCellKernels{});
}

/// The vector size of `isa` for floats.
inline Index vector_size(simd::Isa isa) {
#ifdef COSIL_ISA_DISPATCH
  if (isa == simd::Isa::avx512) return simd::avx512::Vec<float>::size;
  if (isa == simd::Isa::avx2) return simd::avx2::Vec<float>::size;
#endif
  (void)isa;
  return simd::portable::Vec<float>::size;
}

/// Whether the fused cell runs for scalar S and hidden width H: float, H a whole number of vectors of the CPU's
/// set, and not switched off (set_eigen_lstm_cell).
template <class S>
bool fused(Index H) {
  if constexpr (!std::is_same_v<S, float>) {
    (void)H;
    return false;
  } else {
    return !eigen_lstm_cell() && H % vector_size(simd::selected_isa<float>()) == 0;
  }
}

/// y = fn(x) over n floats on `isa`'s kernels, n a multiple of vector_size(isa).
inline void map(simd::Isa isa, CellFunction fn, Index n, const float* x, float* y) {
  with_kernels(isa, [&]<class K>(K) { K::template map<float>(fn, n, x, y); });
}

/// The forward step of nb columns (LstmCellKernels::forward per column): g (4H × nb, column stride ldg) from
/// pre-activations (plus `bias`, 4H, unless null) to gates; c_prev (null at t = 0), c, tc (null: not kept) and h
/// (H × nb, column stride ld).
inline void forward(simd::Isa isa, Index H, Index nb, float* g, Index ldg, const float* bias, const float* c_prev, float* c,
                    float* tc, float* h, Index ld) {
  with_kernels(isa, [&]<class K>(K) {
    for (Index j = 0; j < nb; ++j)
      K::template forward<float>(H, g + j * ldg, bias, c_prev != nullptr ? c_prev + j * ld : nullptr, c + j * ld,
                                 tc != nullptr ? tc + j * ld : nullptr, h + j * ld);
  });
}

/// The backward step of nb columns (LstmCellKernels::backward per column): gates g and d (4H × nb, column stride
/// ldg); tc, c_prev (null at t = 0), dh_carry and dc_carry (H × nb, column stride ld); dH (column stride ld_dh).
inline void backward(simd::Isa isa, Index H, Index nb, const float* g, float* d, Index ldg, const float* tc, const float* c_prev,
                     const float* dh_carry, float* dc_carry, Index ld, const float* dH, Index ld_dh) {
  with_kernels(isa, [&]<class K>(K) {
    for (Index j = 0; j < nb; ++j)
      K::template backward<float>(H, g + j * ldg, tc + j * ld, c_prev != nullptr ? c_prev + j * ld : nullptr, dH + j * ld_dh,
                                  dh_carry + j * ld, dc_carry + j * ld, d + j * ldg);
  });
}

}  // namespace cosil::nn::lstm_cell
