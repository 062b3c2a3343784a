// cosil-bench peak: the machine's float FMA throughput, measured (not looked up), so that the engine's
// GFLOP/s can be quoted as a fraction of what the cores can do with the instructions this build emits.
// Each thread runs independent chains of fused multiply-adds on the widest vectors the compiler targets
// (GCC vector extensions: 16 floats with AVX-512, 8 with AVX2, 4 with SSE).
#include <cstdio>
#include <thread>
#include <vector>

#include "bench_common.hpp"

namespace cosil::bench {

namespace {
#if defined(__AVX512F__)
constexpr int lanes = 16;
#elif defined(__AVX__)
constexpr int lanes = 8;
#else
constexpr int lanes = 4;
#endif
typedef float vec __attribute__((vector_size(lanes * sizeof(float))));

float fma_chains(long iterations) {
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
}  // namespace

int peak_main(int argc, char** argv) {
  const Options opt(argc, argv, 2, {{"threads", "1"}, {"iterations", "200000000"}});
  if (opt.help()) {
    std::printf("cosil-bench peak: measured float FMA throughput (GFLOP/s)\n%s", opt.usage().c_str());
    return 0;
  }
  const int threads = opt.integer("threads", 1, 256);
  const long iterations = opt.integer("iterations", 1000, 2000000000) / 16;
  std::vector<double> results;
  for (int repeat = 0; repeat < 3; ++repeat) {
    std::vector<std::thread> pool;
    std::vector<float> sink(static_cast<std::size_t>(threads));
    const double t0 = now_seconds();
    for (int t = 0; t < threads; ++t) pool.emplace_back([&, t] { sink[static_cast<std::size_t>(t)] = fma_chains(iterations); });
    for (auto& th : pool) th.join();
    const double wall = now_seconds() - t0;
    results.push_back(2.0 * 16 * lanes * static_cast<double>(iterations) * threads / wall / 1e9);
    if (sink[0] == 12345.0f) std::printf("#");
  }
  JsonLine j;
  j.field("bench", "peak").field("threads", threads).field("vector_lanes", lanes)
      .field("fma_gflops_per_s", median(results)).field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace cosil::bench
