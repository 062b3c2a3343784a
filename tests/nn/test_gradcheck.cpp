// Central finite differences in double for every layer: input gradients and parameter gradients,
// relative error ≤ 1e-6 (issue #3). The loss is L = Σ C ⊙ output for a fixed random C.
#include <catch2/catch.hpp>

#include <tuple>
#include <vector>

#include "cosil/core/rng.hpp"
#include "cosil/nn/packed.hpp"
#include "cosil/nn/encoder.hpp"
#include "cosil/nn/gradcheck.hpp"
#include "cosil/nn/gru.hpp"
#include "cosil/nn/heads.hpp"
#include "cosil/nn/init.hpp"
#include "cosil/nn/lstm.hpp"
#include "cosil/nn/mlp.hpp"

using namespace cosil;
using namespace cosil::nn;
using M = Matrix<double>;

namespace {
constexpr double tolerance = 1e-6;

M random_matrix(Index rows, Index cols, Rng& rng, double scale = 1.0) {
  M m(rows, cols);
  for (Index j = 0; j < cols; ++j)
    for (Index i = 0; i < rows; ++i) m(i, j) = scale * rng.normal();
  return m;
}

template <class Net>
void check_parameters(Net& net, const std::function<double()>& loss, const std::function<void()>& analytic) {
  auto params = parameters_of<double>(net);
  zero_grad(params);
  analytic();
  for (auto& ref : params) {
    const M grad = ref.parameter->grad;
    const M numeric = numerical_gradient<double>(ref.parameter->value, loss);
    INFO("parameter " << ref.name);
    CHECK(relative_error(grad, numeric) <= tolerance);
  }
}
}  // namespace

TEST_CASE("Linear: finite differences", "[nn][gradcheck]") {
  Rng rng(1);
  Linear<double> lin(4, 3);
  init_pytorch_default(lin, rng);
  M X = random_matrix(4, 5, rng), C = random_matrix(3, 5, rng), Y(3, 5), dX(4, 5);
  auto loss = [&] {
    lin.forward(X, Y);
    return (Y.array() * C.array()).sum();
  };
  loss();
  lin.backward_input(C, dX);
  CHECK(relative_error(dX, numerical_gradient<double>(X, loss)) <= tolerance);
  check_parameters(lin, loss, [&] {
    loss();
    lin.accumulate_gradients(X, C);
  });
}

TEST_CASE("add_row_sums (the bias gradients): every column counted once, for widths around its steps of four", "[nn]") {
  Rng rng(13);
  for (Index n = 0; n <= 9; ++n) {
    INFO(n << " columns");
    const M G = random_matrix(5, n, rng);
    M sum = random_matrix(5, 1, rng);
    M want = sum;
    for (Index j = 0; j < n; ++j)
      for (Index i = 0; i < 5; ++i) want(i, 0) += G(i, j);
    add_row_sums<double>(G, sum);
    CHECK((sum - want).cwiseAbs().maxCoeff() <= 1e-12);
  }
  M wrong(4, 1);
  CHECK_THROWS_WITH(add_row_sums<double>(M(5, 3), wrong), Catch::Contains("row sums has shape 4x1, expected 5x1"));
}

TEST_CASE("ReLU and Tanh: finite differences of the activations", "[nn][gradcheck]") {
  Rng rng(12);
  M Z = random_matrix(4, 6, rng), C = random_matrix(4, 6, rng), Y(4, 6), G(4, 6);
  auto relu_loss = [&] {
    Y = Z;
    ReLU::forward<double>(Y);
    return (Y.array() * C.array()).sum();
  };
  relu_loss();
  G = C;
  ReLU::backward<double>(Y, G);
  CHECK(relative_error(G, numerical_gradient<double>(Z, relu_loss)) <= tolerance);
  auto tanh_loss = [&] {
    Y = Z;
    Tanh::forward<double>(Y);
    return (Y.array() * C.array()).sum();
  };
  tanh_loss();
  G = C;
  Tanh::backward<double>(Y, G);
  CHECK(relative_error(G, numerical_gradient<double>(Z, tanh_loss)) <= tolerance);
}

TEST_CASE("Mlp with ReLU: finite differences", "[nn][gradcheck]") {
  Rng rng(2);
  Mlp<double> mlp(5, {7, 6}, 3);
  for (std::size_t l = 0; l < mlp.depth(); ++l) init_pytorch_default(mlp.layer(l), rng);
  M X = random_matrix(5, 8, rng), C = random_matrix(3, 8, rng), dX(5, 8);
  MlpWorkspace<double> ws;
  auto loss = [&] {
    mlp.forward(X, ws);
    return (mlp.output(ws).array() * C.array()).sum();
  };
  loss();
  MutRef<double> dx = dX;
  mlp.backward(X, ws, C, &dx, false);
  CHECK(relative_error(dX, numerical_gradient<double>(X, loss)) <= tolerance);
  check_parameters(mlp, loss, [&] {
    loss();
    mlp.backward(X, ws, C, nullptr);
  });
}

