// The matrix product: cosil's own kernel (cosil/nn/gemm_kernels.hpp) on every instruction set this CPU runs, and
// gemm() / PackedLhs as the engine calls them, against a product summed in double.
#include <catch2/catch.hpp>

#include <limits>
#include <random>
#include <vector>

#include "cosil/nn/gemm.hpp"
#include "cosil/nn/parallel.hpp"
#include "support/random_matrix.hpp"

using namespace cosil::nn;

namespace {

template <class S>
Matrix<S> random(Index rows, Index cols, std::mt19937& gen) {
  return cosil::test::uniform_matrix<S>(rows, cols, gen);
}

/// C0 + alpha·op(A)·op(B) summed in double, and the sum of the products' magnitudes (the bound of a float
/// product's rounding is proportional to it).
template <class S>
std::pair<Eigen::MatrixXd, Eigen::MatrixXd> reference(const Matrix<S>& A, bool ta, const Matrix<S>& B, bool tb, double alpha,
                                                      const Matrix<S>& C0) {
  const Eigen::MatrixXd a = ta ? Eigen::MatrixXd(A.template cast<double>().transpose()) : A.template cast<double>();
  const Eigen::MatrixXd b = tb ? Eigen::MatrixXd(B.template cast<double>().transpose()) : B.template cast<double>();
  return {C0.template cast<double>() + alpha * a * b, C0.template cast<double>().cwiseAbs() + std::abs(alpha) * a.cwiseAbs() * b.cwiseAbs()};
}

/// The rounding bound of a product of depth k in precision S, per unit of the entry's magnitude: (k + 2)·u, u the
/// unit roundoff (k additions and the two of C + alpha·(…)). A wrong index or a missing term is off by about 1/k of
/// the magnitude, far above it.
template <class S>
double bound(Index k) {
  return static_cast<double>(k + 2) * std::numeric_limits<S>::epsilon() / 2;
}

/// max over entries of |got − want| / (magnitude + 1): in units of the entry's scale.
template <class S>
double worst(const Matrix<S>& got, const std::pair<Eigen::MatrixXd, Eigen::MatrixXd>& want) {
  if (!got.allFinite()) return std::numeric_limits<double>::infinity();  // maxCoeff may skip a NaN
  return ((got.template cast<double>() - want.first).cwiseAbs().array() / (want.second.array() + 1.0)).maxCoeff();
}

/// A matrix of NaNs: C for a product with beta = 0, which must write every entry without reading it.
Matrix<float> nans(Index rows, Index cols) {
  return Matrix<float>::Constant(rows, cols, std::numeric_limits<float>::quiet_NaN());
}

std::vector<simd::Isa> runnable_sets() {
  std::vector<simd::Isa> sets;
  for (simd::Isa isa : {simd::Isa::portable, simd::Isa::avx2, simd::Isa::avx512})
    if (simd::runnable<float>(isa)) sets.push_back(isa);
  return sets;
}

}  // namespace

TEST_CASE("cosil's product kernel on every instruction set this CPU runs: the product summed in double", "[nn][gemm]") {
  std::mt19937 gen(7);
  for (simd::Isa isa : runnable_sets()) {
    const Index v = gemm_kernels::vector_size<float>(isa);
    // rows: every tile height and the 256-row blocks; columns: every strip width and their combinations, read in
    // place (< 16) and packed; depth: one step, a partial block, exactly one block, across blocks; op(A) in place,
    // transposed (packed) and prepacked; C added to (beta 1) or only written (beta 0: C starts as NaNs).
    for (Index m : {v, 2 * v, 3 * v, 4 * v, 7 * v, 17 * v})
      for (Index n : {Index{1}, Index{2}, Index{3}, Index{5}, Index{6}, Index{11}, Index{32}})
        for (Index k : {Index{1}, Index{7}, Index{256}, Index{300}})
          for (int mode : {0, 1, 2})
            for (bool tb : {false, true})
              for (bool accumulate : {true, false}) {
                const bool ta = mode == 1, prepack = mode == 2;
                INFO("set " << simd::isa_name(isa) << ", m " << m << ", n " << n << ", k " << k << ", op(A) "
                            << (prepack ? "prepacked" : ta ? "Aᵀ" : "A") << ", op(B) " << (tb ? "Bᵀ" : "B") << ", beta "
                            << accumulate);
                const Matrix<float> A = ta ? random<float>(k, m, gen) : random<float>(m, k, gen);
                const Matrix<float> B = tb ? random<float>(n, k, gen) : random<float>(k, n, gen), C0 = random<float>(m, n, gen);
                const float alpha = n % 2 == 0 ? 1.0f : -0.75f;
                std::vector<float> packed;
                if (prepack) {
                  packed.resize(static_cast<std::size_t>(m * k));
                  gemm_kernels::pack<float>(isa, A.data(), A.rows(), false, m, k, packed.data());
                }
                Matrix<float> C = accumulate ? C0 : nans(m, n);
                gemm_kernels::multiply<float>(isa, accumulate, ta, tb, m, n, k, alpha, A.data(), A.rows(), prepack ? packed.data() : nullptr,
                                              B.data(), B.rows(), C.data(), C.rows());
                const Matrix<float> start = accumulate ? C0 : Matrix<float>(Matrix<float>::Zero(m, n));
                CHECK(worst(C, reference(A, ta, B, tb, alpha, start)) < bound<float>(k));
              }
  }
}

