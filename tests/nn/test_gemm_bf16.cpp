// The opt-in bf16 products (cosil/nn/gemm_bf16.hpp): the rounding to bfloat16, and gemm() / PackedLhs with
// set_bf16_products(true) against the product of the rounded operands summed in double. On a CPU without
// AVX512-BF16 only the rounding and the refusal run; the kernel's cases say so in the test log (WARN), they do not
// pass silently.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <tuple>

#include "cosil/nn/gemm.hpp"
#include "cosil/nn/parallel.hpp"
#include "support/random_matrix.hpp"

using namespace cosil::nn;

namespace {

float from_bits(std::uint32_t u) {
  float x;
  std::memcpy(&x, &u, sizeof x);
  return x;
}

Matrix<float> random(Index rows, Index cols, std::mt19937& gen) { return cosil::test::uniform_matrix<float>(rows, cols, gen); }

/// op(X) in double with every entry rounded to bf16 first (round_to_bf16, checked below against hand-computed cases).
Eigen::MatrixXd rounded(const Matrix<float>& X, bool trans) {
  Eigen::MatrixXd d = X.unaryExpr([](float x) { return static_cast<double>(bf16::round_to_bf16(x)); }).cast<double>();
  return trans ? Eigen::MatrixXd(d.transpose()) : d;
}

/// max |got − want| / (magnitude + 1) for C = C0 + alpha·op(A)·op(B), the operands rounded to bf16 and the sum in
/// double: what is left is the float accumulation's rounding, below (k + 2)·2⁻²⁴ of the magnitude.
double error_vs_rounded(const Matrix<float>& got, const Matrix<float>& A, bool ta, const Matrix<float>& B, bool tb, double alpha,
                        const Matrix<float>& C0) {
  if (!got.allFinite()) return std::numeric_limits<double>::infinity();
  const Eigen::MatrixXd a = rounded(A, ta), b = rounded(B, tb);
  const Eigen::MatrixXd want = C0.cast<double>() + alpha * a * b;
  const Eigen::MatrixXd size = C0.cast<double>().cwiseAbs() + std::abs(alpha) * a.cwiseAbs() * b.cwiseAbs();
  return ((got.cast<double>() - want).cwiseAbs().array() / (size.array() + 1.0)).maxCoeff();
}

double accumulation_bound(Index k) { return static_cast<double>(k + 2) * std::numeric_limits<float>::epsilon() / 2; }

/// Whether the bf16 kernel can run on this CPU; where not, says so in the test log (the case does not pass silently).
bool kernel_runs_here() {
  if (bf16::available()) return true;
  WARN("not run: this CPU has no AVX512-BF16, so the bf16 kernel cannot run here");
  return false;
}

/// Turns the bf16 products on for a scope.
struct Bf16Scope {
  Bf16Scope() { set_bf16_products(true); }
  ~Bf16Scope() { set_bf16_products(false); }
  Bf16Scope(const Bf16Scope&) = delete;
  Bf16Scope& operator=(const Bf16Scope&) = delete;
};

}  // namespace

