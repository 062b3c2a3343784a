// One full update against PyTorch (tools/make_update_fixtures.py): losses, the α statistic and every parameter
// of every network after the update, for COSIL (cross-entropy, KL, total variation; squared distance, also in the
// released code's form; Markovian), recurrent SAC and SAC-D, recurrent and Markovian TD3, DAgger, and BC+SAC,
// BC2SAC (its BC phase) and ADV-Off (discrete and continuous), and the asymmetric critic (COSIL, SAC-D, TD3), whose
// fixtures carry the true state's features ("episodeK.s"); recurrent PPO and ADV-On (several epochs on one rollout);
// COSIL with the pixel networks (Block-Picking's CNNs, at the end of this file).
#include <catch2/catch.hpp>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/learner/td3.hpp"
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
  c.bc_weight = 0.3;  // the generator's BC_WEIGHT, ADVISOR_ALPHA
  c.advisor_alpha = 2.0;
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

/// The fixture's two episodes, packed as one batch; `noise` gets the per-slot standard-normal draws (continuous).
template <class Space, class S>
void fixture_batch(const test::Fixture& fx, EpisodeBatch<S>& batch, nn::Matrix<S>& noise) {
  constexpr bool discrete = Space::is_discrete;
  using Replay = EpisodeReplay<ObservationSpace<float, 2>, Space>;
  Replay replay(100);
  std::vector<Eigen::MatrixXd> draws;
  for (int e = 0; e < 2; ++e) {
    const std::string p = "episode" + std::to_string(e) + ".";
    const auto o = fx[p + "o"], r = fx[p + "r"], d = fx[p + "d"];
    const int T = static_cast<int>(r.rows());  // r and d are stored one value per row
    auto action = [&](const std::string& key, int t) {
      typename Space::Action a{};
      if constexpr (discrete) a = static_cast<int>(fx[p + key + "_idx"](t, 0));
      else a[0] = static_cast<float>(fx[p + key](t, 0));
      return a;
    };
    typename Replay::EpisodeT ep;
    auto state = [&](int k) {  // the asymmetric critic's features, when the fixture has them
      if (!fx.has(p + "s")) return;
      const auto s = fx[p + "s"];
      ep.record_state(std::array<float, 3>{static_cast<float>(s(k, 0)), static_cast<float>(s(k, 1)), static_cast<float>(s(k, 2))});
    };
    ep.begin({static_cast<float>(o(0, 0)), static_cast<float>(o(0, 1))}, action("mu", 0));
    state(0);
    for (int t = 0; t < T; ++t) {
      ep.record(action("a", t), r(t, 0), d(t, 0) > 0.5, {static_cast<float>(o(t + 1, 0)), static_cast<float>(o(t + 1, 1))}, action("mu", t + 1));
      if constexpr (!discrete)  // the on-policy cases' pre-squash samples u_t (a_t = tanh(u_t))
        if (fx.has(p + "u")) ep.record_behaviour(Eigen::Matrix<double, 1, 1>{fx[p + "u"](t, 0)});
      state(t + 1);
    }
    replay.add(ep);
    if (!discrete) draws.push_back(fx[p + "eps"]);
  }
  replay.pack_episodes({0, 1}, batch);
  noise.setZero(1, batch.observation_slots);
  if (!discrete)
    for (int rank = 0; rank < 2; ++rank)
      for (int k = 0; k < batch.layout.sorted_length(rank); ++k)
        noise(0, batch.layout.column(k, rank)) = static_cast<S>(draws[static_cast<std::size_t>(batch.layout.original(rank))](k, 0));
}

/// The networks' shapes for a fixture: 2 observation floats, and the 3 state features of the asymmetric cases.
inline ObservationShape fixture_shape(const test::Fixture& fx) { return ObservationShape{2, {}, fx.has("episode0.s") ? 3 : 0}; }
inline LearnerConfig fixture_config(const test::Fixture& fx, bool cosil) {
  LearnerConfig c = tiny_config(cosil);
  if (fx.has("episode0.s")) c.critic_input = CriticInput::history_and_state;
  return c;
}