TEST_CASE("cosil's product kernel in double (Eigen's packets): the product within double rounding", "[nn][gemm]") {
  std::mt19937 gen(8);
  const Index v = gemm_kernels::vector_size<double>(simd::Isa::portable);
  for (Index m : {v, 3 * v, 9 * v})
    for (Index n : {Index{1}, Index{4}, Index{13}, Index{20}})
      for (bool ta : {false, true})
        for (bool tb : {false, true}) {
          const Index k = 270;
          const Matrix<double> A = ta ? random<double>(k, m, gen) : random<double>(m, k, gen);
          const Matrix<double> B = tb ? random<double>(n, k, gen) : random<double>(k, n, gen), C0 = random<double>(m, n, gen);
          Matrix<double> C = C0;
          gemm_kernels::multiply<double>(simd::Isa::portable, true, ta, tb, m, n, k, 0.5, A.data(), A.rows(), nullptr, B.data(), B.rows(),
                                         C.data(), m);
          CHECK(worst(C, reference(A, ta, B, tb, 0.5, C0)) < bound<double>(k));
        }
}

TEST_CASE("gemm in float on cosil's kernel and on Eigen's: every transposition, partial vectors of rows, beta 0 and 1", "[nn][gemm]") {
  std::mt19937 gen(9);
  for (bool eigen : {false, true}) {
    set_eigen_products(eigen);
    INFO((eigen ? "Eigen's kernel" : "cosil's kernel on ") << (eigen ? "" : simd::isa_name(simd::selected_isa<float>())));
    // m: rows left to the narrower kernels and the unpacked loop (on AVX-512: 17 = 16 + 1, 24 = 16 + 8 on AVX2's,
    // 29 = 16 + 8 + 4 + 1, 37 = 32 + 4 + 1, 133 = 128 + 4 + 1), a product of one or three rows alone
    for (Index m : {Index{1}, Index{3}, Index{17}, Index{24}, Index{29}, Index{37}, Index{133}})
      for (Index n : {Index{1}, Index{7}, Index{40}})
        for (Index k : {Index{5}, Index{260}})
          for (bool ta : {false, true})
            for (bool tb : {false, true})
              for (float beta : {0.0f, 1.0f}) {
                INFO("m " << m << ", n " << n << ", k " << k << ", ta " << ta << ", tb " << tb << ", beta " << beta);
                const Matrix<float> A = ta ? random<float>(k, m, gen) : random<float>(m, k, gen);
                const Matrix<float> B = tb ? random<float>(n, k, gen) : random<float>(k, n, gen);
                const Matrix<float> C0 = random<float>(m, n, gen);
                Matrix<float> C = beta == 0.0f ? nans(m, n) : C0;  // beta 0: every entry written, none read
                gemm<float>(1.5f, A, ta, B, tb, beta, C, 1);
                const Matrix<float> start = beta == 0.0f ? Matrix<float>(Matrix<float>::Zero(m, n)) : C0;
                CHECK(worst(C, reference(A, ta, B, tb, 1.5, start)) < bound<float>(k));
              }
  }
  set_eigen_products(false);
}

