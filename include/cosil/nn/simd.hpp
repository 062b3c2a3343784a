// cosil/nn/simd.hpp — the vector instruction sets the engine's own micro-kernels are compiled for, and the
// run-time choice between them.
//
// The engine's micro-kernels (the implicit-GEMM convolutions, cosil/nn/conv_kernels.hpp, the float matrix product,
// cosil/nn/gemm_kernels.hpp, and the LSTM cell, cosil/nn/lstm_cell.hpp) are written once over a small vector
// interface, `Vec<S>`: load, store, broadcast, the arithmetic (add, sub, mul, div, FMA, min, max, abs), a clamp that
// keeps NaN, comparison masks and selection, rounding and scaling by powers of two (for exp). This header defines
// it in one namespace per instruction set:
//
//   simd::portable   Eigen's packets: the instruction set of the build's own flags (SSE2 in a plain x86-64
//                    Release build; AVX2 or AVX-512 under -march=native; NEON on ARM), for float and double.
//   simd::avx2       AVX2 + FMA, 8 floats, 16 registers      } only in GCC builds for x86-64 whose flags do not
//   simd::avx512     AVX-512F, 16 floats, 32 registers       } enable AVX-512 (COSIL_ISA_DISPATCH), float only
//
// The last two are compiled inside `#pragma GCC target` regions, so a plain Release build — a downstream
// project's, or CI's — carries them without its flags allowing them, and `selected_isa` picks the widest one the
// CPU has at run time (`__builtin_cpu_supports`). A kernel header compiles its tiles file (no include guard) inside
// each namespace, in a region of the same target, through cosil/nn/simd_tiles.hpp. Define COSIL_NO_ISA_DISPATCH to
// compile the portable set only.
#pragma once

#include <Eigen/Core>
#include <cstdlib>
#include <cstring>
#include <type_traits>

#include "cosil/nn/types.hpp"

namespace cosil::nn::simd {

/// The instruction sets the kernels are compiled for.
enum class Isa { portable, avx2, avx512 };
inline const char* isa_name(Isa isa) { return isa == Isa::avx512 ? "avx512" : isa == Isa::avx2 ? "avx2" : "portable"; }

namespace portable {
inline constexpr Isa isa = Isa::portable;
template <class S>
inline constexpr bool supports = true;  // float and double
/// Eigen's packets: the instruction set of the build's flags.
template <class S>
struct Vec {
  using Type = typename Eigen::internal::packet_traits<S>::type;
  static constexpr int size = Eigen::internal::unpacket_traits<Type>::size;
  static constexpr int registers = EIGEN_ARCH_DEFAULT_NUMBER_OF_REGISTERS;
  using Mask = Type;  // Eigen's comparisons give all-ones / all-zeros lanes
  static Type load(const S* p) { return Eigen::internal::ploadu<Type>(p); }
  static Type broadcast(S x) { return Eigen::internal::pset1<Type>(x); }
  static Type fma(Type a, Type b, Type c) { return Eigen::internal::pmadd(a, b, c); }
  static Type max(Type a, Type b) { return Eigen::internal::pmax(a, b); }
  static Type add(Type a, Type b) { return Eigen::internal::padd(a, b); }
  static void store(S* p, Type v) { Eigen::internal::pstoreu(p, v); }
  static Type sub(Type a, Type b) { return Eigen::internal::psub(a, b); }
  static Type mul(Type a, Type b) { return Eigen::internal::pmul(a, b); }
  static Type div(Type a, Type b) { return Eigen::internal::pdiv(a, b); }
  static Type min(Type a, Type b) { return Eigen::internal::pmin(a, b); }
  static Type abs(Type a) { return Eigen::internal::pabs(a); }
  /// max(lo, min(x, hi)), NaN where x is NaN.
  static Type clamp(Type x, Type lo, Type hi) {
    return Eigen::internal::pmin<Eigen::PropagateNaN>(Eigen::internal::pmax<Eigen::PropagateNaN>(x, lo), hi);
  }
  static Mask less(Type a, Type b) { return Eigen::internal::pcmp_lt(a, b); }
  /// m ? a : b, lane by lane.
  static Type select(Mask m, Type a, Type b) { return Eigen::internal::pselect(m, a, b); }
  /// x rounded to the nearest integer (ties to even).
  static Type round(Type x) { return Eigen::internal::print(x); }
  /// p·2ⁿ for integral n in the exponent's range.
  static Type ldexp(Type p, Type n) { return Eigen::internal::pldexp(p, n); }
};
}  // namespace portable

}  // namespace cosil::nn::simd

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX512F__) && !defined(COSIL_NO_ISA_DISPATCH)
#define COSIL_ISA_DISPATCH 1
#include <immintrin.h>

