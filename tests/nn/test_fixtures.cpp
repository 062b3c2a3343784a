// The engine against PyTorch: every layer's output, input gradient and parameter gradients on the fixtures
// of tools/make_nn_fixtures.py, in float (≤ 1e-5) and double (≤ 1e-10).
#include <catch2/catch.hpp>

#include <cmath>

#include "cosil/nn/packed.hpp"
#include "cosil/nn/adam.hpp"
#include "cosil/nn/encoder.hpp"
#include "cosil/nn/gru.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/lstm.hpp"
#include "support/fixture.hpp"

using namespace cosil;
using namespace cosil::nn;
using test::Fixture;
using test::max_error;

TEMPLATE_TEST_CASE("Linear matches PyTorch", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_linear");
  Linear<S> lin(5, 4);
  lin.weight().value = fx.get<S>("weight");
  lin.bias().value = fx.get<S>("bias").transpose();
  const Matrix<S> X = fx.columns<S>("x"), C = fx.columns<S>("c");
  Matrix<S> Y(4, X.cols()), dX(5, X.cols());
  lin.forward(X, Y);
  CHECK(max_error(Y, fx.columns<double>("y")) <= test::fixture_tolerance<S>());
  lin.backward_input(C, dX);
  lin.accumulate_gradients(X, C);
  CHECK(max_error(dX, fx.columns<double>("grad_x")) <= test::fixture_tolerance<S>());
  CHECK(max_error(lin.weight().grad, fx["grad_weight"]) <= test::fixture_tolerance<S>());
  CHECK(max_error(lin.bias().grad, fx["grad_bias"].transpose()) <= test::fixture_tolerance<S>());
}

TEMPLATE_TEST_CASE("Conv2d (kernel 3, stride 2) matches PyTorch", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_conv");
  Conv2d<S> conv({7, 8, 3}, 4, 3, 2);
  REQUIRE(conv.output_shape() == ImageShape{3, 3, 4});
  conv.weight().value = fx.get<S>("weight");
  conv.bias().value = fx.get<S>("bias").transpose();
  const Matrix<S> X = fx.columns<S>("x"), C = fx.columns<S>("c");
  ConvWorkspace<S> ws;
  conv.forward(X, ws);
  CHECK(max_error(conv.output(ws), fx.columns<double>("y")) <= test::fixture_tolerance<S>());
  Matrix<S> dX(X.rows(), X.cols());
  MutRef<S> dx = dX;
  conv.backward(ws, C, &dx);
  CHECK(max_error(dX, fx.columns<double>("grad_x")) <= test::fixture_tolerance<S>());
  CHECK(max_error(conv.weight().grad, fx["grad_weight"]) <= test::fixture_tolerance<S>());
  CHECK(max_error(conv.bias().grad, fx["grad_bias"].transpose()) <= test::fixture_tolerance<S>());
}

TEMPLATE_TEST_CASE("the Minigrid encoder (conv, max-pool, flatten) matches PyTorch", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_minigrid_encoder");
  auto enc = ConvEncoder<S>::minigrid();
  REQUIRE(enc.out() == 64);
  for (std::size_t k = 0; k < 3; ++k) {
    enc.convolutions()[k].weight().value = fx.get<S>("conv" + std::to_string(k) + ".weight");
    enc.convolutions()[k].bias().value = fx.get<S>("conv" + std::to_string(k) + ".bias").transpose();
  }
  const Matrix<S> X = fx.columns<S>("x"), C = fx.columns<S>("c");
  ConvEncoderWorkspace<S> ws;
  enc.forward(X, ws);
  CHECK(max_error(enc.output(ws), fx.columns<double>("y")) <= test::fixture_tolerance<S>());
  enc.backward(ws, C);
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string name = "grad_conv" + std::to_string(k);
    CHECK(max_error(enc.convolutions()[k].weight().grad, fx[name + ".weight"]) <= test::fixture_tolerance<S>());
    CHECK(max_error(enc.convolutions()[k].bias().grad, fx[name + ".bias"].transpose()) <= test::fixture_tolerance<S>());
  }
}