TEST_CASE("round_to_bf16: to the nearest bfloat16, ties to even, overflow to infinity, NaN kept", "[nn][bf16]") {
  // bf16 keeps 7 stored significand bits: between 1 and 2 its spacing is 2⁻⁷
  CHECK(bf16::round_to_bf16(1.0f) == 1.0f);
  CHECK(bf16::round_to_bf16(1.0f + 0x1p-9f) == 1.0f);                 // below half a spacing: down
  CHECK(bf16::round_to_bf16(1.0f + 0x1p-8f + 0x1p-20f) == 1.0f + 0x1p-7f);  // above half: up
  CHECK(bf16::round_to_bf16(1.0f + 0x1p-8f) == 1.0f);                 // a tie: to the even significand (…0)
  CHECK(bf16::round_to_bf16(1.0f + 3 * 0x1p-8f) == 1.0f + 0x1p-6f);   // a tie above the odd 1 + 2⁻⁷: up, to even
  CHECK(bf16::round_to_bf16(-1.0f - 3 * 0x1p-8f) == -1.0f - 0x1p-6f);
  CHECK(bf16::round_to_bf16(std::numeric_limits<float>::max()) == std::numeric_limits<float>::infinity());
  CHECK(bf16::round_to_bf16(-std::numeric_limits<float>::infinity()) == -std::numeric_limits<float>::infinity());
  CHECK(std::isnan(bf16::round_to_bf16(std::numeric_limits<float>::quiet_NaN())));
  CHECK(std::isnan(bf16::round_to_bf16(from_bits(0x7F800001u))));  // a NaN whose payload would round to infinity
  // every value rounds to within half a spacing, 2^(e − 8) for |x| in [2^e, 2^(e+1)), over many magnitudes
  std::mt19937 gen(1);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  for (int i = 0; i < 10000; ++i) {
    const float x = std::ldexp(u(gen), i % 60 - 30), r = bf16::round_to_bf16(x);
    REQUIRE(std::abs(static_cast<double>(x) - r) <= std::ldexp(1.0, std::ilogb(x) - 8));
  }
}

TEST_CASE("set_bf16_products: on where the CPU has AVX512-BF16, refused with the reason where not", "[nn][bf16]") {
  if (bf16::available()) {
    set_bf16_products(true);
    CHECK(bf16_products());
    set_bf16_products(false);
    CHECK_FALSE(bf16_products());
  } else {
    CHECK_THROWS_WITH(set_bf16_products(true), Catch::Contains("AVX512-BF16"));
    CHECK_FALSE(bf16_products());
  }
}

TEST_CASE("gemm with bf16 products: every transposition, partial vectors, odd and several depth blocks, beta 0 and 1", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  const Bf16Scope on;
  std::mt19937 gen(2);
  int cases = 0;
  // m: under a vector (1, 5, 15: these stay in float, bf16_min_rows), one vector, a partial vector, whole tiles of
  // 1, 2 and 4 vectors, two row blocks; k: one pair, an odd count, one depth block exactly, one step over it,
  // several blocks
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (Index m : {1, 5, 15, 16, 17, 64, 100, 300})
        for (Index n : {1, 5, 7, 33})
          for (Index k : {1, 2, 3, 256, 257, 600}) {
            INFO("op(A) " << (ta ? "Aᵀ" : "A") << ", op(B) " << (tb ? "Bᵀ" : "B") << ", m " << m << ", n " << n << ", k " << k);
            const Matrix<float> A = ta ? random(k, m, gen) : random(m, k, gen), B = tb ? random(n, k, gen) : random(k, n, gen);
            const Matrix<float> C0 = random(m, n, gen);
            Matrix<float> C = C0;
            gemm<float>(0.5f, A, ta, B, tb, 1.0f, C, 1);
            Matrix<float> D = Matrix<float>::Constant(m, n, std::numeric_limits<float>::quiet_NaN());  // beta 0: written, not read
            gemm<float>(0.5f, A, ta, B, tb, 0.0f, D, 1);
            if (m < bf16_min_rows) {  // the float product, bit for bit
              set_bf16_products(false);
              Matrix<float> C_fp32 = C0, D_fp32(m, n);
              gemm<float>(0.5f, A, ta, B, tb, 1.0f, C_fp32, 1);
              gemm<float>(0.5f, A, ta, B, tb, 0.0f, D_fp32, 1);
              set_bf16_products(true);
              REQUIRE(C == C_fp32);
              REQUIRE(D == D_fp32);
            } else {
              REQUIRE(error_vs_rounded(C, A, ta, B, tb, 0.5, C0) < accumulation_bound(k));
              REQUIRE(error_vs_rounded(D, A, ta, B, tb, 0.5, Matrix<float>::Zero(m, n)) < accumulation_bound(k));
            }
            ++cases;
          }
  CHECK(cases == 2 * 2 * 8 * 4 * 6);
}