template <class S>
double tolerance() {
  return sizeof(S) == 4 ? 1e-5 : 1e-10;
}

template <class Agent, class S = typename Agent::Scalar>
void check_update(const std::string& name, DivergenceForm form = DivergenceForm::paper) {
  constexpr bool discrete = Agent::discrete;
  const test::Fixture fx(name);
  LearnerConfig config = fixture_config(fx, Agent::is_cosil);
  config.divergence_form = form;
  Agent agent(fixture_shape(fx), config, 0);
  CHECK(agent.critic_state_size() == fixture_shape(fx).state_size);
  load(agent.actor_parameters(), fx, "before");
  load(agent.auxiliary_parameters(), fx, "before");
  load(agent.critic_parameters(), fx, "before");
  load(agent.target_parameters(), fx, "before", "critic_target", "critic");
  agent.set_alpha(std::exp(fx["before.log_alpha"](0, 0)));
  EpisodeBatch<S> batch;
  nn::Matrix<S> eps;
  fixture_batch<typename Agent::Space>(fx, batch, eps);
  const Statistics stats = agent.update(batch, discrete ? nullptr : &eps);
  const double tol = tolerance<S>();
  CHECK(stats["critic_loss"] == Approx(fx["critic_loss"](0, 0)).epsilon(tol));
  CHECK(stats["actor_loss"] == Approx(fx["actor_loss"](0, 0)).epsilon(tol));
  // the fixture's statistic is ⟨R⟩: ⟨D⟩ for COSIL, ⟨log π⟩ = −⟨H⟩ for SAC
  if constexpr (Agent::is_cosil) CHECK(stats["divergence"] == Approx(fx["statistic"](0, 0)).epsilon(tol));
  else CHECK(-stats["entropy"] == Approx(fx["statistic"](0, 0)).epsilon(tol));
  CHECK(std::log(agent.alpha()) == Approx(fx["after.log_alpha"](0, 0)).epsilon(tol));
  if constexpr (Agent::is_hybrid) CHECK(stats["imitation"] == Approx(fx["imitation"](0, 0)).epsilon(tol));
  if constexpr (Agent::has_auxiliary_head) {
    CHECK(stats["auxiliary_imitation"] == Approx(fx["auxiliary_imitation"](0, 0)).epsilon(tol));
    CHECK(stats["advisor_weight"] == Approx(fx["advisor_weight"](0, 0)).epsilon(tol));
    REQUIRE(agent.auxiliary_parameters().size() == 6);
  }
  compare(agent.actor_parameters(), fx, tol);
  compare(agent.auxiliary_parameters(), fx, tol);
  compare(agent.critic_parameters(), fx, tol);
  compare(agent.target_parameters(), fx, tol);
}

template <class Agent, class S = typename Agent::Scalar>
void check_td3(const std::string& name) {
  const test::Fixture fx(name);
  Agent agent(fixture_shape(fx), fixture_config(fx, false), 0);
  CHECK(agent.critic_state_size() == fixture_shape(fx).state_size);
  load(agent.actor_parameters(), fx, "before");
  load(agent.critic_parameters(), fx, "before");
  load(agent.actor_target_parameters(), fx, "before", "actor_target", "actor");
  load(agent.critic_target_parameters(), fx, "before", "critic_target", "critic");
  EpisodeBatch<S> batch;
  nn::Matrix<S> z;
  fixture_batch<typename Agent::Space>(fx, batch, z);
  const Statistics stats = agent.update(batch, &z);
  const double tol = tolerance<S>();
  // relative, or absolute for values near 0 (TD3's losses are means of Q values that can be ≈ 0.03)
  CHECK(stats["critic_loss"] == Approx(fx["critic_loss"](0, 0)).epsilon(tol).margin(tol));
  CHECK(stats["actor_loss"] == Approx(fx["actor_loss"](0, 0)).epsilon(tol).margin(tol));
  CHECK(stats["q"] == Approx(fx["q"](0, 0)).epsilon(tol).margin(tol));
  compare(agent.actor_parameters(), fx, tol);
  compare(agent.critic_parameters(), fx, tol);
  compare(agent.actor_target_parameters(), fx, tol);
  compare(agent.critic_target_parameters(), fx, tol);
}