namespace {
// The closed-form values of make_nn_fixtures.py: scale·sin(0.7 i + phase)·cos(0.013 i), row-major index i.
Eigen::MatrixXd closed_form(long rows, long cols, double phase, double scale) {
  Eigen::MatrixXd m(rows, cols);
  for (long i = 0; i < rows; ++i)
    for (long j = 0; j < cols; ++j) {
      const double k = static_cast<double>(i * cols + j);
      m(i, j) = scale * std::sin(0.7 * k + phase) * std::cos(0.013 * k);
    }
  return m;
}
template <class S>
Eigen::VectorXd every_97th(const Matrix<S>& m) {  // row-major flat order, as PyTorch's reshape(-1)[::97]
  const long n = m.size();
  Eigen::VectorXd out((n + 96) / 97);
  for (long k = 0, idx = 0; k < n; k += 97, ++idx) out(idx) = static_cast<double>(m(k / m.cols(), k % m.cols()));
  return out;
}
}  // namespace

TEMPLATE_TEST_CASE("the Block-Picking pixel encoder matches PyTorch", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_pixel_encoder");
  auto enc = ConvEncoder<S>::pixels(128);
  REQUIRE(enc.out() == 128);
  for (std::size_t k = 0; k < 3; ++k) {
    auto& conv = enc.convolutions()[k];
    const double fan_in = static_cast<double>(conv.weight().value.cols());
    conv.weight().value = closed_form(conv.weight().value.rows(), conv.weight().value.cols(), 0.1 + k, 1.0 / std::sqrt(fan_in)).template cast<S>();
    conv.bias().value = closed_form(conv.bias().value.rows(), 1, 0.2 + k, 0.1).template cast<S>();
  }
  enc.linear()->weight().value = closed_form(128, 3136, 3.1, 1.0 / std::sqrt(3136.0)).cast<S>();
  enc.linear()->bias().value = closed_form(128, 1, 3.2, 0.1).cast<S>();
  const Matrix<S> X = closed_form(2, 84 * 84 * 3, 5.0, 0.5).cwiseAbs().transpose().cast<S>();
  const Matrix<S> C = closed_form(2, 128, 7.0, 1.0).transpose().cast<S>();
  ConvEncoderWorkspace<S> ws;
  enc.forward(X, ws);
  CHECK(max_error(enc.output(ws), fx.columns<double>("y")) <= test::fixture_tolerance<S>());
  enc.backward(ws, C);
  // the gradients are sums over up to 2·400 positions: float keeps ~1e-5 relative accuracy on them
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string name = "grad_conv" + std::to_string(k);
    CHECK(max_error(every_97th(enc.convolutions()[k].weight().grad), fx[name + ".weight_sample"].transpose()) <= test::fixture_tolerance<S>());
    CHECK(max_error(enc.convolutions()[k].bias().grad, fx[name + ".bias"].transpose()) <= test::fixture_tolerance<S>());
  }
  CHECK(max_error(every_97th(enc.linear()->weight().grad), fx["grad_linear.weight_sample"].transpose()) <= test::fixture_tolerance<S>());
  CHECK(max_error(enc.linear()->bias().grad, fx["grad_linear.bias"].transpose()) <= test::fixture_tolerance<S>());
}

namespace {
template <class S, class Layer>
void check_recurrent_fixture(const std::string& name, Layer layer, int threads) {
  set_num_threads(threads);
  const Fixture fx(name);
  for (const char* p : {"weight_ih_l0", "weight_hh_l0"}) {
    Parameter<S>* target = std::string(p) == "weight_ih_l0" ? &layer.weight_ih() : &layer.weight_hh();
    target->value = fx.get<S>(p);
  }
  layer.bias_ih().value = fx.get<S>("bias_ih_l0").transpose();
  layer.bias_hh().value = fx.get<S>("bias_hh_l0").transpose();
  const Eigen::MatrixXd len = fx["lengths"];
  std::vector<int> lengths;
  for (long j = 0; j < len.cols(); ++j) lengths.push_back(static_cast<int>(len(0, j)));
  const nn::PackedLayout layout(lengths);
  const int T = 6;
  const Matrix<S> Xpad = fx.columns<S>("x"), Cpad = fx.columns<S>("c");
  Matrix<S> X(Xpad.rows(), layout.total()), C(Cpad.rows(), layout.total());
  nn::pack(layout, Xpad, X);
  nn::pack(layout, Cpad, C);
  RecurrentWorkspace<S> ws;
  layer.forward(layout, X, ws);
  Matrix<S> Ypad(Cpad.rows(), Cpad.cols());
  nn::unpack(layout, layer.output(ws), T, Ypad);
  CHECK(max_error(Ypad, fx.columns<double>("y")) <= test::fixture_tolerance<S>());
  Matrix<S> dX(X.rows(), X.cols()), dXpad(Xpad.rows(), Xpad.cols());
  MutRef<S> dx = dX;
  layer.backward(layout, X, ws, C, &dx);
  nn::unpack(layout, dX, T, dXpad);
  CHECK(max_error(dXpad, fx.columns<double>("grad_x")) <= test::fixture_tolerance<S>());
  CHECK(max_error(layer.weight_ih().grad, fx["grad_weight_ih_l0"]) <= test::fixture_tolerance<S>());
  CHECK(max_error(layer.weight_hh().grad, fx["grad_weight_hh_l0"]) <= test::fixture_tolerance<S>());
  CHECK(max_error(layer.bias_ih().grad, fx["grad_bias_ih_l0"].transpose()) <= test::fixture_tolerance<S>());
  CHECK(max_error(layer.bias_hh().grad, fx["grad_bias_hh_l0"].transpose()) <= test::fixture_tolerance<S>());
  set_num_threads(1);
}
}  // namespace

