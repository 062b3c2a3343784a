// cosil-bench gemm: the update's matrix products alone, on Eigen's kernel and on cosil's (cosil/nn/gemm_kernels.hpp)
// side by side, one thread, one JSON line per shape and kernel. The default shapes are those of a Car-Flag update
// (LSTM of 128 units, B = 32 sequences of 160 steps: 5,120 columns):
//   512×32×128   the recurrent step W_hh·h_{t−1} (and W_hhᵀ·δ in the backward pass)
//   512×5120×128 an input projection W_ih·X over all steps (the heads' layers have the same shape class)
//   512×128×5120 a weight gradient dG·Xᵀ (op(B) transposed)
//   128×5120×512 an input gradient W_ihᵀ·dG (op(A) transposed)
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "bench_common.hpp"
#include "cosil/nn/gemm.hpp"

namespace cosil::bench {

namespace {
struct ProductShape {
  nn::Index m, n, k;
  bool ta, tb;
  std::string name;
};

nn::Matrix<float> random_matrix(nn::Index rows, nn::Index cols, std::mt19937& gen) {
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  nn::Matrix<float> x(rows, cols);
  for (nn::Index i = 0; i < x.size(); ++i) x.data()[i] = u(gen);
  return x;
}
}  // namespace

int gemm_main(int argc, char** argv) {
  const Options opt(argc, argv, 2, {{"kernel", "both"}, {"shape", "car-flag"}, {"iters", "20"}});
  // --kernel all adds the bf16 kernel (cosil/nn/gemm_bf16.hpp) where the CPU has AVX512-BF16
  if (opt.help()) {
    std::printf(
        "cosil-bench gemm: one thread's matrix products on Eigen's kernel and on cosil's\n"
        "  --kernel eigen|cosil|both|bf16|all   (cosil: on the CPU's widest set, simd::selected_isa; COSIL_ISA lowers it;\n"
        "                               bf16: operands rounded to bfloat16, fp32 sums, AVX512-BF16 only; all: the three)\n"
        "  --shape car-flag | MxNxK[t..] (t after a size: that operand transposed, e.g. 128x5120x512ta)\n%s",
        opt.usage().c_str());
    return 0;
  }
  const std::string kernel = opt.choice("kernel", {"eigen", "cosil", "both", "bf16", "all"});
  if ((kernel == "bf16" || kernel == "all") && !nn::bf16::available())
    throw Error("--kernel = " + kernel + ": this CPU has no AVX512-BF16 (or this build is not GCC on x86-64)");
  const int iters = opt.integer("iters", 1, 100000);
  std::vector<ProductShape> shapes;
  if (opt.str("shape") == "car-flag") {
    shapes = {{512, 32, 128, false, false, "recurrent step"},
              {512, 5120, 128, false, false, "input projection"},
              {512, 128, 5120, false, true, "weight gradient (B transposed)"},
              {128, 5120, 512, true, false, "input gradient (A transposed)"}};
  } else {
    const std::string text = opt.str("shape");
    ProductShape s{0, 0, 0, false, false, text};
    long m = 0, n = 0, k = 0;
    int used = 0;
    const bool sizes = std::sscanf(text.c_str(), "%ldx%ldx%ld%n", &m, &n, &k, &used) == 3;
    const std::string rest = sizes ? text.substr(static_cast<std::size_t>(used)) : "";
    if (!sizes || m <= 0 || n <= 0 || k <= 0 || (rest != "" && rest != "ta" && rest != "tb" && rest != "tatb"))
      throw Error("--shape = " + text + ": must be car-flag or MxNxK, optionally followed by ta, tb or tatb");
    s.m = m;
    s.n = n;
    s.k = k;
    s.ta = rest.find("ta") != std::string::npos;
    s.tb = rest.find("tb") != std::string::npos;
    shapes.push_back(s);
  }
  const nn::simd::Isa isa = nn::simd::selected_isa<float>();
  std::vector<std::string> kernels;
  if (kernel == "eigen" || kernel == "both" || kernel == "all") kernels.push_back("eigen");
  if (kernel == "cosil" || kernel == "both" || kernel == "all") kernels.push_back("cosil");
  if (kernel == "bf16" || kernel == "all") kernels.push_back("bf16");
  std::mt19937 gen(1);
  for (const ProductShape& s : shapes) {
    const nn::Matrix<float> A = s.ta ? random_matrix(s.k, s.m, gen) : random_matrix(s.m, s.k, gen);
    const nn::Matrix<float> B = s.tb ? random_matrix(s.n, s.k, gen) : random_matrix(s.k, s.n, gen);
    nn::Matrix<float> C = nn::Matrix<float>::Zero(s.m, s.n);
    // cosil's kernel takes whole vectors of rows; the rest go to Eigen's, as gemm() does
    const nn::Index whole = s.m - s.m % nn::gemm_kernels::vector_size<float>(isa);
    for (const std::string& k : kernels) {
      auto product = [&] {
        if (k == "bf16") {
          nn::bf16::multiply(true, s.ta, s.tb, s.m, s.n, s.k, 1.0f, A.data(), A.rows(), nullptr, B.data(), B.rows(), C.data(), C.rows());
          return;
        }
        if (k == "eigen") {
          nn::detail::eigen_gemm(s.ta, s.tb, s.m, s.n, s.k, 1.0f, A.data(), A.rows(), B.data(), B.rows(), C.data(), C.rows());
          return;
        }
        nn::gemm_kernels::multiply<float>(isa, true, s.ta, s.tb, whole, s.n, s.k, 1.0f, A.data(), A.rows(), nullptr, B.data(), B.rows(), C.data(),
                                          C.rows());
        if (whole < s.m)
          nn::detail::eigen_gemm(s.ta, s.tb, s.m - whole, s.n, s.k, 1.0f, s.ta ? A.data() + whole * A.rows() : A.data() + whole,
                                 A.rows(), B.data(), B.rows(), C.data() + whole, C.rows());
      };
      for (int w = 0; w < 3; ++w) product();
      std::vector<double> times;
      for (int i = 0; i < iters; ++i) {
        const double t0 = now_seconds();
        product();
        times.push_back(now_seconds() - t0);
      }
      const double t = median(times);
      JsonLine j;
      j.field("bench", "gemm").field("shape", std::to_string(s.m) + "x" + std::to_string(s.n) + "x" + std::to_string(s.k) + (s.ta ? "ta" : "") + (s.tb ? "tb" : ""))
          .field("product", s.name).field("kernel", k)
          .field("isa", k == "eigen" ? "build flags" : k == "bf16" ? "avx512-bf16" : nn::simd::isa_name(isa))
          .field("us_per_product", t * 1e6).field("gflops_per_s", 2.0 * static_cast<double>(s.m * s.n * s.k) / t / 1e9)
          .field("build_flags", COSIL_BUILD_FLAGS);
      std::printf("%s\n", j.str().c_str());
    }
  }
  return 0;
}

}  // namespace cosil::bench