template <class Agent, class S = typename Agent::Scalar>
void check_dagger(const std::string& name) {
  const test::Fixture fx(name);
  Agent agent(ObservationShape{2, {}}, tiny_config(true), 0);
  load(agent.actor_parameters(), fx, "before");
  EpisodeBatch<S> batch;
  nn::Matrix<S> unused;
  fixture_batch<typename Agent::Space>(fx, batch, unused);
  const Statistics stats = agent.update(batch);
  const double tol = tolerance<S>();
  CHECK(stats["bc_loss"] == Approx(fx["bc_loss"](0, 0)).epsilon(tol));
  compare(agent.actor_parameters(), fx, tol);
}

/// PPO: the generator's settings (PPO_LAMBDA, PPO_EPOCHS, one minibatch, PPO_CLIP, PPO_VF, PPO_ENT, PPO_MAX_NORM).
template <class Agent, class S = typename Agent::Scalar>
void check_ppo(const std::string& name) {
  const test::Fixture fx(name);
  LearnerConfig c = tiny_config(false);
  c.gae_lambda = 0.8;
  c.ppo_epochs = 3;
  c.ppo_minibatches = 1;
  c.ppo_clip = 0.2;
  c.value_loss_coef = 0.5;
  c.entropy_coef = 0.05;
  c.max_grad_norm = 0.3;
  Agent agent(ObservationShape{2, {}}, c, 0);
  load(agent.actor_parameters(), fx, "before");
  load(agent.value_parameters(), fx, "before");
  load(agent.auxiliary_parameters(), fx, "before");
  REQUIRE(agent.auxiliary_parameters().size() == (Agent::imitates ? 6u : 0u));
  EpisodeBatch<S> batch;
  nn::Matrix<S> unused;
  fixture_batch<typename Agent::Space>(fx, batch, unused);
  const Statistics stats = agent.update(batch);
  const double tol = tolerance<S>();
  REQUIRE(stats.size() == static_cast<int>(Agent::statistic_names.size()));
  for (const char* key : Agent::statistic_names) {
    INFO(key);
    CHECK(stats[key] == Approx(fx[key](0, 0)).epsilon(tol).margin(tol));
  }
  CHECK(fx["clip_fraction"](0, 0) > 0);  // the fixture reaches the clipped region
  compare(agent.actor_parameters(), fx, tol);
  compare(agent.auxiliary_parameters(), fx, tol);
  compare(agent.value_parameters(), fx, tol);
}
}  // namespace

TEST_CASE("one recurrent PPO update (3 epochs on a rollout) matches PyTorch, discrete and continuous", "[learner][fixture][ppo]") {
  check_ppo<Ppo<Discrete<3>, memory::Lstm<4>, double>>("update_ppo_discrete");
  check_ppo<Ppo<Discrete<3>, memory::Lstm<4>, float>>("update_ppo_discrete");
  check_ppo<Ppo<Box<1>, memory::Lstm<4>, double>>("update_ppo_continuous");
  check_ppo<Ppo<Box<1>, memory::Lstm<4>, float>>("update_ppo_continuous");
}

TEST_CASE("one ADV-On update (PPO-ADVISOR, 3 epochs) matches PyTorch, discrete and continuous", "[learner][fixture][ppo][adv-on]") {
  check_ppo<AdvOn<CrossEntropy, Discrete<3>, memory::Lstm<4>, double>>("update_adv_on_discrete");
  check_ppo<AdvOn<CrossEntropy, Discrete<3>, memory::Lstm<4>, float>>("update_adv_on_discrete");
  check_ppo<AdvOn<SquaredDistance, Box<1>, memory::Lstm<4>, double>>("update_adv_on_continuous");
  check_ppo<AdvOn<SquaredDistance, Box<1>, memory::Lstm<4>, float>>("update_adv_on_continuous");
}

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

TEST_CASE("one SAC-D update (discrete SAC) matches PyTorch", "[learner][fixture]") {
  check_update<Learner<Entropy, Discrete<3>, memory::Lstm<4>, double>>("update_sac_discrete");
  check_update<Learner<Entropy, Discrete<3>, memory::Lstm<4>, float>>("update_sac_discrete");
}

