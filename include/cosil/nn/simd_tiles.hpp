// cosil/nn/simd_tiles.hpp — compiles a tiles file once per instruction set of cosil/nn/simd.hpp.
//
// Included several times on purpose (no include guard), by the kernel headers only:
//
//   #define COSIL_SIMD_TILES "cosil/nn/gemm_tiles.hpp"
//   #include "cosil/nn/simd_tiles.hpp"
//
// The tiles file is included inside namespace simd::portable and, on a dispatching build (COSIL_ISA_DISPATCH),
// inside simd::avx2 and simd::avx512 in a `#pragma GCC target` region of that set, so its code — written over
// `Vec` — is compiled for each set's vectors and the kernel header picks one at run time (simd::selected_isa).
#ifndef COSIL_SIMD_TILES
#error "define COSIL_SIMD_TILES as the tiles file to compile before including cosil/nn/simd_tiles.hpp"
#endif

namespace cosil::nn::simd {
namespace portable {
#include COSIL_SIMD_TILES
}  // namespace portable
#ifdef COSIL_ISA_DISPATCH
namespace avx2 {
#pragma GCC push_options
#pragma GCC target("avx2,fma")
#include COSIL_SIMD_TILES
#pragma GCC pop_options
}  // namespace avx2
namespace avx512 {
#pragma GCC push_options
#pragma GCC target("avx512f")
#include COSIL_SIMD_TILES
#pragma GCC pop_options
}  // namespace avx512
#endif
}  // namespace cosil::nn::simd

#undef COSIL_SIMD_TILES
