// The imitation + RL hybrids (docs/algorithms.md §2.9–§2.11): ADV-Off's weight on hand-built batches, BC2SAC's
// one switch inside the training loop, their options refused when out of range, and learning where pure
// imitation cannot succeed (LookEnv: the expert's information is hidden from the agent).
#include <catch2/catch.hpp>

#include <cmath>

#include "core/toy_envs.hpp"
#include "learner/micro.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/replay/episode_replay.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {
using Space = Box<1>;
using Adv = Learner<Advisor<SquaredDistance>, Space, memory::Lstm<8>, double>;
using BcSac = Learner<BcPlusSac<SquaredDistance>, Space, memory::Lstm<8>, double>;

LearnerConfig hand_config() {
  LearnerConfig c = test::small_config();
  c.mlp_hidden = 8;
  c.observation_embedding = 4;
  return c;
}

/// Three episodes of lengths 4, 2, 3 with random observations and actions; the expert's action at slot k of each
/// episode is `expert(k)`. `noise` gets standard-normal draws for every observation slot.
template <class F>
EpisodeBatch<double> hand_batch(F&& expert, nn::Matrix<double>& noise) {
  using Replay = EpisodeReplay<ObservationSpace<float, 2>, Space>;
  Replay replay(100);
  Rng rng(11);
  int serial = 0;
  for (const int length : {4, 2, 3}) {
    typename Replay::EpisodeT ep;
    auto obs = [&] { return std::array<float, 2>{static_cast<float>(rng.normal()), static_cast<float>(rng.normal())}; };
    auto mu = [&] { return std::array<float, 1>{static_cast<float>(expert(serial++))}; };
    ep.begin(obs(), mu());
    for (int t = 0; t < length; ++t)
      ep.record({static_cast<float>(rng.uniform() * 2 - 1)}, static_cast<float>(rng.normal()), t == length - 1, obs(), mu());
    replay.add(ep);
  }
  EpisodeBatch<double> batch;
  replay.pack_episodes({0, 1, 2}, batch);
  noise.resize(1, batch.observation_slots);
  for (int k = 0; k < batch.observation_slots; ++k) noise(0, k) = rng.normal();
  return batch;
}

/// The auxiliary head made to output the constant action `a`: last layer's weights 0, mean bias atanh(a).
void constant_auxiliary_head(const Adv& adv, double a) {
  for (const auto& p : adv.auxiliary_parameters()) {
    if (p.name == "actor_auxiliary.2.weight") p.parameter->value.setZero();
    if (p.name == "actor_auxiliary.2.bias") p.parameter->value(0, 0) = std::atanh(a);
  }
}

/// The ADVISOR weight's mean over the batch's transitions, predicted from the expert's actions when the auxiliary
/// head always plays 0.5: d_aux = 0 where μ = 0.5, (−0.5 − 0.5)² = 1 where μ = −0.5.
double predicted_weight(const EpisodeBatch<double>& b, double advisor_alpha) {
  double sum = 0;
  for (int c = 0; c < b.transitions; ++c) {
    const double mu = b.expert_actions(0, b.now[static_cast<std::size_t>(c)]);
    sum += std::exp(-advisor_alpha * (mu - 0.5) * (mu - 0.5));
  }
  return sum / b.transitions;
}
}  // namespace

static_assert(Agent<Adv> && Agent<BcSac> && Agent<Learner<BcThenSac<CrossEntropy>, Discrete<3>>>);
static_assert(Learner<Advisor<CrossEntropy>, Discrete<3>>::needs_expert);

TEST_CASE("ADV-Off with a perfect auxiliary head (d_aux = 0) is pure imitation", "[learner][hybrid][advisor]") {
  nn::Matrix<double> noise;
  const auto batch = hand_batch([](int) { return 0.5; }, noise);
  Adv adv(ObservationShape{2, {}}, hand_config(), 3);
  constant_auxiliary_head(adv, 0.5);
  const Statistics s = adv.update(batch, &noise);
  CHECK(s["auxiliary_imitation"] < 1e-20);
  CHECK(s["advisor_weight"] == Approx(1.0).epsilon(1e-15));
  CHECK(s["imitation"] > 1e-3);  // the main head has not learnt the expert: the loss is not trivially 0
  CHECK(s["actor_loss"] == Approx(s["imitation"]).epsilon(1e-12));
}