TEST_CASE("one COSIL update with the KL and total-variation divergences matches PyTorch", "[learner][fixture][divergence]") {
  check_update<Learner<Kl, Discrete<3>, memory::Lstm<4>, double>>("update_cosil_discrete_kl");
  check_update<Learner<Kl, Discrete<3>, memory::Lstm<4>, float>>("update_cosil_discrete_kl");
  check_update<Learner<TotalVariation, Discrete<3>, memory::Lstm<4>, double>>("update_cosil_discrete_tv");
  check_update<Learner<TotalVariation, Discrete<3>, memory::Lstm<4>, float>>("update_cosil_discrete_tv");
}

TEST_CASE("one Markovian COSIL update (memory::None) matches PyTorch", "[learner][fixture][markov]") {
  check_update<Learner<SquaredDistance, Box<1>, memory::None, double>>("update_cosil_continuous_markov");
  check_update<Learner<SquaredDistance, Box<1>, memory::None, float>>("update_cosil_continuous_markov");
}

TEST_CASE("one recurrent TD3 update matches PyTorch", "[learner][fixture][td3]") {
  check_td3<Td3<Box<1>, memory::Lstm<4>, double>>("update_td3");
  check_td3<Td3<Box<1>, memory::Lstm<4>, float>>("update_td3");
}

TEST_CASE("one Markovian TD3 update matches PyTorch", "[learner][fixture][td3][markov]") {
  check_td3<Td3<Box<1>, memory::None, double>>("update_td3_markov");
  check_td3<Td3<Box<1>, memory::None, float>>("update_td3_markov");
}

TEST_CASE("one DAgger update matches PyTorch (discrete and continuous)", "[learner][fixture][dagger]") {
  check_dagger<Dagger<CrossEntropy, Discrete<3>, memory::Lstm<4>, double>>("update_dagger_discrete");
  check_dagger<Dagger<CrossEntropy, Discrete<3>, memory::Lstm<4>, float>>("update_dagger_discrete");
  check_dagger<Dagger<SquaredDistance, Box<1>, memory::Lstm<4>, double>>("update_dagger_continuous");
  check_dagger<Dagger<SquaredDistance, Box<1>, memory::Lstm<4>, float>>("update_dagger_continuous");
}

TEST_CASE("one continuous COSIL update in the released code's form matches PyTorch", "[learner][fixture][reference]") {
  // +α·D in the critic target and D on the pre-tanh mean (docs/algorithms.md §2.3)
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, double>>("update_cosil_continuous_reference", DivergenceForm::reference);
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, float>>("update_cosil_continuous_reference", DivergenceForm::reference);
}

TEST_CASE("one BC+SAC update matches PyTorch (discrete and continuous)", "[learner][fixture][hybrid]") {
  check_update<Learner<BcPlusSac<CrossEntropy>, Discrete<3>, memory::Lstm<4>, double>>("update_bc_sac_discrete");
  check_update<Learner<BcPlusSac<CrossEntropy>, Discrete<3>, memory::Lstm<4>, float>>("update_bc_sac_discrete");
  check_update<Learner<BcPlusSac<SquaredDistance>, Box<1>, memory::Lstm<4>, double>>("update_bc_sac_continuous");
  check_update<Learner<BcPlusSac<SquaredDistance>, Box<1>, memory::Lstm<4>, float>>("update_bc_sac_continuous");
}

TEST_CASE("one BC2SAC update in its BC phase matches PyTorch: pure BC actor, SAC critic, alpha frozen", "[learner][fixture][hybrid]") {
  check_update<Learner<BcThenSac<CrossEntropy>, Discrete<3>, memory::Lstm<4>, double>>("update_bc2sac_discrete");
  check_update<Learner<BcThenSac<CrossEntropy>, Discrete<3>, memory::Lstm<4>, float>>("update_bc2sac_discrete");
  check_update<Learner<BcThenSac<SquaredDistance>, Box<1>, memory::Lstm<4>, double>>("update_bc2sac_continuous");
  check_update<Learner<BcThenSac<SquaredDistance>, Box<1>, memory::Lstm<4>, float>>("update_bc2sac_continuous");
}

