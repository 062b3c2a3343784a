// cosil-bench-libs: the update's matrix products on cosil's kernels (float and bf16) against libxsmm's JIT kernels
// (Debian libxsmm-dev 1.17) and oneDNN's matmul (Debian libdnnl-dev 2.6), side by side in one process, one thread —
// issue #15's "measure, then adopt what wins or write your own". Built only where both libraries are installed
// (scripts/setup-debian.sh --bench); docs/performance.md ("cosil's kernels against libxsmm and oneDNN") holds the
// figures. Each library's result is checked against cosil's float product (a wrong layout would show there), so a
// number is only printed for a product that computes the right thing.
//
// Conventions: cosil's matrices are column-major; C (m × n) = op(A) op(B). oneDNN's matmul is row-major, so it
// computes Cᵀ = op(B)ᵀ op(A)ᵀ: src = op(B)ᵀ (n × k), weights = op(A)ᵀ (k × m), dst = Cᵀ (n × m), each a plain
// row-major view of the column-major array ("ab"), or its transpose ("ba") where op() transposes. Its bf16 runs get
// operands converted before the clock starts (the best case for it); cosil's bf16 kernel converts inside the product.
#include <dnnl.hpp>
#include <libxsmm.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <random>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "cosil/nn/gemm.hpp"

namespace {

using cosil::nn::Index;

/// Median seconds of `iters` calls after 3 warm-up calls.
double median_seconds(const std::function<void()>& f, int iters) {
  for (int i = 0; i < 3; ++i) f();
  std::vector<double> t;
  for (int i = 0; i < iters; ++i) {
    const double t0 = cosil::bench::now_seconds();
    f();
    t.push_back(cosil::bench::now_seconds() - t0);
  }
  return cosil::bench::median(t);
}

struct Shape {
  Index m, n, k;
  bool ta, tb;
  const char* name;
};

/// max |x − y| / (max |y| + 1): the libraries' sums differ from cosil's in order only (float) or in the operands'
/// rounding (bf16), far below a wrong layout's O(1).
double relative_difference(const std::vector<float>& x, const std::vector<float>& y) {
  double d = 0, s = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    d = std::max(d, static_cast<double>(std::abs(x[i] - y[i])));
    s = std::max(s, static_cast<double>(std::abs(y[i])));
  }
  return d / (s + 1);
}

std::uint16_t to_bf16(float x) {
  const float r = cosil::nn::bf16::round_to_bf16(x);
  std::uint32_t u;
  std::memcpy(&u, &r, sizeof u);
  return static_cast<std::uint16_t>(u >> 16);
}

}  // namespace

