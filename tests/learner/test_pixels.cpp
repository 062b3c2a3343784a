// The learners' pixel path (Block-Picking's 84×84×3 observations, docs/algorithms.md §3.1–§3.3): the actor and the
// critic built around the pixel CNN (whose own forward and backward match PyTorch, tests/nn/test_fixtures.cpp),
// checked against central finite differences in double — every tensor's gradient on a sample of its entries, and
// the critic's action gradient through the joined shortcut [CNN(o), ReLU(Linear(|A| → e_a))(a)]; the deployed
// Policy reads a pixel actor back and acts as the learner does.
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>

#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/nn/gradcheck.hpp"

using namespace cosil;

namespace {
using Pixels = ObservationSpace<float, 84, 84, 3>;
constexpr int A = 4;

LearnerConfig small_config() {
  LearnerConfig c;
  c.memory_hidden = 4;
  c.mlp_hidden = 5;
  c.action_embedding = 3;
  c.observation_embedding = 6;
  return c;
}
/// Images with a block-like structure (positive heights, a few distinct values and a broadcast channel) plus a
/// little noise, so that every ReLU sees both signs.
Eigen::MatrixXd images(int n, Rng& rng) {
  Eigen::MatrixXd X(84 * 84 * 3, n);
  for (int c = 0; c < n; ++c)
    for (int i = 0; i < 84; ++i)
      for (int j = 0; j < 84; ++j) {
        const bool block = std::abs(i - 42 - 5 * c) < 6 && std::abs(j - 30) < 6;
        X((i * 84 + j) * 3 + 0, c) = (block ? 0.05 : 0.0) + 0.01 * rng.uniform();
        X((i * 84 + j) * 3 + 1, c) = c % 2;
        X((i * 84 + j) * 3 + 2, c) = 0.2 * rng.uniform();
      }
  return X;
}

/// For every parameter tensor of `list`: the analytic gradient against central differences of `loss` on `samples`
/// entries spread over the tensor.
void check_gradients(const nn::ParameterList<double>& list, const std::function<double()>& loss, int samples = 6) {
  int checked = 0;
  for (const auto& ref : list) {
    auto& p = *ref.parameter;
    const long n = p.value.size();
    for (int s = 0; s < std::min<long>(samples, n); ++s) {
      const long k = (s * 7919L + 13) % n;
      double& x = p.value.data()[k];
      const double saved = x, h = 1e-6;
      x = saved + h;
      const double up = loss();
      x = saved - h;
      const double down = loss();
      x = saved;
      const double numeric = (up - down) / (2 * h), analytic = p.grad.data()[k];
      INFO(ref.name << "[" << k << "]: analytic " << analytic << ", numeric " << numeric);
      CHECK(std::abs(analytic - numeric) <= 1e-6 + 1e-4 * std::abs(numeric));
      ++checked;
    }
  }
  CHECK(checked > 30);
}
}  // namespace

TEST_CASE("pixel actor: gradients of every tensor match central differences", "[learner][pixels]") {
  const ObservationShape shape = ObservationShape::of<Pixels>();
  REQUIRE(shape.image == nn::ImageShape{84, 84, 3});
  const LearnerConfig cfg = small_config();
  Rng rng(1);
  using Rnn = nn::Lstm<double>;
  Actor<double, Rnn> actor(shape, A, 2 * A, cfg, rng);
  const auto params = nn::parameters_of<double>(actor, "actor");
  nn::PackedLayout layout;
  layout.assign(std::vector<int>{3, 2});
  const int n = layout.total();
  const Eigen::MatrixXd obs = images(n, rng), prev = Eigen::MatrixXd::Random(A, n) * 0.5, weights = Eigen::MatrixXd::Random(2 * A, n);
  ActorWorkspace<double, Rnn> ws;
  const auto loss = [&] {
    actor.forward(layout, prev, obs, ws);
    return (actor.output(ws).array() * weights.array()).sum();
  };
  loss();
  nn::zero_grad(params);
  nn::reserve_cols(ws.d_out, 2 * A, n);
  ws.d_out.leftCols(n) = weights;
  actor.backward(layout, prev, obs, ws);
  check_gradients(params, loss);
  // the pixel CNNs are the shortcut's and the memory branch's, each of the spec's width
  bool shortcut_cnn = false, memory_cnn = false;
  for (const auto& ref : params) {
    shortcut_cnn = shortcut_cnn || ref.name == "actor.shortcut.conv0.weight";
    memory_cnn = memory_cnn || ref.name == "actor.history.observation_embedder.linear.weight";
  }
  CHECK(shortcut_cnn);
  CHECK(memory_cnn);
  CHECK(actor.head_width() == cfg.memory_hidden + cfg.observation_embedding);
}

