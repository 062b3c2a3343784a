// cosil/nn/simd.hpp — the vector instruction sets the engine's own micro-kernels are compiled for, and the
// run-time choice between them.
//
// The engine's micro-kernels (the implicit-GEMM convolutions, cosil/nn/conv_kernels.hpp, and the float matrix
// product, cosil/nn/gemm_kernels.hpp) are written once over a small vector interface, `Vec<S>`: load, broadcast,
// FMA, max, add, store. This header defines it in one namespace per instruction set:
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
  static Type load(const S* p) { return Eigen::internal::ploadu<Type>(p); }
  static Type broadcast(S x) { return Eigen::internal::pset1<Type>(x); }
  static Type fma(Type a, Type b, Type c) { return Eigen::internal::pmadd(a, b, c); }
  static Type max(Type a, Type b) { return Eigen::internal::pmax(a, b); }
  static Type add(Type a, Type b) { return Eigen::internal::padd(a, b); }
  static void store(S* p, Type v) { Eigen::internal::pstoreu(p, v); }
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
  static constexpr int size = 8;
  static constexpr int registers = 16;
  static Type load(const float* p) { return _mm256_loadu_ps(p); }
  static Type broadcast(float x) { return _mm256_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm256_fmadd_ps(a, b, c); }
  static Type max(Type a, Type b) { return _mm256_max_ps(a, b); }
  static Type add(Type a, Type b) { return _mm256_add_ps(a, b); }
  static void store(float* p, Type v) { _mm256_storeu_ps(p, v); }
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
  static constexpr int size = 16;
  static constexpr int registers = 32;
  static Type load(const float* p) { return _mm512_loadu_ps(p); }
  static Type broadcast(float x) { return _mm512_set1_ps(x); }
  static Type fma(Type a, Type b, Type c) { return _mm512_fmadd_ps(a, b, c); }
  static Type max(Type a, Type b) { return _mm512_max_ps(a, b); }
  static Type add(Type a, Type b) { return _mm512_add_ps(a, b); }
  static void store(float* p, Type v) { _mm512_storeu_ps(p, v); }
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