TEST_CASE("one ADV-Off update matches PyTorch, auxiliary head included (discrete and continuous)", "[learner][fixture][hybrid]") {
  check_update<Learner<Advisor<CrossEntropy>, Discrete<3>, memory::Lstm<4>, double>>("update_adv_off_discrete");
  check_update<Learner<Advisor<CrossEntropy>, Discrete<3>, memory::Lstm<4>, float>>("update_adv_off_discrete");
  check_update<Learner<Advisor<SquaredDistance>, Box<1>, memory::Lstm<4>, double>>("update_adv_off_continuous");
  check_update<Learner<Advisor<SquaredDistance>, Box<1>, memory::Lstm<4>, float>>("update_adv_off_continuous");
}

TEST_CASE("one update with an asymmetric critic (history and true state) matches PyTorch", "[learner][fixture][asymmetric]") {
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, double>>("update_cosil_continuous_asymmetric");
  check_update<Learner<SquaredDistance, Box<1>, memory::Lstm<4>, float>>("update_cosil_continuous_asymmetric");
  check_update<Learner<Entropy, Discrete<3>, memory::Lstm<4>, double>>("update_sac_discrete_asymmetric");
  check_update<Learner<Entropy, Discrete<3>, memory::Lstm<4>, float>>("update_sac_discrete_asymmetric");
  check_td3<Td3<Box<1>, memory::Lstm<4>, double>>("update_td3_asymmetric");
  check_td3<Td3<Box<1>, memory::Lstm<4>, float>>("update_td3_asymmetric");
}

// ---- the pixel learner: Block-Picking's CNNs (84 × 84 × 3), COSIL continuous, in double -----------------------------
// Neither the ~340,000 CNN parameters nor the images are stored: both sides compute them from the generator's exact
// formulas (tools/make_update_fixtures.py formula_parameter / formula_image: integer arithmetic, one correctly
// rounded division and square root), and the fixture holds each tensor after the update whole (≤ 100 values) or as
// its sum, its sum of magnitudes and 16 sampled entries.
namespace {
int name_hash(const std::string& name) {
  long h = 0;
  for (std::size_t i = 0; i < name.size(); ++i) h += static_cast<long>(i + 1) * static_cast<unsigned char>(name[i]);
  return static_cast<int>(h % 997);
}
double formula_parameter(const std::string& name, long r, long c, long cols) {
  const long h = name_hash(name);
  if (cols == 1) return static_cast<double>((31 * r + h) % 41 - 10) / 2000.0;
  return static_cast<double>((31 * r + 17 * c + h) % 41 - 20) / (20.0 * std::sqrt(static_cast<double>(cols)));
}
using Pixels = ObservationSpace<float, 84, 84, 3>;
void formula_image(int n, Pixels::Observation& o) {
  for (int i = 0; i < 84; ++i)
    for (int j = 0; j < 84; ++j) {
      const bool block = (std::abs(i - 30 - 3 * n) < 7 && std::abs(j - 25) < 7) || (std::abs(i - 55) < 7 && std::abs(j - 60 + 2 * n) < 7);
      const std::size_t k = static_cast<std::size_t>((i * 84 + j) * 3);
      o[k] = static_cast<float>(static_cast<double>((7 * i + 13 * j + 29 * n) % 17 + (block ? 12 : 0)) / 256.0);
      o[k + 1] = static_cast<float>(n % 2);
      o[k + 2] = static_cast<float>(n / 8.0);
    }
}
/// Every tensor of `list` set from the formula, under the name `rename_from` → `rename_to` (the target critic
/// starts as a copy of the critic, whose names the formula reads).
void formula_init(const nn::ParameterList<double>& list, const std::string& rename_from = "", const std::string& rename_to = "") {
  for (const auto& ref : list) {
    std::string name = ref.name;
    if (!rename_from.empty() && name.rfind(rename_from, 0) == 0) name = rename_to + name.substr(rename_from.size());
    auto& v = ref.parameter->value;
    for (long r = 0; r < v.rows(); ++r)
      for (long c = 0; c < v.cols(); ++c) v(r, c) = formula_parameter(name, r, c, v.cols());
  }
}
void compare_summaries(const nn::ParameterList<double>& list, const test::Fixture& fx, double tol) {
  for (const auto& ref : list) {
    INFO("parameter " << ref.name);
    const auto& v = ref.parameter->value;
    if (v.size() <= 100) {
      CHECK(test::max_error(v, fx["after." + ref.name]) <= tol);
      continue;
    }
    const double scale = std::max(1.0, fx["after_abs." + ref.name](0, 0));
    CHECK(std::abs(v.sum() - fx["after_sum." + ref.name](0, 0)) <= tol * scale);
    CHECK(std::abs(v.cwiseAbs().sum() - fx["after_abs." + ref.name](0, 0)) <= tol * scale);
    const auto& sample = fx["after_sample." + ref.name];
    for (long k = 0; k < 16; ++k)
      CHECK(v((7 * k + 3) % v.rows(), (13 * k + 5) % v.cols()) == Approx(sample(0, k)).epsilon(tol).margin(tol));
  }
}
}  // namespace