TEST_CASE("gemm with bf16 products: a product of fewer than bf16_min_rows rows is the float product, not the rounded one", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  std::mt19937 gen(6);
  // a head's shapes: one output over 5,120 replayed steps (forward), its weight gradient (m 1, k 5,120)
  for (const auto& [m, n, k, tb] : {std::tuple{Index{1}, Index{5120}, Index{256}, false}, std::tuple{Index{1}, Index{256}, Index{5120}, true},
                                   std::tuple{Index{2}, Index{640}, Index{128}, false}}) {
    INFO("m " << m << ", n " << n << ", k " << k);
    const Matrix<float> A = random(m, k, gen), B = tb ? random(n, k, gen) : random(k, n, gen);
    Matrix<float> fp32(m, n), bf(m, n);
    gemm<float>(1.0f, A, false, B, tb, 0.0f, fp32, 1);
    {
      const Bf16Scope on;
      gemm<float>(1.0f, A, false, B, tb, 0.0f, bf, 1);
    }
    CHECK(bf == fp32);
  }
  // at bf16_min_rows rows the same head-like product is rounded (the rule's edge, so that the check above can fail)
  const Matrix<float> A = random(bf16_min_rows, 256, gen), B = random(256, 640, gen);
  Matrix<float> fp32(bf16_min_rows, 640), bf(bf16_min_rows, 640);
  gemm<float>(1.0f, A, false, B, false, 0.0f, fp32, 1);
  {
    const Bf16Scope on;
    gemm<float>(1.0f, A, false, B, false, 0.0f, bf, 1);
  }
  CHECK(bf != fp32);
  CHECK(error_vs_rounded(bf, A, false, B, false, 1.0, Matrix<float>::Zero(bf16_min_rows, 640)) < accumulation_bound(256));
}

TEST_CASE("gemm with bf16 products is not the float product: within the operands' rounding of it, and not closer", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  std::mt19937 gen(3);
  const Index m = 64, n = 48, k = 256;
  const Matrix<float> A = random(m, k, gen), B = random(k, n, gen);
  Matrix<float> fp32(m, n), bf(m, n);
  gemm<float>(1.0f, A, false, B, false, 0.0f, fp32, 1);
  {
    const Bf16Scope on;
    gemm<float>(1.0f, A, false, B, false, 0.0f, bf, 1);
  }
  const Eigen::MatrixXd exact = A.cast<double>() * B.cast<double>();
  const Eigen::MatrixXd size = A.cast<double>().cwiseAbs() * B.cast<double>().cwiseAbs();
  const double e_fp32 = ((fp32.cast<double>() - exact).cwiseAbs().array() / size.array()).maxCoeff();
  const double e_bf16 = ((bf.cast<double>() - exact).cwiseAbs().array() / size.array()).maxCoeff();
  // each operand is off by at most 2⁻⁸ of itself, so a·b by (1 + 2⁻⁸)² − 1 of |a·b|; the float sum adds its own
  CHECK(e_bf16 < 2 * 0x1p-8 + 0x1p-16 + accumulation_bound(k));
  CHECK(e_bf16 > 10 * e_fp32);  // the mode does round: the operands' error dominates the float sum's
}