TEMPLATE_TEST_CASE("LSTM over unequal lengths matches PyTorch (1 and 2 threads)", "[nn][fixture]", float, double) {
  check_recurrent_fixture<TestType>("nn_lstm", Lstm<TestType>(4, 5), 1);
  check_recurrent_fixture<TestType>("nn_lstm", Lstm<TestType>(4, 5), 2);
}

TEMPLATE_TEST_CASE("GRU over unequal lengths matches PyTorch (1 and 2 threads)", "[nn][fixture]", float, double) {
  check_recurrent_fixture<TestType>("nn_gru", Gru<TestType>(4, 5), 1);
  check_recurrent_fixture<TestType>("nn_gru", Gru<TestType>(4, 5), 2);
}

TEMPLATE_TEST_CASE("the squashed-Gaussian head matches PyTorch, clamp included", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_gaussian_head");
  const Matrix<S> mean = fx.get<S>("mean"), log_std = fx.get<S>("log_std");
  SquashedGaussian<S> head;
  head.reserve(mean.rows(), mean.cols());
  head.epsilon = fx.get<S>("eps");
  head.forward(mean, log_std);
  CHECK(max_error(head.action, fx.reference<S>("action")) <= test::fixture_tolerance<S>());
  CHECK(max_error(head.log_prob, fx.reference<S>("log_prob")) <= test::fixture_tolerance<S>());
  CHECK(max_error(head.deterministic, fx.reference<S>("deterministic")) <= test::fixture_tolerance<S>());
  Matrix<S> dm(mean.rows(), mean.cols()), dl(mean.rows(), mean.cols());
  head.backward(mean, log_std, fx.get<S>("c_action"), fx.get<S>("c_log_prob"), fx.get<S>("c_deterministic"), dm, dl);
  CHECK(max_error(dm, fx.reference<S>("grad_mean")) <= test::fixture_tolerance<S>());
  CHECK(max_error(dl, fx.reference<S>("grad_log_std")) <= test::fixture_tolerance<S>());
  CHECK(dl(0, 0) == S(0));  // above the clamp: no gradient
  CHECK(dl(1, 1) == S(0));  // below the clamp
}

TEMPLATE_TEST_CASE("the categorical head matches PyTorch, probability floor included", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_categorical_head");
  Categorical<S> head;
  head.forward(fx.get<S>("logits"));
  CHECK(max_error(head.probs, fx["probs"]) <= test::fixture_tolerance<S>());
  CHECK(max_error(head.log_probs, fx["log_probs"]) <= test::fixture_tolerance<S>());
  Matrix<S> dz(4, 5);
  head.backward(fx.get<S>("c_probs"), fx.get<S>("c_log_probs"), dz);
  CHECK(max_error(dz, fx["grad_logits"]) <= test::fixture_tolerance<S>());
}

TEMPLATE_TEST_CASE("Adam matches torch.optim.Adam step for step", "[nn][fixture]", float, double) {
  using S = TestType;
  const Fixture fx("nn_adam");
  Parameter<S> p("p", 3, 4);
  p.value = fx.get<S>("p0");
  Adam<S> adam({{"p", &p}}, AdamConfig{1e-2, 0.9, 0.999, 1e-8});
  for (char k = '1'; k <= '3'; ++k) {
    p.grad = fx.get<S>(std::string{'g', k});
    adam.step();
    CHECK(max_error(p.value, fx[std::string{'p', k}]) <= test::fixture_tolerance<S>());
  }
}