TEST_CASE("gemm: beta 0 with no depth gives zeros; a beta other than 0 or 1 is refused, naming it", "[nn][gemm]") {
  std::mt19937 gen(12);
  for (bool eigen : {false, true}) {
    set_eigen_products(eigen);
    const Matrix<float> A(40, 0), B(0, 9);
    Matrix<float> C = nans(40, 9);
    gemm<float>(1.0f, A, false, B, false, 0.0f, C, 1);
    CHECK(C == Matrix<float>::Zero(40, 9));
    const Matrix<float> A2 = random<float>(40, 5, gen), B2 = random<float>(5, 9, gen);
    CHECK_THROWS_WITH(gemm<float>(1.0f, A2, false, B2, false, 0.5f, C, 1), Catch::Contains("beta is 0.5"));
    PackedLhs<float> packed;
    packed.pack(A2, false);
    CHECK_THROWS_WITH(packed.multiply(1.0f, B2, 2.0f, C), Catch::Contains("beta is 2"));
  }
  set_eigen_products(false);
}

TEST_CASE("gemm in float: two threads (columns or rows of C split) give the one-thread result", "[nn][gemm]") {
  // cosil's kernel sums every entry in the same order however C is split: bit for bit. (Eigen's kernel chooses
  // its blocking from the part's shape; it is only used here where own_products is false.)
  const bool own_kernel = own_products<float>();
  INFO("products on " << (own_kernel ? "cosil's kernel" : "Eigen's kernel"));
  std::mt19937 gen(10);
  set_num_threads(2);
  // 512 × 40 × 128: split by columns; 2,000 × 3 × 300: few columns, split by rows; 1 × 900 × 256 (a Q head),
  // 45 × 600 × 300 (rows left to the narrower kernels and the unpacked loop) and 2 × 300 × 2,000 (a weight
  // gradient of a 2-row head, op(B) = Bᵀ): split by columns
  for (const auto& [m, n, k] : {std::tuple{Index{512}, Index{40}, Index{128}}, std::tuple{Index{2000}, Index{3}, Index{300}},
                                std::tuple{Index{1}, Index{900}, Index{256}}, std::tuple{Index{45}, Index{600}, Index{300}},
                                std::tuple{Index{2}, Index{300}, Index{2000}}})
    for (bool ta : {false, true})
      for (bool tb : {false, true}) {
        INFO("m " << m << ", n " << n << ", k " << k << ", ta " << ta << ", tb " << tb);
        const Matrix<float> A = ta ? random<float>(k, m, gen) : random<float>(m, k, gen);
        const Matrix<float> B = tb ? random<float>(n, k, gen) : random<float>(k, n, gen);
        Matrix<float> one(m, n), two(m, n);
        gemm<float>(1.0f, A, ta, B, tb, 0.0f, one, 1);
        gemm<float>(1.0f, A, ta, B, tb, 0.0f, two, 2);
        if (own_kernel) CHECK(one == two);
        CHECK(worst(two, reference(A, ta, B, tb, 1.0, Matrix<float>(Matrix<float>::Zero(m, n)))) < bound<float>(k));
      }
  set_num_threads(1);
}

TEST_CASE("PackedLhs::multiply: op(A)·B on cosil's kernel and on Eigen's", "[nn][gemm]") {
  std::mt19937 gen(11);
  for (bool eigen : {false, true}) {
    set_eigen_products(eigen);
    for (bool trans : {false, true})
      // 512 × 128 (W_hh of a 128-unit LSTM) times a batch of 32 and of 5 columns; 35 and 45 rows: not whole vectors
      for (const auto& [m, k] : {std::pair{Index{512}, Index{128}}, std::pair{Index{35}, Index{20}}, std::pair{Index{45}, Index{70}}})
        for (Index n : {Index{32}, Index{5}}) {
          INFO((eigen ? "Eigen's kernel" : "cosil's kernel") << ", op(A) " << (trans ? "Aᵀ" : "A") << ", m " << m << ", n " << n);
          const Matrix<float> A = trans ? random<float>(k, m, gen) : random<float>(m, k, gen), B = random<float>(k, n, gen),
                              C0 = random<float>(m, n, gen);
          PackedLhs<float> packed;
          packed.pack(A, trans);
          Matrix<float> C = C0;
          packed.multiply(2.0f, B, 1.0f, C);
          CHECK(worst(C, reference(A, trans, B, false, 2.0, C0)) < bound<float>(k));
          Matrix<float> D = nans(m, n);  // beta 0: written, not read
          packed.multiply(2.0f, B, 0.0f, D);
          CHECK(worst(D, reference(A, trans, B, false, 2.0, Matrix<float>(Matrix<float>::Zero(m, n)))) < bound<float>(k));
          if (!eigen) {  // the same sums as gemm()'s, in the same order
            Matrix<float> G = C0;
            gemm<float>(2.0f, A, trans, B, false, 1.0f, G, 1);
            CHECK(C == G);
          }
          // multiply_packed reads Eigen's panels: refused after pack(), which packed for cosil's kernel
          std::vector<float> panel(static_cast<std::size_t>(k * n) + 64, 0.0f);
          if (!eigen) CHECK_THROWS_WITH(packed.multiply_packed(1.0f, panel.data(), n, C.data(), m), Catch::Contains("pack_for_packed_rhs"));
          packed.pack_for_packed_rhs(A, trans);
          CHECK_NOTHROW(packed.multiply_packed(1.0f, panel.data(), n, C.data(), m));
        }
  }
  set_eigen_products(false);
}