TEST_CASE("ADV-Off: alpha_adv -> 0 gives weight 1, so the actor loss is d_main + d_aux", "[learner][hybrid][advisor]") {
  nn::Matrix<double> noise;
  const auto batch = hand_batch([](int k) { return k % 2 ? 0.5 : -0.5; }, noise);
  LearnerConfig c = hand_config();
  c.advisor_alpha = 0;
  Adv adv(ObservationShape{2, {}}, c, 3);
  constant_auxiliary_head(adv, 0.5);
  const Statistics s = adv.update(batch, &noise);
  CHECK(s["advisor_weight"] == 1.0);
  CHECK(s["auxiliary_imitation"] > 0.1);
  CHECK(s["actor_loss"] == Approx(s["imitation"] + s["auxiliary_imitation"]).epsilon(1e-12));
  // and it is BC+SAC with w_BC = 1 plus the auxiliary head's own loss (same seed: same actor and critic)
  c.bc_weight = 1;
  BcSac bc(ObservationShape{2, {}}, c, 3);
  CHECK(bc.update(batch, &noise)["actor_loss"] == Approx(s["actor_loss"] - s["auxiliary_imitation"]).epsilon(1e-12));
}

TEST_CASE("ADV-Off: as alpha_adv grows, the RL term takes over where the auxiliary head cannot follow",
          "[learner][hybrid][advisor]") {
  nn::Matrix<double> noise;
  const auto mixed = hand_batch([](int k) { return k % 3 == 0 ? -0.5 : 0.5; }, noise);
  double previous = 2;
  for (const double advisor_alpha : {0.0, 0.5, 2.0, 8.0, 20.0, 100.0}) {
    LearnerConfig c = hand_config();
    c.advisor_alpha = advisor_alpha;
    Adv adv(ObservationShape{2, {}}, c, 3);
    constant_auxiliary_head(adv, 0.5);
    const double w = adv.update(mixed, &noise)["advisor_weight"];
    INFO("alpha_adv " << advisor_alpha);
    CHECK(w == Approx(predicted_weight(mixed, advisor_alpha)).epsilon(1e-12));  // exp(−α_adv·d_aux), step by step
    CHECK(w < previous);
    previous = w;
  }
  // where the head can never follow (μ = −0.5 everywhere, d_aux = 1), a large alpha_adv leaves the SAC actor loss
  // (BC+SAC with w_BC = 0, same seed) plus the head's own d_aux
  nn::Matrix<double> noise2;
  const auto unfollowable = hand_batch([](int) { return -0.5; }, noise2);
  LearnerConfig c = hand_config();
  c.advisor_alpha = 60;
  Adv adv(ObservationShape{2, {}}, c, 3);
  constant_auxiliary_head(adv, 0.5);
  const Statistics s = adv.update(unfollowable, &noise2);
  CHECK(s["advisor_weight"] < 1e-20);
  c.bc_weight = 0;
  BcSac sac(ObservationShape{2, {}}, c, 3);
  CHECK(sac.update(unfollowable, &noise2)["actor_loss"] == Approx(s["actor_loss"] - s["auxiliary_imitation"]).epsilon(1e-12));
}

TEST_CASE("BC2SAC switches once, at the first episode past p_BC * N_total, and alpha does not move before",
          "[learner][hybrid][bc2sac]") {
  using A = Learner<BcThenSac<CrossEntropy>, Discrete<2>, memory::Lstm<8>>;
  LearnerConfig c = test::small_config();
  c.bc_fraction = 0.3;
  A agent = A::for_observations<test::CueEnv::ObservationSpace>(c, 0);
  test::CueEnv env, eval_env;
  TrainConfig t = test::micro_train(0, 0, 1, 1);  // an evaluation after every episode
  t.warmup_episodes = 5;
  t.iterations = 0;
  t.env_steps = 200;  // 2-step episodes: the switch is due at n = 60
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
  const TrainResult r = trainer.run();
  const auto column = [](const char* name) {
    for (std::size_t i = 0; i < A::statistic_names.size(); ++i)
      if (std::string(A::statistic_names[i]) == name) return i;
    throw std::logic_error("no statistic");
  };
  const double due = 0.3 * static_cast<double>(trainer.total_env_steps());
  long first_after = -1;
  int switches = 0;
  double previous_weight = 1;
  for (const auto& e : r.evaluations) {
    if (e.updates == 0 || e.statistics.empty()) continue;
    const double weight = e.statistics[column("bc_weight")], alpha = e.statistics[column("alpha")];
    INFO("env steps " << e.env_steps << " bc_weight " << weight << " alpha " << alpha);
    if (static_cast<double>(e.env_steps) < due) {
      CHECK(weight == 1.0);
      CHECK(alpha == 1.0);  // frozen at exp(0)
    } else {
      CHECK(weight == 0.0);
      if (first_after < 0) first_after = e.env_steps;
    }
    if (weight != previous_weight) ++switches;
    previous_weight = weight;
  }
  CHECK(switches == 1);
  CHECK(!agent.imitation_phase());
  CHECK(agent.imitation_phase_ended_at() == first_after);
  CHECK(static_cast<double>(first_after) >= due);
  CHECK(static_cast<double>(first_after) < due + 2);  // the first 2-step episode past it
  CHECK(r.evaluations.back().statistics[column("alpha")] != 1.0);  // adaptive afterwards
}