TEST_CASE("pixel critic: parameter and action gradients through [CNN(o), ReLU(Linear(a))] match central differences",
          "[learner][pixels]") {
  const ObservationShape shape = ObservationShape::of<Pixels>();
  const LearnerConfig cfg = small_config();
  Rng rng(2);
  using Rnn = nn::Lstm<double>;
  Critic<double, Rnn> critic(shape, A, /*discrete=*/false, cfg, rng);
  const auto params = nn::parameters_of<double>(critic, "critic");
  bool action_branch = false;
  for (const auto& ref : params) action_branch = action_branch || ref.name == "critic.shortcut.action.0.weight";
  CHECK(action_branch);
  nn::PackedLayout layout;
  layout.assign(std::vector<int>{3, 2});
  const int n = layout.total();
  const Eigen::MatrixXd obs = images(n, rng), prev = Eigen::MatrixXd::Random(A, n) * 0.5;
  const std::vector<int> cols{0, 1, 3};
  Eigen::MatrixXd actions = Eigen::MatrixXd::Random(A, 3) * 0.8;
  const Eigen::MatrixXd w1 = Eigen::MatrixXd::Random(1, 3), w2 = Eigen::MatrixXd::Random(1, 3);
  CriticWorkspace<double, Rnn> ws;
  const auto loss = [&] {
    critic.forward_history(layout, prev, obs, ws);
    critic.forward_heads(obs, cols, &actions, ws);
    return (critic.q_output(ws, 0).array() * w1.array()).sum() + (critic.q_output(ws, 1).array() * w2.array()).sum();
  };
  loss();
  nn::zero_grad(params);
  ws.dq[0] = w1;
  ws.dq[1] = w2;
  critic.backward(layout, prev, obs, cols, ws);
  check_gradients(params, loss);
  // ∂L/∂a (the actor update's path into the critic)
  loss();
  ws.dq[0] = w1;
  ws.dq[1] = w2;
  const Eigen::MatrixXd analytic = critic.action_gradient(ws, 3);
  const Eigen::MatrixXd numeric = nn::numerical_gradient(actions, loss);
  INFO("analytic\n" << analytic << "\nnumeric\n" << numeric);
  CHECK(nn::relative_error(analytic, numeric) < 1e-6);
  CHECK(analytic.norm() > 0);
}

TEST_CASE("a pixel policy is deployed by cosil::Policy and acts as the learner does", "[learner][pixels]") {
  using L = Learner<SquaredDistance, Box<A>, memory::Lstm<8>>;
  LearnerConfig cfg;
  cfg.observation_embedding = 16;
  cfg.action_embedding = 4;
  cfg.mlp_hidden = 8;
  L learner(ObservationShape::of<Pixels>(), cfg, 3);
  const auto path = std::filesystem::temp_directory_path() / "cosil_test_pixel_policy.cosil";
  learner.save_policy(path);
  auto policy = Policy<Box<A>, memory::Lstm<8>>::load<Pixels>(path);
  std::filesystem::remove(path);
  Rng rng(4), r1(5);
  auto state = learner.initial_state();
  for (int t = 0; t < 3; ++t) {
    const Eigen::MatrixXd x = images(1, rng);
    std::vector<float> o(static_cast<std::size_t>(x.rows()));
    for (long k = 0; k < x.rows(); ++k) o[static_cast<std::size_t>(k)] = static_cast<float>(x(k, 0));
    const auto mine = learner.act(state, o, /*deterministic=*/true, r1);
    const auto deployed = policy.step(o);
    for (int j = 0; j < A; ++j) CHECK(deployed[static_cast<std::size_t>(j)] == Approx(mine[static_cast<std::size_t>(j)]).margin(1e-6));
  }
  // an image of another size is refused by name
  CHECK_THROWS_WITH((L(ObservationShape::of<ObservationSpace<float, 32, 32, 3>>(), cfg, 3)), Catch::Contains("84x84x3"));
}

TEST_CASE("an image encoder with extra inputs refuses forward and backward: its path is forward_columns", "[learner][pixels]") {
  const ObservationShape shape = ObservationShape::of<Pixels>();
  Rng rng(5);
  ObservationEncoder<float> encoder(shape, 8, rng, /*extra_inputs=*/4, /*extra_width=*/3);
  EncoderWorkspace<float> ws;
  const nn::Matrix<float> x = nn::Matrix<float>::Zero(encoder.in(), 2);
  CHECK_THROWS_WITH(encoder.forward(x, ws), Catch::Contains("extra inputs = 4") && Catch::Contains("forward_columns"));
  const nn::Matrix<float> d = nn::Matrix<float>::Zero(encoder.out(), 2);
  CHECK_THROWS_WITH(encoder.backward(x, ws, d), Catch::Contains("backward_columns"));
  ObservationEncoder<float> plain(shape, 8, rng);  // without extra inputs, forward is its path
  const nn::Matrix<float> images = nn::Matrix<float>::Zero(plain.in(), 2);
  CHECK_NOTHROW(plain.forward(images, ws));
  CHECK(plain.output(ws).rows() == plain.out());
}