int main(int argc, char** argv) {
  int iters = 20;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--iters") == 0 && i + 1 < argc) {
      iters = std::atoi(argv[++i]);
    } else {
      std::printf("usage: cosil-bench-libs [--iters N]   (one thread: run it under taskset -c 0 and OMP_NUM_THREADS=1)\n");
      return std::strcmp(argv[i], "--help") == 0 ? 0 : 2;
    }
  }
  if (iters < 1) iters = 1;
  libxsmm_init();
  dnnl::engine engine(dnnl::engine::kind::cpu, 0);
  dnnl::stream stream(engine);
  const bool bf16 = cosil::nn::bf16::available();
  const cosil::nn::simd::Isa isa = cosil::nn::simd::selected_isa<float>();
  std::mt19937 gen(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  // the shapes of a Car-Flag update (LSTM of 128 units, B = 32 sequences of 160 steps: 5,120 columns)
  const Shape shapes[] = {{512, 32, 128, false, false, "recurrent step"},
                          {512, 5120, 128, false, false, "input projection"},
                          {512, 128, 5120, false, true, "weight gradient (B transposed)"},
                          {128, 5120, 512, true, false, "input gradient (A transposed)"}};
  for (const Shape& s : shapes) {
    std::vector<float> A(static_cast<std::size_t>(s.m * s.k)), B(static_cast<std::size_t>(s.k * s.n));
    for (float& x : A) x = u(gen);
    for (float& x : B) x = u(gen);
    const Index lda = s.ta ? s.k : s.m, ldb = s.tb ? s.n : s.k, ldc = s.m;
    const double flops = 2.0 * static_cast<double>(s.m * s.n * s.k);
    std::vector<float> reference(static_cast<std::size_t>(s.m * s.n)), C(reference.size());
    auto report = [&](const char* kernel, const char* precision, double seconds, const std::string& note) {
      const double diff = relative_difference(C, reference);
      const bool sound = diff < (std::strcmp(precision, "bf16") == 0 ? 0.05 : 1e-4);
      std::printf("{\"bench\": \"gemm-libs\", \"shape\": \"%ldx%ldx%ld%s%s\", \"product\": \"%s\", \"kernel\": \"%s\", "
                  "\"precision\": \"%s\", \"gflops_per_s\": %.1f, \"relative_difference\": %.2g, \"note\": \"%s\"}\n",
                  static_cast<long>(s.m), static_cast<long>(s.n), static_cast<long>(s.k), s.ta ? "ta" : "", s.tb ? "tb" : "", s.name,
                  kernel, precision, sound ? flops / seconds / 1e9 : 0.0, diff, sound ? note.c_str() : "WRONG RESULT: not timed");
    };
    // cosil's float kernel, as gemm() runs it (the reference of the others); the recurrent step also with its
    // weight packed once (PackedLhs, as the LSTM runs it)
    auto cosil_f32 = [&] {
      cosil::nn::gemm_kernels::multiply<float>(isa, false, s.ta, s.tb, s.m, s.n, s.k, 1.0f, A.data(), lda, nullptr, B.data(), ldb,
                                               reference.data(), ldc);
    };
    cosil_f32();
    C = reference;
    report("cosil", "fp32", median_seconds(cosil_f32, iters), cosil::nn::simd::isa_name(isa));
    using Map = Eigen::Map<const cosil::nn::Matrix<float>>;
    const Map Am(A.data(), s.ta ? s.k : s.m, s.ta ? s.m : s.k), Bm(B.data(), s.tb ? s.n : s.k, s.tb ? s.k : s.n);
    Eigen::Map<cosil::nn::Matrix<float>> Cm(C.data(), s.m, s.n);
    if (!s.tb && s.n <= 32) {
      cosil::nn::PackedLhs<float> packed;
      packed.pack(Am, s.ta);
      report("cosil (weight packed once)", "fp32", median_seconds([&] { packed.multiply(1.0f, Bm, 0.0f, Cm); }, iters), "PackedLhs");
    }
    if (bf16) {
      auto cosil_bf16 = [&] {
        cosil::nn::bf16::multiply(false, s.ta, s.tb, s.m, s.n, s.k, 1.0f, A.data(), lda, nullptr, B.data(), ldb, C.data(), ldc);
      };
      report("cosil", "bf16", median_seconds(cosil_bf16, iters), "operands converted inside the product");
      if (!s.tb && s.n <= 32) {
        cosil::nn::set_bf16_products(true);
        cosil::nn::PackedLhs<float> packed;
        packed.pack(Am, s.ta);
        report("cosil (weight packed once)", "bf16", median_seconds([&] { packed.multiply(1.0f, Bm, 0.0f, Cm); }, iters), "PackedLhs");
        cosil::nn::set_bf16_products(false);
      }
    }
    // libxsmm: a JIT kernel for exactly this shape (null where it makes none)
    {
      const libxsmm_blasint M = s.m, N = s.n, K = s.k, LDA = lda, LDB = ldb, LDC = ldc;
      const float alpha = 1, beta = 0;
      const int flags = (s.ta ? LIBXSMM_GEMM_FLAG_TRANS_A : 0) | (s.tb ? LIBXSMM_GEMM_FLAG_TRANS_B : 0) | LIBXSMM_GEMM_FLAG_BETA_0;
      if (const libxsmm_smmfunction f = libxsmm_smmdispatch(M, N, K, &LDA, &LDB, &LDC, &alpha, &beta, &flags, nullptr)) {
        f(A.data(), B.data(), C.data());
        report("libxsmm", "fp32", median_seconds([&] { f(A.data(), B.data(), C.data()); }, iters), "JIT kernel for the shape");
      } else {
        std::printf("{\"bench\": \"gemm-libs\", \"product\": \"%s\", \"kernel\": \"libxsmm\", \"precision\": \"fp32\", \"note\": "
                    "\"no JIT kernel for this shape (libxsmm_smmdispatch returned null)\"}\n", s.name);
      }
    }
    // oneDNN's matmul (row-major view, see the top), float and, where the CPU has it, bf16 operands
    using tag = dnnl::memory::format_tag;
    using dt = dnnl::memory::data_type;
    std::vector<std::uint16_t> A16(A.size()), B16(B.size());
    std::transform(A.begin(), A.end(), A16.begin(), to_bf16);
    std::transform(B.begin(), B.end(), B16.begin(), to_bf16);
    for (const dt type : {dt::f32, dt::bf16}) {
      if (type == dt::bf16 && !bf16) continue;
      const dnnl::memory::desc src({s.n, s.k}, type, s.tb ? tag::ba : tag::ab), weights({s.k, s.m}, type, s.ta ? tag::ba : tag::ab),
          dst({s.n, s.m}, dt::f32, tag::ab);
      const dnnl::matmul::primitive_desc pd(dnnl::matmul::desc(src, weights, dst), engine);
      void* b = type == dt::f32 ? static_cast<void*>(B.data()) : static_cast<void*>(B16.data());
      void* a = type == dt::f32 ? static_cast<void*>(A.data()) : static_cast<void*>(A16.data());
      dnnl::memory ms(src, engine, b), mw(weights, engine, a), md(dst, engine, C.data());
      const dnnl::matmul mm(pd);
      auto run = [&] {
        mm.execute(stream, {{DNNL_ARG_SRC, ms}, {DNNL_ARG_WEIGHTS, mw}, {DNNL_ARG_DST, md}});
        stream.wait();
      };
      run();
      report("onednn", type == dt::f32 ? "fp32" : "bf16", median_seconds(run, iters),
             std::string(pd.impl_info_str()) + (type == dt::bf16 ? ", operands converted before timing" : ""));
    }
  }
  return 0;
}