TEST_CASE("one COSIL update of the pixel networks (Block-Picking's CNNs) matches PyTorch", "[learner][fixture][pixels]") {
  using Agent = Learner<SquaredDistance, Box<2>, memory::Lstm<4>, double>;
  const test::Fixture fx("update_cosil_pixels");
  Agent agent = Agent::for_observations<Pixels>(tiny_config(true), 0);
  formula_init(agent.actor_parameters());
  formula_init(agent.critic_parameters());
  formula_init(agent.target_parameters(), "critic_target", "critic");
  agent.set_alpha(std::exp(fx["before.log_alpha"](0, 0)));
  // the two episodes, images numbered 0..3 and 4..6 as the generator numbers them
  EpisodeReplay<Pixels, Box<2>> replay(10);
  std::vector<Eigen::MatrixXd> draws;
  auto o = std::make_unique<Pixels::Observation>();
  int image = 0;
  for (int e = 0; e < 2; ++e) {
    const std::string p = "episode" + std::to_string(e) + ".";
    const auto r = fx[p + "r"], d = fx[p + "d"], a = fx[p + "a"], mu = fx[p + "mu"];
    const auto action = [](const Eigen::MatrixXd& m, int t) { return Box<2>::Action{static_cast<float>(m(t, 0)), static_cast<float>(m(t, 1))}; };
    EpisodeReplay<Pixels, Box<2>>::EpisodeT ep;
    formula_image(image++, *o);
    ep.begin(*o, action(mu, 0));
    for (int t = 0; t < r.rows(); ++t) {
      formula_image(image++, *o);
      ep.record(action(a, t), r(t, 0), d(t, 0) > 0.5, *o, action(mu, t + 1));
    }
    replay.add(ep);
    draws.push_back(fx[p + "eps"]);
  }
  EpisodeBatch<double> batch;
  replay.pack_episodes({0, 1}, batch);
  nn::Matrix<double> noise = nn::Matrix<double>::Zero(2, batch.observation_slots);
  for (int rank = 0; rank < 2; ++rank)
    for (int k = 0; k < batch.layout.sorted_length(rank); ++k)
      noise.col(batch.layout.column(k, rank)) = draws[static_cast<std::size_t>(batch.layout.original(rank))].row(k).transpose();
  const Statistics stats = agent.update(batch, &noise);
  const double tol = 1e-10;
  CHECK(stats["critic_loss"] == Approx(fx["critic_loss"](0, 0)).epsilon(tol));
  CHECK(stats["actor_loss"] == Approx(fx["actor_loss"](0, 0)).epsilon(tol));
  CHECK(stats["divergence"] == Approx(fx["statistic"](0, 0)).epsilon(tol));
  CHECK(std::log(agent.alpha()) == Approx(fx["after.log_alpha"](0, 0)).epsilon(tol));
  compare_summaries(agent.actor_parameters(), fx, tol);
  compare_summaries(agent.critic_parameters(), fx, tol);
  compare_summaries(agent.target_parameters(), fx, tol);
}
