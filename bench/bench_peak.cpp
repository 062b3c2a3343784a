// cosil-bench peak: the machine's float FMA throughput, measured (not looked up), so that the engine's
// GFLOP/s can be quoted as a fraction of what the cores can do with the instructions its kernels run.
// Each thread runs independent chains of fused multiply-adds on the vectors of the instruction set the engine's
// kernels chose (cosil/nn/simd.hpp: AVX-512 or AVX2 + FMA at run time in a plain x86-64 build, else the build's
// own vectors — GCC vector extensions: 16 floats with AVX-512, 8 with AVX, 4 with SSE), so that a plain Release
// build's percentages are of the AVX-512 peak its kernels run at, not of SSE2's. Where the CPU has AVX512-BF16,
// also the bf16 kernel's VDPBF16PS throughput (bf16_dot_gflops_per_s: 2 multiply-adds per float lane). With two or
// more threads, also what one hand-off of the engine's pool costs (handoff_us: nn::ThreadPool::run of empty tasks,
// its round trip between cores) — the price of every split, which depends on where the VM placed its vCPUs
// (the same cache or not); cosil-bench update counts the hand-offs per update.
#include <atomic>
#include <cstdio>
#include <thread>
#include <vector>

#include "bench_common.hpp"
#include "cosil/nn/gemm_bf16.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/nn/simd.hpp"