TEST_CASE("Conv2d (kernel 3, stride 2) and MaxPool2d: finite differences", "[nn][gradcheck]") {
  Rng rng(3);
  Conv2d<double> conv({7, 6, 2}, 3, 3, 2);
  init_pytorch_default(conv, rng);
  MaxPool2d<double> pool({7, 6, 2}, 2);
  M X = random_matrix(7 * 6 * 2, 2, rng);
  const M C = random_matrix(conv.output_shape().size(), 2, rng), Cp = random_matrix(pool.output_shape().size(), 2, rng);
  ConvWorkspace<double> ws;
  auto loss = [&] {
    conv.forward(X, ws);
    return (conv.output(ws).array() * C.array()).sum();
  };
  loss();
  M dX(X.rows(), X.cols());
  MutRef<double> dx = dX;
  conv.backward(ws, C, &dx, false);
  CHECK(relative_error(dX, numerical_gradient<double>(X, loss)) <= tolerance);
  check_parameters(conv, loss, [&] {
    loss();
    conv.backward(ws, C, nullptr);
  });

  PoolWorkspace<double> pws;
  auto pool_loss = [&] {
    pool.forward(X, pws);
    return (pool.output(pws).array() * Cp.array()).sum();
  };
  pool_loss();
  pool.backward(pws, Cp, dX);
  CHECK(relative_error(dX, numerical_gradient<double>(X, pool_loss)) <= tolerance);
}

TEST_CASE("Conv2d with the fused ReLU: finite differences, and the backward that matches its forward", "[nn][gradcheck]") {
  Rng rng(5);
  Conv2d<double> conv({9, 8, 3}, 4, 3, 2);
  init_pytorch_default(conv, rng);
  M X = random_matrix(9 * 8 * 3, 3, rng);
  const M C = random_matrix(conv.output_shape().size(), 3, rng);
  ConvWorkspace<double> ws;
  auto loss = [&] {
    conv.forward(X, ws, /*relu=*/true);
    return (conv.output(ws).array() * C.array()).sum();
  };
  loss();
  CHECK((conv.output(ws).array() > 0).count() > 0);
  CHECK((conv.output(ws).array() == 0).count() > 0);  // both sides of the ReLU are exercised
  M dX(X.rows(), X.cols()), dC = C;
  MutRef<double> dx = dX;
  conv.backward_through_relu(ws, dC, &dx, false);
  CHECK(relative_error(dX, numerical_gradient<double>(X, loss)) <= tolerance);
  check_parameters(conv, loss, [&] {
    loss();
    M scratch = C;
    conv.backward_through_relu(ws, scratch, nullptr);
  });
  // the fused forward is the unfused one followed by the ReLU, bit for bit
  ConvWorkspace<double> plain;
  conv.forward(X, plain);
  const M relu = conv.output(plain).cwiseMax(0.0);
  conv.forward(X, ws, true);
  CHECK(conv.output(ws) == relu);
  // a backward that does not match the forward is refused
  M scratch = C;
  CHECK_THROWS_WITH(conv.backward(ws, C, nullptr), Catch::Contains("backward_through_relu"));
  CHECK_THROWS_WITH(conv.backward_through_relu(plain, scratch, nullptr), Catch::Contains("applied no ReLU"));
}

TEST_CASE("Conv2d on selected input columns reads them in place: the results of the gathered copy", "[nn]") {
  Rng rng(6);
  Conv2d<double> conv({9, 8, 3}, 4, 3, 2);
  init_pytorch_default(conv, rng);
  const M X = random_matrix(9 * 8 * 3, 5, rng);
  const std::vector<int> cols = {4, 1, 1, 3};
  M gathered(X.rows(), 4);
  for (int c = 0; c < 4; ++c) gathered.col(c) = X.col(cols[static_cast<std::size_t>(c)]);
  const M C = random_matrix(conv.output_shape().size(), 4, rng);
  ConvWorkspace<double> a, b;
  conv.forward(gathered, a, true);
  conv.forward(X, b, true, cols);
  CHECK(conv.output(b) == conv.output(a));
  M ca = C, cb = C;
  conv.weight().grad.setZero();
  conv.bias().grad.setZero();
  conv.backward_through_relu(a, ca, nullptr);
  const M dW = conv.weight().grad, db = conv.bias().grad;
  conv.weight().grad.setZero();
  conv.bias().grad.setZero();
  conv.backward_through_relu(b, cb, nullptr);
  CHECK(conv.weight().grad == dW);
  CHECK(conv.bias().grad == db);
  const std::vector<int> bad = {0, 5};
  CHECK_THROWS_WITH(conv.forward(X, b, true, bad), Catch::Contains("Conv2d input column = 5"));
}

