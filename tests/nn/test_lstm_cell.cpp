// The fused LSTM cell (cosil/nn/lstm_cell.hpp): its eˣ, σ and tanh against double on every instruction set this CPU
// runs, its column kernels against the cell written as Eigen expressions, and the layer with and without it.
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/nn/init.hpp"
#include "cosil/nn/lstm.hpp"
#include "cosil/nn/packed.hpp"
#include "cosil/nn/parallel.hpp"

using namespace cosil;
using namespace cosil::nn;

namespace {

std::vector<simd::Isa> runnable_sets() {
  std::vector<simd::Isa> sets;
  for (simd::Isa isa : {simd::Isa::portable, simd::Isa::avx2, simd::Isa::avx512})
    if (simd::runnable<float>(isa)) sets.push_back(isa);
  return sets;
}

double reference(CellFunction fn, double x) {
  if (fn == CellFunction::exp) return std::exp(x);
  if (fn == CellFunction::logistic) return 1.0 / (1.0 + std::exp(-x));
  return std::tanh(x);
}

/// |got − want| in units of float's spacing at want (its ulp; the smallest normal's below it).
double ulps(float got, double want) {
  const double spacing = std::max(std::abs(want), static_cast<double>(std::numeric_limits<float>::min())) *
                         static_cast<double>(std::numeric_limits<float>::epsilon());
  return std::abs(static_cast<double>(got) - want) / spacing;
}

/// Sets the process's cell (fused or Eigen) for a scope.
struct EigenCell {
  explicit EigenCell(bool on) { set_eigen_lstm_cell(on); }
  ~EigenCell() { set_eigen_lstm_cell(false); }
};

Matrix<float> random_matrix(Index rows, Index cols, Rng& rng, double scale = 1.0) {
  Matrix<float> m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = static_cast<float>(scale * rng.normal());
  return m;
}

double relative(const Matrix<float>& a, const Matrix<float>& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-30f);
}

}  // namespace

TEST_CASE("the cell's exp, sigmoid and tanh on every instruction set: within a few ulps of double", "[nn][lstm_cell]") {
  // every 2⁻¹⁰ over [−30, 30] (the grid crosses tanh's switch at ±0.55 and exp's reductions), tiny values and the
  // clamps; exp only where its result is a normal float (its documented range, [−86, 88])
  std::vector<float> x;
  for (int i = -30 * 1024; i <= 30 * 1024; ++i) x.push_back(static_cast<float>(i) / 1024.0f);
  for (float v : {1e-30f, 1e-20f, 3e-8f, 1e-4f, 0.5499999f, 0.55f, 0.5500001f, 9.99f, 10.0f, 12.0f, 85.9f, 86.0f, 87.9f, 88.0f})
    for (float s : {1.0f, -1.0f}) x.push_back(s * v);
  while (x.size() % 16 != 0) x.push_back(0.0f);
  const auto n = static_cast<Index>(x.size());
  for (simd::Isa isa : runnable_sets())
    for (CellFunction fn : {CellFunction::exp, CellFunction::logistic, CellFunction::tanh}) {
      std::vector<float> y(x.size());
      lstm_cell::map(isa, fn, n, x.data(), y.data());
      double worst = 0.0;
      float worst_at = 0.0f;
      for (std::size_t k = 0; k < x.size(); ++k) {
        if (fn == CellFunction::exp && (x[k] < -86.0f || x[k] > 88.0f)) continue;
        const double e = ulps(y[k], reference(fn, x[k]));
        if (e > worst) worst = e, worst_at = x[k];
      }
      INFO("set " << simd::isa_name(isa) << ", function " << static_cast<int>(fn) << ": worst " << worst << " ulp at x = " << worst_at);
      CHECK(worst <= 4.0);
      // NaN stays NaN; beyond the clamps the limits
      const float nan = std::numeric_limits<float>::quiet_NaN(), inf = std::numeric_limits<float>::infinity();
      std::vector<float> special(16, nan), out(16);
      special[1] = inf;
      special[2] = -inf;
      lstm_cell::map(isa, fn, 16, special.data(), out.data());
      CHECK(std::isnan(out[0]));
      if (fn == CellFunction::tanh) CHECK((out[1] == 1.0f && out[2] == -1.0f));
      if (fn == CellFunction::logistic) CHECK((out[1] == 1.0f && out[2] >= 0.0f && out[2] < 1e-37f));
    }
}