TEST_CASE("the hybrids' options are refused out of range, naming the option", "[learner][hybrid][config]") {
  using A = Learner<BcPlusSac<CrossEntropy>, Discrete<2>, memory::Lstm<8>>;
  auto refused = [](auto&& edit, const char* name) {
    LearnerConfig c = test::small_config();
    edit(c);
    CHECK_THROWS_WITH(A(ObservationShape{2, {}}, c, 0), Catch::Contains(name));
  };
  refused([](LearnerConfig& c) { c.bc_weight = 1.5; }, "bc_weight = 1.5");
  refused([](LearnerConfig& c) { c.bc_weight = -0.1; }, "bc_weight = -0.1");
  refused([](LearnerConfig& c) { c.bc_fraction = 2; }, "bc_fraction = 2");
  refused([](LearnerConfig& c) { c.advisor_alpha = -1; }, "advisor_alpha = -1");
  refused([](LearnerConfig& c) { c.divergence_form = DivergenceForm::reference; }, "divergence_form = reference");
}

TEST_CASE("where imitation alone cannot succeed, BC+SAC, BC2SAC and ADV-Off beat DAgger", "[learner][hybrid][micro]") {
  // LookEnv: the expert knows the goal and commits at once; the agent must look first. DAgger commits at once
  // and guesses (≈ 0.5, the DAgger test of test_methods.cpp); the hybrids' RL term teaches them to look. 1000
  // episodes: plain SAC-D needs about that many here (400 leave it at 0–0.5 on seeds 0–2), and so does BC2SAC's
  // SAC phase.
  const auto run = []<class A>(LearnerConfig cfg, std::uint64_t seed) {
    cfg.target_entropy = 0.1;
    A agent = A::template for_observations<test::LookEnv::ObservationSpace>(cfg, seed);
    test::LookEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::look_expert, test::micro_train(1000, seed, 1000000, 200));
    return trainer.run().final_eval.success_rate;
  };
  const auto best = [&]<class A>(LearnerConfig cfg) {
    double s = 0;
    for (std::uint64_t seed = 0; seed < 3 && s < 0.95; ++seed) s = std::max(s, run.template operator()<A>(cfg, seed));
    return s;
  };
  using Bc = Dagger<CrossEntropy, Discrete<3>, memory::Lstm<16>>;
  Bc bc = Bc::for_observations<test::LookEnv::ObservationSpace>(test::small_config(), 0);
  test::LookEnv env, eval_env;
  Trainer dagger_trainer(bc, env, eval_env, &test::look_expert, test::micro_train(1000, 0, 1000000, 200));
  const double dagger = dagger_trainer.run().final_eval.success_rate;
  INFO("DAgger " << dagger);
  REQUIRE(dagger < 0.7);

  // w_BC = 0.1: at t = 0 the imitation loss of looking, −log π(a*) = ln 2 − log(1 − p_look), outweighs the RL gain
  // of looking (γ·1 − 0.1 ≈ 0.8) for any p_look once w_BC ≥ 0.4; with 0.1 the optimum looks with p ≈ 0.86.
  LearnerConfig mix = test::small_config();
  mix.bc_weight = 0.1;
  const double bc_sac = best.template operator()<Learner<BcPlusSac<CrossEntropy>, Discrete<3>, memory::Lstm<16>>>(mix);
  const double bc2sac =
      best.template operator()<Learner<BcThenSac<CrossEntropy>, Discrete<3>, memory::Lstm<16>>>(test::small_config());
  const double adv = best.template operator()<Learner<Advisor<CrossEntropy>, Discrete<3>, memory::Lstm<16>>>(test::small_config());
  INFO("BC+SAC " << bc_sac << ", BC2SAC " << bc2sac << ", ADV-Off " << adv);
  CHECK(bc_sac >= 0.9);
  CHECK(bc2sac >= 0.9);
  CHECK(adv >= 0.9);
}