namespace {
/// Restores the process setting when a test that changes it ends, passed or not.
struct ImplicitConvolutions {
  explicit ImplicitConvolutions(bool on) { set_implicit_convolutions(on); }
  ~ImplicitConvolutions() { set_implicit_convolutions(true); }
};

struct ConvResults {
  M y, dx, dw, db;
};

/// One forward (with the fused ReLU) and backward of `conv` on X against the loss Σ C ⊙ output.
ConvResults run_conv(Conv2d<double>& conv, const M& X, const M& C) {
  ConvWorkspace<double> ws;
  conv.forward(X, ws, /*relu=*/true);
  ConvResults r;
  r.y = conv.output(ws);
  r.dx.resize(X.rows(), X.cols());
  MutRef<double> dx = r.dx;
  conv.weight().grad.setZero();
  conv.bias().grad.setZero();
  M scratch = C;
  conv.backward_through_relu(ws, scratch, &dx);
  r.dw = conv.weight().grad;
  r.db = conv.bias().grad;
  return r;
}

/// The implicit kernels against central differences, and the packed path within rounding of them.
void check_implicit_against_packed(Conv2d<double>& conv, Index n, Rng& rng) {
  init_pytorch_default(conv, rng);
  M X = random_matrix(conv.input_shape().size(), n, rng);
  const M C = random_matrix(conv.output_shape().size(), n, rng);
  const ConvResults implicit = run_conv(conv, X, C);
  CHECK((implicit.y.array() == 0).count() > 0);  // both sides of the ReLU are exercised
  CHECK((implicit.y.array() > 0).count() > 0);
  ConvWorkspace<double> ws;
  auto loss = [&] {
    conv.forward(X, ws, true);
    return (conv.output(ws).array() * C.array()).sum();
  };
  CHECK(relative_error(implicit.dx, numerical_gradient<double>(X, loss)) <= tolerance);
  check_parameters(conv, loss, [&] {
    loss();
    M scratch = C;
    conv.backward_through_relu(ws, scratch, nullptr);
  });
  ImplicitConvolutions packed(false);
  const ConvResults reference = run_conv(conv, X, C);
  CHECK(relative_error(implicit.y, reference.y) <= 1e-13);
  CHECK(relative_error(implicit.dx, reference.dx) <= 1e-13);
  CHECK(relative_error(implicit.dw, reference.dw) <= 1e-13);
  CHECK(relative_error(implicit.db, reference.db) <= 1e-13);
}
}  // namespace

TEST_CASE("Conv2d on the implicit-GEMM kernels: finite differences, and the packed path's results", "[nn][gradcheck]") {
  Rng rng(11);
  SECTION("runs of whole packets (16 = 2 · 8 channels): forward, dW and dX implicit; short tiles at the ends") {
    Conv2d<double> conv({9, 8, 8}, 16, 2, 1);  // 8 × 7 = 56 positions per sample, 3 samples: tiles cross samples
    REQUIRE(conv.implicit_products());
    REQUIRE(conv.implicit_input_gradient());
    check_implicit_against_packed(conv, 3, rng);
  }
  SECTION("runs of 15 values: dW's single-row tiles at each run's end, dX on packed patches") {
    Conv2d<double> conv({7, 9, 5}, 16, 3, 2);
    REQUIRE(conv.implicit_products());
    REQUIRE_FALSE(conv.implicit_input_gradient());
    check_implicit_against_packed(conv, 2, rng);
  }
  SECTION("3 output channels, not a whole packet: the packed path") {
    Conv2d<double> conv({7, 6, 4}, 3, 3, 1);
    REQUIRE_FALSE(conv.implicit_products());
    check_implicit_against_packed(conv, 2, rng);
  }
}

