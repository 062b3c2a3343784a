// One full update against PyTorch (tools/make_update_fixtures.py): losses, the α statistic and every parameter
// of actor, critic and target critic after the update, for COSIL discrete, COSIL continuous and recurrent SAC.
#include <catch2/catch.hpp>

#include "cosil/learner/learner.hpp"
#include "cosil/replay/episode_replay.hpp"
#include "support/fixture.hpp"

using namespace cosil;

namespace {
LearnerConfig tiny_config(bool cosil) {
  LearnerConfig c;  // the generator's constants
  c.gamma = 0.9;
  c.tau = 0.005;
  c.actor_lr = c.critic_lr = 1e-2;
  c.alpha_lr = 1e-2;
  c.target_divergence = 0.3;
  if (!cosil) c.target_entropy = -1.0;
  c.mlp_hidden = 5;
  c.observation_embedding = 3;
  c.action_embedding = 2;
  c.critic_shortcut = 3;
  return c;
}

template <class S>
void load(const nn::ParameterList<S>& list, const test::Fixture& fx, const std::string& stage, const std::string& rename_from = "",
          const std::string& rename_to = "") {
  for (const auto& ref : list) {
    std::string name = ref.name;
    if (!rename_from.empty() && name.rfind(rename_from, 0) == 0) name = rename_to + name.substr(rename_from.size());
    INFO("parameter " << ref.name);
    const auto m = fx.get<S>(stage + "." + name);
    REQUIRE(m.rows() == ref.parameter->value.rows());
    REQUIRE(m.cols() == ref.parameter->value.cols());
    ref.parameter->value = m;
  }
}

template <class S>
void compare(const nn::ParameterList<S>& list, const test::Fixture& fx, double tol) {
  for (const auto& ref : list) {
    INFO("parameter " << ref.name);
    CHECK(test::max_error(ref.parameter->value, fx["after." + ref.name]) <= tol);
  }
}

template <class Agent, class S = typename Agent::Scalar>
void check_update(const std::string& name) {
  constexpr bool discrete = Agent::discrete;
  const test::Fixture fx(name);
  Agent agent(ObservationShape{2, {}}, tiny_config(Agent::is_cosil), 0);
  load(agent.actor_parameters(), fx, "before");
  load(agent.critic_parameters(), fx, "before");
  load(agent.target_parameters(), fx, "before", "critic_target", "critic");
  agent.set_alpha(std::exp(fx["before.log_alpha"](0, 0)));
  using Replay = EpisodeReplay<ObservationSpace<float, 2>, typename Agent::Space>;
  Replay replay(100);
  std::vector<Eigen::MatrixXd> noise;
  for (int e = 0; e < 2; ++e) {
    const std::string p = "episode" + std::to_string(e) + ".";
    const auto o = fx[p + "o"], r = fx[p + "r"], d = fx[p + "d"];
    const int T = static_cast<int>(r.rows());  // r and d are stored one value per row
    auto action = [&](const std::string& key, int t) {
      typename Agent::Action a{};
      if constexpr (discrete) a = static_cast<int>(fx[p + key + "_idx"](t, 0));
      else a[0] = static_cast<float>(fx[p + key](t, 0));
      return a;
    };
    typename Replay::EpisodeT ep;
    ep.begin({static_cast<float>(o(0, 0)), static_cast<float>(o(0, 1))}, action("mu", 0));
    for (int t = 0; t < T; ++t)
      ep.record(action("a", t), r(t, 0), d(t, 0) > 0.5, {static_cast<float>(o(t + 1, 0)), static_cast<float>(o(t + 1, 1))}, action("mu", t + 1));
    replay.add(ep);
    if (!discrete) noise.push_back(fx[p + "eps"]);
  }
  EpisodeBatch<S> batch;
  replay.pack_episodes({0, 1}, batch);
  nn::Matrix<S> eps(1, batch.observation_slots);
  if (!discrete)
    for (int rank = 0; rank < 2; ++rank)
      for (int k = 0; k < batch.layout.sorted_length(rank); ++k)
        eps(0, batch.layout.column(k, rank)) = static_cast<S>(noise[static_cast<std::size_t>(batch.layout.original(rank))](k, 0));
  const UpdateStats stats = agent.update(batch, discrete ? nullptr : &eps);
  const double tol = sizeof(S) == 4 ? 1e-5 : 1e-10;
  CHECK(stats.critic_loss == Approx(fx["critic_loss"](0, 0)).epsilon(tol));
  CHECK(stats.actor_loss == Approx(fx["actor_loss"](0, 0)).epsilon(tol));
  CHECK(stats.regulariser == Approx(fx["statistic"](0, 0)).epsilon(tol));
  CHECK(std::log(agent.alpha()) == Approx(fx["after.log_alpha"](0, 0)).epsilon(tol));
  compare(agent.actor_parameters(), fx, tol);
  compare(agent.critic_parameters(), fx, tol);
  compare(agent.target_parameters(), fx, tol);
}
}  // namespace

TEST_CASE("one COSIL update (discrete, cross-entropy) matches PyTorch", "[learner][fixture]") {
  check_update<Learner<CrossEntropy, Discrete<3>, memory::Lstm<4>, double>>("update_cosil_discrete");
  check_update<Learner<CrossEntropy, Discrete<3>, memory::Lstm<4>, float>>("update_cosil_discrete");
}

TEST_CASE("one COSIL update (continuous, squared distance) matches PyTorch", "[learner][fixture]") {
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, double>>("update_cosil_continuous");
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, float>>("update_cosil_continuous");
}

TEST_CASE("one recurrent SAC update (continuous) matches PyTorch", "[learner][fixture]") {
  check_update<Learner<Entropy, Box<1>, memory::Lstm<4>, double>>("update_sac_continuous");
  check_update<Learner<Entropy, Box<1>, memory::Lstm<4>, float>>("update_sac_continuous");
}