TEST_CASE("the cell's column kernels on every instruction set equal the cell as Eigen expressions", "[nn][lstm_cell]") {
  Rng rng(21);
  const Index H = 32, nb = 3;
  for (simd::Isa isa : runnable_sets())
    for (bool first : {true, false}) {
      INFO("set " << simd::isa_name(isa) << (first ? ", t = 0" : ", t > 0"));
      const Matrix<float> pre = random_matrix(4 * H, nb, rng, 2.0), c_prev = random_matrix(H, nb, rng);
      const Matrix<float> bias = random_matrix(4 * H, 1, rng);
      // Eigen's forward
      Matrix<float> gates = pre.colwise() + bias.col(0);
      gates.topRows(2 * H) = gates.topRows(2 * H).array().logistic().matrix();
      gates.middleRows(2 * H, H) = gates.middleRows(2 * H, H).array().tanh().matrix();
      gates.bottomRows(H) = gates.bottomRows(H).array().logistic().matrix();
      const auto i = gates.topRows(H).array(), f = gates.middleRows(H, H).array(), g = gates.middleRows(2 * H, H).array(),
                 o = gates.bottomRows(H).array();
      const Matrix<float> c = first ? Matrix<float>(i * g) : Matrix<float>(f * c_prev.array() + i * g);
      const Matrix<float> tc = c.array().tanh(), h = o * tc.array();
      // the kernel's forward
      Matrix<float> kg = pre, kc(H, nb), ktc(H, nb), kh(H, nb);
      lstm_cell::forward(isa, H, nb, kg.data(), 4 * H, bias.data(), first ? nullptr : c_prev.data(), kc.data(), ktc.data(), kh.data(), H);
      CHECK(relative(kg, gates) < 1e-6);
      CHECK(relative(kc, c) < 1e-6);
      CHECK(relative(ktc, tc) < 1e-6);
      CHECK(relative(kh, h) < 1e-6);
      // Eigen's backward (the layer's formulas) and the kernel's, from the same gates
      const Matrix<float> dH = random_matrix(H, nb, rng), dh_in = random_matrix(H, nb, rng), dc_in = random_matrix(H, nb, rng);
      const Matrix<float> dh = dh_in + dH;
      const Matrix<float> dc = dc_in.array() + dh.array() * o * (1.0f - tc.array().square());
      Matrix<float> d(4 * H, nb);
      d.bottomRows(H) = (dh.array() * tc.array() * o * (1.0f - o)).matrix();
      d.topRows(H) = (dc.array() * g * i * (1.0f - i)).matrix();
      d.middleRows(2 * H, H) = (dc.array() * i * (1.0f - g.square())).matrix();
      if (first) d.middleRows(H, H).setZero();
      else d.middleRows(H, H) = (dc.array() * c_prev.array() * f * (1.0f - f)).matrix();
      Matrix<float> kd(4 * H, nb), kdc = dc_in;
      lstm_cell::backward(isa, H, nb, gates.data(), kd.data(), 4 * H, tc.data(), first ? nullptr : c_prev.data(), dh_in.data(),
                          kdc.data(), H, dH.data(), H);
      CHECK(relative(kd, d) < 1e-6);
      if (!first) CHECK(relative(kdc, Matrix<float>(dc.array() * f)) < 1e-6);
    }
}

TEST_CASE("the LSTM layer with the fused cell against the Eigen cell: outputs and every gradient, 1 and 2 threads", "[nn][lstm_cell]") {
  const Index H = 128;
  REQUIRE(lstm_cell::fused<float>(H));  // 128 is a whole number of vectors of every set
  CHECK_FALSE(lstm_cell::fused<double>(H));
  CHECK_FALSE(lstm_cell::fused<float>(H + 1));
  Rng rng(22);
  Lstm<float> lstm(12, H);
  init_recurrent(lstm, rng);
  const PackedLayout layout(std::vector<int>{9, 4, 7, 1, 9});
  const Matrix<float> X = random_matrix(12, layout.total(), rng), dH = random_matrix(H, layout.total(), rng);
  auto params = parameters_of<float>(lstm);
  struct Result {
    Matrix<float> h, dx;
    std::vector<Matrix<float>> grads;
  };
  auto run = [&](bool eigen, int threads) {
    EigenCell cell(eigen);
    set_num_threads(threads);
    RecurrentWorkspace<float> ws;
    Result r;
    zero_grad(params);
    lstm.forward(layout, X, ws);
    r.h = lstm.output(ws);
    r.dx.resize(12, layout.total());
    MutRef<float> dx(r.dx);
    lstm.backward(layout, X, ws, dH, &dx);
    for (auto& p : params) r.grads.push_back(p.parameter->grad);
    set_num_threads(1);
    return r;
  };
  const Result want = run(true, 1);
  for (int threads : {1, 2}) {
    INFO(threads << " thread(s)");
    const Result got = run(false, threads);
    CHECK(relative(got.h, want.h) < 1e-5);
    CHECK(relative(got.dx, want.dx) < 1e-5);
    for (std::size_t k = 0; k < params.size(); ++k) {
      INFO("parameter " << params[k].name);
      CHECK(relative(got.grads[k], want.grads[k]) < 1e-5);
    }
    if (threads == 2) {  // the sequences' groups are independent: the threads change no bit
      const Result one = run(false, 1);
      CHECK(got.h == one.h);
      CHECK(got.dx == one.dx);
    }
  }
}

TEST_CASE("acting step by step with the fused cell computes the sequence forward pass's outputs", "[nn][lstm_cell]") {
  const Index H = 128;
  Rng rng(23);
  Lstm<float> lstm(5, H);
  init_recurrent(lstm, rng);
  const PackedLayout layout(std::vector<int>{8});
  const Matrix<float> X = random_matrix(5, 8, rng);
  RecurrentWorkspace<float> ws;
  lstm.forward(layout, X, ws);
  RecurrentState<float> state;
  state.reset(H, 1);
  Matrix<float> scratch;
  for (int t = 0; t < 8; ++t) {
    lstm.step(X.col(t), state, scratch);
    CHECK(relative(state.h, Matrix<float>(ws.hidden.col(t))) < 1e-6);
  }
}