namespace cosil::nn::simd {

namespace avx2 {
inline constexpr Isa isa = Isa::avx2;
template <class S>
inline constexpr bool supports = std::is_same_v<S, float>;
#pragma GCC push_options
#pragma GCC target("avx2,fma")
template <class S>
struct Vec;
template <>
struct Vec<float> {
  using Type = __m256;
  using Mask = __m256;
  static constexpr int size = 8;
  static constexpr int registers = 16;
  static Type load(const float* p) { return _mm256_loadu_ps(p); }
  static Type broadcast(float x) { return _mm256_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm256_fmadd_ps(a, b, c); }
  static Type max(Type a, Type b) { return _mm256_max_ps(a, b); }
  static Type add(Type a, Type b) { return _mm256_add_ps(a, b); }
  static void store(float* p, Type v) { _mm256_storeu_ps(p, v); }
  static Type sub(Type a, Type b) { return _mm256_sub_ps(a, b); }
  static Type mul(Type a, Type b) { return _mm256_mul_ps(a, b); }
  static Type div(Type a, Type b) { return _mm256_div_ps(a, b); }
  static Type min(Type a, Type b) { return _mm256_min_ps(a, b); }
  static Type abs(Type a) { return _mm256_andnot_ps(_mm256_set1_ps(-0.0f), a); }
  // maxps / minps return their second operand where either is NaN: x second, then the max second
  static Type clamp(Type x, Type lo, Type hi) { return _mm256_min_ps(hi, _mm256_max_ps(lo, x)); }
  static Mask less(Type a, Type b) { return _mm256_cmp_ps(a, b, _CMP_LT_OQ); }
  static Type select(Mask m, Type a, Type b) { return _mm256_blendv_ps(b, a, m); }
  static Type round(Type x) { return _mm256_round_ps(x, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  static Type ldexp(Type p, Type n) {  // n added to p's exponent field
    return _mm256_castsi256_ps(_mm256_add_epi32(_mm256_castps_si256(p), _mm256_slli_epi32(_mm256_cvtps_epi32(n), 23)));
  }
};
#pragma GCC pop_options
}  // namespace avx2

namespace avx512 {
inline constexpr Isa isa = Isa::avx512;
template <class S>
inline constexpr bool supports = std::is_same_v<S, float>;
#pragma GCC push_options
#pragma GCC target("avx512f")
template <class S>
struct Vec;
template <>
struct Vec<float> {
  using Type = __m512;
  using Mask = __mmask16;
  static constexpr int size = 16;
  static constexpr int registers = 32;
  static Type load(const float* p) { return _mm512_loadu_ps(p); }
  static Type broadcast(float x) { return _mm512_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm512_fmadd_ps(a, b, c); }
  // The masked forms with a full mask and a defined pass-through: GCC 12's unmasked max, min, roundscale and scalef
  // pass _mm512_undefined_ps() through, which -Wmaybe-uninitialized reports once they are inlined.
  static constexpr __mmask16 all = 0xFFFF;
  static Type max(Type a, Type b) { return _mm512_mask_max_ps(a, all, a, b); }
  static Type add(Type a, Type b) { return _mm512_add_ps(a, b); }
  static void store(float* p, Type v) { _mm512_storeu_ps(p, v); }
  static Type sub(Type a, Type b) { return _mm512_sub_ps(a, b); }
  static Type mul(Type a, Type b) { return _mm512_mul_ps(a, b); }
  static Type div(Type a, Type b) { return _mm512_div_ps(a, b); }
  static Type min(Type a, Type b) { return _mm512_mask_min_ps(a, all, a, b); }
  static Type abs(Type a) { return _mm512_abs_ps(a); }
  // vmaxps / vminps return their second operand where either is NaN: x second, then the max second
  static Type clamp(Type x, Type lo, Type hi) { return min(hi, max(lo, x)); }
  static Mask less(Type a, Type b) { return _mm512_cmp_ps_mask(a, b, _CMP_LT_OQ); }
  static Type select(Mask m, Type a, Type b) { return _mm512_mask_blend_ps(m, b, a); }
  static Type round(Type x) { return _mm512_mask_roundscale_ps(x, all, x, _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC); }
  static Type ldexp(Type p, Type n) { return _mm512_mask_scalef_ps(p, all, p, n); }
};
#pragma GCC pop_options
}  // namespace avx512

}  // namespace cosil::nn::simd
#endif

namespace cosil::nn::simd {

/// The widest instruction set this CPU runs the kernels in for scalar S: on a dispatching build, AVX-512 or
/// AVX2 + FMA when the CPU has them and they are wider than the build's own vectors; otherwise the portable set.
/// `COSIL_ISA` in the environment (portable, avx2 or avx512) lowers the choice, for benchmarks and tests; a set
/// the CPU lacks is never chosen. Decided once per process.
template <class S>
Isa selected_isa() {
#ifdef COSIL_ISA_DISPATCH
  if constexpr (std::is_same_v<S, float>) {
    static const Isa chosen = [] {
      const char* cap = std::getenv("COSIL_ISA");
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

/// Whether the instruction set `isa` can run here for scalar S (tests loop over the sets the CPU has).
template <class S>
bool runnable(Isa isa) {
  if (isa == Isa::portable) return true;
#ifdef COSIL_ISA_DISPATCH
  if constexpr (std::is_same_v<S, float>) {
    if (isa == Isa::avx512) return __builtin_cpu_supports("avx512f");
    return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  }
#endif
  return false;
}

}  // namespace cosil::nn::simd