TEST_CASE("Conv2d in float on this CPU's kernel set: the packed path's results on Block-Picking's layers", "[nn]") {
  using F = Matrix<float>;
  Rng rng(13);
  INFO("kernel set: " << simd::isa_name(simd::selected_isa<float>()));
  for (const auto& [shape, oc, k, stride] : {std::tuple{ImageShape{84, 84, 3}, Index{32}, Index{8}, Index{4}},
                                             std::tuple{ImageShape{20, 20, 32}, Index{64}, Index{4}, Index{2}},
                                             std::tuple{ImageShape{9, 9, 64}, Index{64}, Index{3}, Index{1}}}) {
    Conv2d<float> conv(shape, oc, k, stride);
    init_pytorch_default(conv, rng);
    REQUIRE(conv.implicit_products());
    const F X = random_matrix(shape.size(), 5, rng).cast<float>(), C = random_matrix(conv.output_shape().size(), 5, rng).cast<float>();
    auto run = [&] {
      ConvWorkspace<float> ws;
      conv.forward(X, ws, true);
      F y = conv.output(ws), dx(X.rows(), X.cols()), scratch = C;
      MutRef<float> dxr = dx;
      conv.weight().grad.setZero();
      conv.bias().grad.setZero();
      conv.backward_through_relu(ws, scratch, &dxr);
      return std::tuple{y, dx, F(conv.weight().grad), F(conv.bias().grad)};
    };
    const auto [y, dx, dw, db] = run();
    ImplicitConvolutions packed(false);
    const auto [y0, dx0, dw0, db0] = run();
    INFO("layer " << shape.height << "x" << shape.width << "x" << shape.channels << " -> " << oc);
    CHECK(relative_error(M(y.cast<double>()), M(y0.cast<double>())) <= 1e-5);
    CHECK(relative_error(M(dx.cast<double>()), M(dx0.cast<double>())) <= 1e-5);
    CHECK(relative_error(M(dw.cast<double>()), M(dw0.cast<double>())) <= 1e-5);
    CHECK(relative_error(M(db.cast<double>()), M(db0.cast<double>())) <= 1e-5);
  }
}

TEST_CASE("Conv2d's implicit kernels on two threads: the one-thread results (Block-Picking's third layer)", "[nn]") {
  Rng rng(12);
  Conv2d<double> conv({9, 9, 32}, 64, 3, 1);
  init_pytorch_default(conv, rng);
  REQUIRE(conv.implicit_products());
  const M X = random_matrix(conv.input_shape().size(), 24, rng), C = random_matrix(conv.output_shape().size(), 24, rng);
  const ConvResults one = run_conv(conv, X, C);
  set_num_threads(2);
  const ConvResults two = run_conv(conv, X, C);
  set_num_threads(1);
  CHECK(two.y == one.y);    // each column is one thread's, in the same order
  CHECK(two.dx == one.dx);  // each sample's dX too
  CHECK(relative_error(two.dw, one.dw) <= 1e-13);  // the threads' partial sums, added in a fixed order
  CHECK(relative_error(two.db, one.db) <= 1e-13);
}

TEST_CASE("the Minigrid encoder: finite differences for every parameter", "[nn][gradcheck]") {
  Rng rng(4);
  auto enc = ConvEncoder<double>::minigrid();
  for (auto& conv : enc.convolutions()) init_pytorch_default(conv, rng);
  M X = random_matrix(147, 2, rng, 2.0);
  const M C = random_matrix(64, 2, rng);
  ConvEncoderWorkspace<double> ws;
  auto loss = [&] {
    enc.forward(X, ws);
    return (enc.output(ws).array() * C.array()).sum();
  };
  check_parameters(enc, loss, [&] {
    loss();
    enc.backward(ws, C);
  });
}

namespace {
// Checks a recurrent layer over a padded batch of unequal lengths: the loss reads only valid steps, the
// gradient w.r.t. the padded input is zero at padded steps (numerically and analytically), and every
// parameter's gradient matches finite differences.
template <class Layer>
void check_recurrent(Layer& layer, const std::vector<int>& lengths, int threads) {
  set_num_threads(threads);
  Rng rng(5);
  init_recurrent(layer, rng);
  for (auto* p : {&layer.bias_ih(), &layer.bias_hh()}) p->value = random_matrix(p->value.rows(), 1, rng, 0.3);
  const nn::PackedLayout layout(lengths);
  const int T = layout.steps(), B = layout.sequences();
  const Index in = layer.in(), H = layer.hidden();
  M Xpad = random_matrix(in, T * B, rng);
  const M Cpad = random_matrix(H, T * B, rng);
  M X(in, layout.total()), C(H, layout.total());
  nn::pack(layout, Cpad, C);
  RecurrentWorkspace<double> ws;
  auto loss = [&] {
    nn::pack(layout, Xpad, X);
    layer.forward(layout, X, ws);
    return (layer.output(ws).array() * C.array()).sum();
  };
  loss();
  M dX(in, layout.total()), dXpad(in, T * B);
  MutRef<double> dx = dX;
  auto params = parameters_of<double>(layer);
  zero_grad(params);
  layer.backward(layout, X, ws, C, &dx);
  nn::unpack(layout, dX, T, dXpad);
  const M numeric = numerical_gradient<double>(Xpad, loss);
  CHECK(relative_error(dXpad, numeric) <= tolerance);
  for (int t = 0; t < T; ++t)
    for (int b = 0; b < B; ++b)
      if (t >= lengths[static_cast<std::size_t>(b)]) {
        CHECK(dXpad.col(t * B + b).isZero(0.0));
        CHECK(numeric.col(t * B + b).isZero(0.0));
      }
  for (auto& ref : params) {
    const M grad = ref.parameter->grad;
    INFO("parameter " << ref.name << " with " << threads << " thread(s)");
    CHECK(relative_error(grad, numerical_gradient<double>(ref.parameter->value, loss)) <= tolerance);
  }
  set_num_threads(1);
}
}  // namespace