TEST_CASE("gemm with bf16 products over several column blocks: the rounded product, and each column slice's bit for bit", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  const Bf16Scope on;
  std::mt19937 gen(6);
  // n: one column over a block, two blocks and a partial one ending in 4-, 2- and 1-column strips; with two row
  // blocks (m 300) and several depth blocks (k 600)
  static_assert(bf16::column_block == 384, "the shapes below straddle 384-column blocks");
  for (bool ta : {false, true})
    for (bool tb : {false, true})
      for (const auto& [m, n, k] : {std::tuple{Index{300}, Index{385}, Index{600}}, std::tuple{Index{64}, Index{775}, Index{130}}}) {
        INFO("op(A) " << (ta ? "Aᵀ" : "A") << ", op(B) " << (tb ? "Bᵀ" : "B") << ", m " << m << ", n " << n << ", k " << k);
        const Matrix<float> A = ta ? random(k, m, gen) : random(m, k, gen), B = tb ? random(n, k, gen) : random(k, n, gen);
        const Matrix<float> C0 = random(m, n, gen);
        Matrix<float> C = C0;
        gemm<float>(0.5f, A, ta, B, tb, 1.0f, C, 1);
        REQUIRE(error_vs_rounded(C, A, ta, B, tb, 0.5, C0) < accumulation_bound(k));
        // the same columns as products of at most one block each: every entry sums its pairs in the same order
        for (Index j0 = 0; j0 < n; j0 += 96) {
          const Index w = std::min<Index>(96, n - j0);
          const Matrix<float> Bj = tb ? Matrix<float>(B.middleRows(j0, w)) : Matrix<float>(B.middleCols(j0, w));
          Matrix<float> Cj = C0.middleCols(j0, w);
          gemm<float>(0.5f, A, ta, Bj, tb, 1.0f, Cj, 1);
          REQUIRE(Cj == C.middleCols(j0, w));
        }
      }
}

TEST_CASE("gemm with bf16 products on two threads (columns or rows of C split) gives the one-thread result", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  const Bf16Scope on;
  std::mt19937 gen(4);
  set_num_threads(2);
  for (const auto& [m, n, k] : {std::tuple{Index{512}, Index{40}, Index{128}}, std::tuple{Index{2000}, Index{3}, Index{300}}})
    for (bool ta : {false, true}) {
      const Matrix<float> A = ta ? random(k, m, gen) : random(m, k, gen), B = random(k, n, gen);
      Matrix<float> one(m, n), two(m, n);
      gemm<float>(1.0f, A, ta, B, false, 0.0f, one, 1);
      gemm<float>(1.0f, A, ta, B, false, 0.0f, two, 2);
      CHECK(one == two);
    }
  set_num_threads(1);
}

TEST_CASE("PackedLhs with bf16 products: gemm's sums bit for bit; a weight packed in fp32 stays fp32", "[nn][bf16]") {
  if (!kernel_runs_here()) return;
  std::mt19937 gen(5);
  for (bool trans : {false, true})
    for (const auto& [m, k] : {std::pair{Index{512}, Index{128}}, std::pair{Index{35}, Index{21}}, std::pair{Index{300}, Index{600}},
                               std::pair{Index{3}, Index{64}}})
      for (Index n : {Index{32}, Index{5}}) {
        INFO("op(A) " << (trans ? "Aᵀ" : "A") << ", m " << m << ", k " << k << ", n " << n);
        const Matrix<float> A = trans ? random(k, m, gen) : random(m, k, gen), B = random(k, n, gen), C0 = random(m, n, gen);
        PackedLhs<float> packed;
        {
          const Bf16Scope on;
          packed.pack(A, trans);
          Matrix<float> C = C0, G = C0;
          packed.multiply(2.0f, B, 1.0f, C);
          gemm<float>(2.0f, A, trans, B, false, 1.0f, G, 1);
          CHECK(C == G);  // m = 3: both in float (bf16_min_rows)
          Matrix<float> D = Matrix<float>::Constant(m, n, std::numeric_limits<float>::quiet_NaN());
          packed.multiply(2.0f, B, 0.0f, D);
          if (m >= bf16_min_rows) {
            CHECK(error_vs_rounded(C, A, trans, B, false, 2.0, C0) < accumulation_bound(k));
            CHECK(error_vs_rounded(D, A, trans, B, false, 2.0, Matrix<float>::Zero(m, n)) < accumulation_bound(k));
          }
        }
        // packed in fp32, multiplied while bf16 is on: the precision of the packing holds (fp32's exact-ish sums)
        PackedLhs<float> fp32;
        fp32.pack(A, trans);
        const Bf16Scope on;
        Matrix<float> E = C0;
        fp32.multiply(2.0f, B, 1.0f, E);
        set_bf16_products(false);
        Matrix<float> F = C0;
        fp32.multiply(2.0f, B, 1.0f, F);
        CHECK(E == F);
      }
}