namespace cosil::bench {

namespace {
#if defined(__AVX512F__)
constexpr int build_lanes = 16;
#elif defined(__AVX__)
constexpr int build_lanes = 8;
#else
constexpr int build_lanes = 4;
#endif

typedef float vec4 __attribute__((vector_size(16)));
typedef float vec8 __attribute__((vector_size(32)));
typedef float vec16 __attribute__((vector_size(64)));

/// Inlined into each instruction set's function below, so that its vectors are compiled for that set.
template <class vec, int lanes>
[[gnu::always_inline]] inline float fma_chains(long iterations) {
  constexpr int chains = 16;  // enough independent chains to cover the FMA latency on two pipes
  vec acc[chains];
  for (int c = 0; c < chains; ++c)
    for (int l = 0; l < lanes; ++l) acc[c][l] = 1.0f + 1e-3f * static_cast<float>(c + l);
  vec a, b;
  for (int l = 0; l < lanes; ++l) {
    a[l] = 0.999999f;
    b[l] = 1e-7f;
  }
  for (long i = 0; i < iterations; ++i) {
#pragma GCC unroll 16
    for (int c = 0; c < chains; ++c) acc[c] = acc[c] * a + b;
  }
  float s = 0;
  for (int c = 0; c < chains; ++c)
    for (int l = 0; l < lanes; ++l) s += acc[c][l];
  return s;
}

float build_chains(long iterations) {
  if constexpr (build_lanes == 16) return fma_chains<vec16, 16>(iterations);
  else if constexpr (build_lanes == 8) return fma_chains<vec8, 8>(iterations);
  else return fma_chains<vec4, 4>(iterations);
}
#ifdef COSIL_ISA_DISPATCH
__attribute__((target("avx2,fma"))) float avx2_chains(long iterations) { return fma_chains<vec8, 8>(iterations); }
__attribute__((target("avx512f"))) float avx512_chains(long iterations) { return fma_chains<vec16, 16>(iterations); }
#endif
#ifdef COSIL_BF16_KERNEL
/// The bf16 kernel's instruction (cosil/nn/gemm_bf16.hpp): 16 chains of VDPBF16PS, 2 multiply-adds per float lane.
__attribute__((target("avx512f,avx512bf16"))) float bf16_chains(long iterations) {
  constexpr int chains = 16;
  __m512 acc[chains];
  for (int c = 0; c < chains; ++c) acc[c] = _mm512_set1_ps(1.0f + 1e-3f * static_cast<float>(c));
  const __m512bh a = _mm512_cvtne2ps_pbh(_mm512_set1_ps(1e-3f), _mm512_set1_ps(2e-3f));
  const __m512bh b = _mm512_cvtne2ps_pbh(_mm512_set1_ps(1e-4f), _mm512_set1_ps(3e-4f));
  for (long i = 0; i < iterations; ++i) {
#pragma GCC unroll 16
    for (int c = 0; c < chains; ++c) acc[c] = _mm512_dpbf16_ps(acc[c], a, b);
  }
  float s = 0;  // summed through memory: GCC 12's _mm512_reduce_add_ps warns of its own undefined vector
  alignas(64) float lanes[16];
  for (int c = 0; c < chains; ++c) {
    _mm512_store_ps(lanes, acc[c]);
    for (const float x : lanes) s += x;
  }
  return s;
}
#endif

/// Median over 3 repeats of `threads` threads each running chains(iterations): GFLOP/s at `flops_per_step` per
/// chain and iteration.
double measure(float (*chains)(long), long iterations, int threads, double flops_per_step) {
  std::vector<double> results;
  for (int repeat = 0; repeat < 3; ++repeat) {
    std::vector<std::thread> pool;
    std::vector<float> sink(static_cast<std::size_t>(threads));
    const double t0 = now_seconds();
    for (int t = 0; t < threads; ++t) pool.emplace_back([&, t] { sink[static_cast<std::size_t>(t)] = chains(iterations); });
    for (auto& th : pool) th.join();
    const double wall = now_seconds() - t0;
    results.push_back(flops_per_step * 16 * static_cast<double>(iterations) * threads / wall / 1e9);
    if (sink[0] == 12345.0f) std::printf("#");
  }
  return median(results);
}
/// Median over 5 repeats of the microseconds one nn::ThreadPool::run of `threads` empty tasks takes (the caller's
/// hand-off to the workers and its wait for their answers), 20,000 runs per repeat after 2,000 to wake the workers.
double handoff_us(int threads) {
  nn::ThreadPool pool(threads);
  std::atomic<int> sink{0};
  auto task = [&](int k) { sink.fetch_add(k, std::memory_order_relaxed); };
  for (int i = 0; i < 2000; ++i) pool.run(threads, task);
  std::vector<double> results;
  for (int repeat = 0; repeat < 5; ++repeat) {
    constexpr int runs = 20000;
    const double t0 = now_seconds();
    for (int i = 0; i < runs; ++i) pool.run(threads, task);
    results.push_back(1e6 * (now_seconds() - t0) / runs);
  }
  return median(results);
}
}  // namespace

int peak_main(int argc, char** argv) {
  const Options opt(argc, argv, 2, {{"threads", "1"}, {"iterations", "200000000"}});
  if (opt.help()) {
    std::printf("cosil-bench peak: measured float FMA throughput (GFLOP/s), and VDPBF16PS's where the CPU has AVX512-BF16\n%s",
                opt.usage().c_str());
    return 0;
  }
  const int threads = opt.integer("threads", 1, 256);
  const long iterations = opt.integer("iterations", 1000, 2000000000) / 16;
  const nn::simd::Isa isa = nn::simd::selected_isa<float>();
  float (*chains)(long) = build_chains;
  int lanes = build_lanes;
#ifdef COSIL_ISA_DISPATCH
  if (isa == nn::simd::Isa::avx512) chains = avx512_chains, lanes = 16;
  if (isa == nn::simd::Isa::avx2) chains = avx2_chains, lanes = 8;
#endif
  const double fma = measure(chains, iterations, threads, 2.0 * lanes);
  JsonLine j;
  j.field("bench", "peak").field("threads", threads).field("isa", nn::simd::isa_name(isa)).field("vector_lanes", lanes)
      .field("fma_gflops_per_s", fma);
#ifdef COSIL_BF16_KERNEL
  if (nn::bf16::available()) j.field("bf16_dot_gflops_per_s", measure(bf16_chains, iterations, threads, 2.0 * 2 * 16));
#endif
  if (threads >= 2) j.field("handoff_us", handoff_us(threads));
  j.field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace cosil::bench