TEST_CASE("LSTM: finite differences over 7 steps, unequal lengths, padded steps get zero gradient", "[nn][gradcheck]") {
  Lstm<double> lstm(3, 4);
  check_recurrent(lstm, {7, 5, 2, 7, 1}, 1);
  check_recurrent(lstm, {7, 5, 2, 7, 1}, 2);
}

TEST_CASE("GRU: finite differences over 7 steps, unequal lengths, padded steps get zero gradient", "[nn][gradcheck]") {
  Gru<double> gru(3, 4);
  check_recurrent(gru, {7, 5, 2, 7, 1}, 1);
  check_recurrent(gru, {7, 5, 2, 7, 1}, 2);
}

TEST_CASE("squashed-Gaussian head: finite differences w.r.t. mean and log-std", "[nn][gradcheck]") {
  Rng rng(6);
  M mean = random_matrix(2, 6, rng), log_std = random_matrix(2, 6, rng, 0.5);
  log_std(0, 0) = 2.5;  // clamped: zero gradient on both sides
  const M c1 = random_matrix(2, 6, rng), c2 = random_matrix(1, 6, rng), c3 = random_matrix(2, 6, rng);
  SquashedGaussian<double> head;
  head.sample_noise(2, 6, rng);
  head.epsilon(0, 0) = 0.1;  // keeps the clamped entry's tanh unsaturated, where finite differences are accurate
  auto loss = [&] {
    head.forward(mean, log_std);
    return (head.action.array() * c1.array()).sum() + (head.log_prob.array() * c2.array()).sum() +
           (head.deterministic.array() * c3.array()).sum();
  };
  loss();
  M dm(2, 6), dl(2, 6);
  head.backward(mean, log_std, c1, c2, c3, dm, dl);
  CHECK(relative_error(dm, numerical_gradient<double>(mean, loss)) <= tolerance);
  CHECK(relative_error(dl, numerical_gradient<double>(log_std, loss)) <= tolerance);
  CHECK(dl(0, 0) == 0.0);
}

TEST_CASE("categorical head: finite differences w.r.t. the logits", "[nn][gradcheck]") {
  Rng rng(7);
  M logits = random_matrix(4, 6, rng, 2.0);
  const M c1 = random_matrix(4, 6, rng), c2 = random_matrix(4, 6, rng);
  Categorical<double> head;
  auto loss = [&] {
    head.forward(logits);
    return (head.probs.array() * c1.array()).sum() + (head.log_probs.array() * c2.array()).sum();
  };
  loss();
  M dz(4, 6);
  head.backward(c1, c2, dz);
  CHECK(relative_error(dz, numerical_gradient<double>(logits, loss)) <= tolerance);
}

TEST_CASE("single-step acting equals the sequence forward pass", "[nn][memory]") {
  Rng rng(8);
  for (int kind = 0; kind < 2; ++kind) {
    Lstm<double> lstm(3, 4);
    Gru<double> gru(3, 4);
    init_recurrent(lstm, rng);
    init_recurrent(gru, rng);
    const nn::PackedLayout layout(std::vector<int>{6});
    const M X = random_matrix(3, 6, rng);
    RecurrentWorkspace<double> ws;
    RecurrentState<double> state;
    state.reset(4, 1);
    M scratch;
    for (int t = 0; t < 6; ++t) {
      if (kind == 0) lstm.step(X.col(t), state, scratch);
      else gru.step(X.col(t), state, scratch);
    }
    if (kind == 0) lstm.forward(layout, X, ws);
    else gru.forward(layout, X, ws);
    CHECK((state.h - ws.hidden.col(5)).cwiseAbs().maxCoeff() <= 1e-12);
  }
}