TEST_CASE("gemm in float: the product is the same bit for bit wherever C is split (a speed-balanced split may fall anywhere)", "[nn][gemm]") {
  // gemm() shares the columns of C (or, for few columns, its rows in 16-row blocks) by the threads' measured speeds
  // (nn::SplitBalance), so the split point varies from run to run: every one of them must give the unsplit result.
  // Each part is computed here as gemm() computes it, a product of the part alone on one thread. Eigen's kernel
  // does not have the property (its blocking follows the part's shape), so gemm() splits evenly there
  // (split_independent_products), which is checked too.
  REQUIRE(split_independent_products<float>() == own_products<float>());
  CHECK_FALSE(split_independent_products<double>());
  std::mt19937 gen(12);
  for (bool bf16 : {false, true}) {
    if (bf16 && !bf16::available()) continue;
    set_bf16_products(bf16);
    for (const auto& [m, n, k] : {std::tuple{Index{77}, Index{23}, Index{130}}, std::tuple{Index{2}, Index{17}, Index{300}}})
      for (bool ta : {false, true})
        for (bool tb : {false, true}) {
          INFO((bf16 ? "bf16" : "fp32") << " products, m " << m << ", n " << n << ", k " << k << ", ta " << ta << ", tb " << tb);
          const Matrix<float> A = ta ? random<float>(k, m, gen) : random<float>(m, k, gen);
          const Matrix<float> B = tb ? random<float>(n, k, gen) : random<float>(k, n, gen);
          const Matrix<float> C0 = random<float>(m, n, gen);
          Matrix<float> whole = C0;
          gemm<float>(1.5f, A, ta, B, tb, 1.0f, whole, 1);
          for (Index j = 1; j < n; ++j) {  // columns [0, j) and [j, n)
            Matrix<float> parts = C0;
            const Matrix<float> B0 = tb ? Matrix<float>(B.topRows(j)) : Matrix<float>(B.leftCols(j));
            const Matrix<float> B1 = tb ? Matrix<float>(B.bottomRows(n - j)) : Matrix<float>(B.rightCols(n - j));
            gemm<float>(1.5f, A, ta, B0, tb, 1.0f, parts.leftCols(j), 1);
            gemm<float>(1.5f, A, ta, B1, tb, 1.0f, parts.rightCols(n - j), 1);
            CHECK(parts == whole);
          }
          // rows [0, i) and [i, m): each part on the kernel of the whole product, as gemm() runs it (with bf16
          // products a part of fewer than bf16_min_rows rows stays on the bf16 kernel when the whole product is on it)
          const bool in_bf16 = in_bf16_products<float>(m);
          for (Index i = 16; i < m; i += 16) {
            Matrix<float> parts = C0;
            const float* a1 = ta ? A.data() + i * A.outerStride() : A.data() + i;
            detail::gemm_dispatch<float>(in_bf16, true, ta, tb, i, n, k, 1.5f, A.data(), A.outerStride(), B.data(), B.outerStride(),
                                         parts.data(), m);
            detail::gemm_dispatch<float>(in_bf16, true, ta, tb, m - i, n, k, 1.5f, a1, A.outerStride(), B.data(), B.outerStride(),
                                         parts.data() + i, m);
            CHECK(parts == whole);
          }
        }
  }
  set_bf16_products(false);
}
