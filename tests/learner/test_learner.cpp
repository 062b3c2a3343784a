// Micro-tasks that run in seconds: the direction of learning with fixed seeds.
#include <catch2/catch.hpp>

#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"
#include "core/toy_envs.hpp"
#include "learner/micro.hpp"

using namespace cosil;

namespace {
using test::micro_train;
using test::small_config;
}  // namespace

TEST_CASE("COSIL (discrete, cross-entropy) learns the two-step cue task from its state expert", "[learner][micro]") {
  using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  bool learned = false;
  for (std::uint64_t seed = 0; seed < 3 && !learned; ++seed) {  // bounded retries
    auto cfg = small_config();
    cfg.target_divergence = 0.1;
    Agent agent = Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, seed);
    test::CueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, micro_train(300, seed));
    const auto result = trainer.run();
    INFO("seed " << seed << " success " << result.final_eval.success_rate);
    learned = result.final_eval.success_rate >= 0.95;
  }
  CHECK(learned);
}

TEST_CASE("recurrent SAC-Discrete learns the two-step cue task from rewards alone", "[learner][micro]") {
  using Agent = Learner<Entropy, Discrete<2>, memory::Gru<16>>;
  bool learned = false;
  for (std::uint64_t seed = 0; seed < 3 && !learned; ++seed) {
    auto cfg = small_config();
    cfg.target_entropy = 0.1;
    Agent agent = Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, seed);
    test::CueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, micro_train(400, seed));
    const auto result = trainer.run();
    INFO("seed " << seed << " success " << result.final_eval.success_rate);
    learned = result.final_eval.success_rate >= 0.95;
  }
  CHECK(learned);
}

namespace {
// The cue task with a state expert that ignores the cue and always says action 0: imitation and reward
// disagree, so the policy shows which one it follows.
int stubborn_expert(const int&) { return 0; }

template <class Agent>
double fraction_of_expert_actions(Agent& agent, int episodes, std::uint64_t seed) {
  test::CueEnv env;
  Rng rng(seed);
  int match = 0, total = 0;
  for (int i = 0; i < episodes; ++i) {
    auto state = agent.initial_state();
    auto obs = env.reset(rng);
    Step<test::CueEnv::ObservationSpace::Observation> st;
    do {
      const int a = agent.act(state, obs, true, rng);
      match += a == stubborn_expert(env.state());
      ++total;
      st = env.step(a);
      obs = st.observation;
    } while (!st.done());
  }
  return static_cast<double>(match) / total;
}
}  // namespace

TEST_CASE("an untrained policy is at chance on the cue task (the micro-task tests can fail)", "[learner][micro]") {
  using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  Agent agent = Agent::for_observations<test::CueEnv::ObservationSpace>(small_config(), 0);
  test::CueEnv env;
  Rng rng(11);
  const auto ev = evaluate(agent, env, 400, rng);
  CHECK(ev.success_rate > 0.35);
  CHECK(ev.success_rate < 0.65);
}

TEST_CASE("COSIL at D-bar = 0 behaves like BC: it follows the expert even against the reward", "[learner][micro]") {
  using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  auto cfg = small_config();
  cfg.target_divergence = 0.0;
  Agent agent = Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, 1);
  test::CueEnv env, eval_env;
  Trainer trainer(agent, env, eval_env, &stubborn_expert, micro_train(200, 1));
  const auto result = trainer.run();
  CHECK(agent.alpha() > 1.0);                               // ⟨D⟩ > 0 = D̄ all along: α only rises
  CHECK(fraction_of_expert_actions(agent, 200, 5) > 0.97);  // the policy matches the expert
  CHECK(result.final_eval.success_rate < 0.65);             // and so stays at the expert's 50 %
}

TEST_CASE("COSIL's alpha moves toward the target divergence in the predicted direction", "[learner][micro]") {
  using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  for (const double d_bar : {0.0, 3.0}) {
    auto cfg = small_config();
    cfg.target_divergence = d_bar;
    Agent agent = Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, 2);
    test::CueEnv env, eval_env;
    auto tc = micro_train(30, 2);
    Trainer trainer(agent, env, eval_env, &stubborn_expert, tc);
    const auto result = trainer.run();
    // cross-entropy of a near-uniform 2-action policy ≈ ln 2 = 0.69 nats: below 3 (α falls), above 0 (α rises)
    INFO("D-bar " << d_bar << " alpha " << agent.alpha());
    if (d_bar == 0.0) CHECK(agent.alpha() > 1.0);
    else CHECK(agent.alpha() < 1.0);
    CHECK(result.updates > 0);
  }
}

TEST_CASE("continuous COSIL (squared distance) learns to remember the goal side it saw once", "[learner][micro]") {
  auto run = [](auto tag, double d_bar) {
    using Agent = typename decltype(tag)::type;
    bool learned = false;
    for (std::uint64_t seed = 0; seed < 3 && !learned; ++seed) {
      auto cfg = small_config();
      cfg.target_divergence = d_bar;
      Agent agent = Agent::template for_observations<test::HiddenGoalEnv::ObservationSpace>(cfg, seed);
      test::HiddenGoalEnv env, eval_env;
      auto expert = [](const test::HiddenGoalEnv::State& s) { return Box<1>::Action{s[1]}; };
      auto tc = micro_train(150, seed);
      tc.warmup_episodes = 10;
      Trainer trainer(agent, env, eval_env, expert, tc);
      learned = trainer.run().final_eval.success_rate >= 0.9;
    }
    return learned;
  };
  // the side is shown at t = 0 only; the expert always knows it; a memoryless guess succeeds half the time
  CHECK(run(std::type_identity<Learner<SquaredDistance, Box<1>, memory::Lstm<16>>>{}, 0.05));
}

TEST_CASE("the learner rejects bad hyperparameters with the value's name", "[learner]") {
  using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  auto cfg = small_config();
  cfg.actor_lr = -0.1;
  CHECK_THROWS_WITH(Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, 0), Catch::Contains("actor_lr = -0.1"));
  cfg = small_config();
  cfg.target_divergence = -1;
  CHECK_THROWS_WITH(Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, 0), Catch::Contains("target_divergence = -1"));
  cfg = small_config();
  cfg.gamma = 1.5;
  CHECK_THROWS_WITH(Agent::for_observations<test::CueEnv::ObservationSpace>(cfg, 0), Catch::Contains("gamma = 1.5"));
  TrainConfig t;
  t.batch_episodes = 0;
  CHECK_THROWS_WITH(t.validate(), Catch::Contains("batch_episodes = 0"));
}

TEST_CASE("same seed, same build: identical training runs", "[learner]") {
  using Agent = Learner<SquaredDistance, Box<1>, memory::Gru<16>>;
  std::vector<double> returns[2];
  for (int k = 0; k < 2; ++k) {
    Agent agent = Agent::for_observations<test::HiddenGoalEnv::ObservationSpace>(small_config(), 7);
    test::HiddenGoalEnv env, eval_env;
    auto expert = [](const test::HiddenGoalEnv::State& s) { return Box<1>::Action{s[1]}; };
    auto tc = micro_train(20, 7);
    tc.eval_interval = 1;
    Trainer trainer(agent, env, eval_env, expert, tc);
    for (const auto& e : trainer.run().evaluations) {
      returns[k].push_back(e.mean_return);
      returns[k].insert(returns[k].end(), e.statistics.begin(), e.statistics.end());
    }
  }
  REQUIRE(returns[0].size() >= 2 * 5);  // at least two evaluations: the return and the 4 statistics each
  REQUIRE(returns[0].size() == returns[1].size());
  for (std::size_t i = 0; i < returns[0].size(); ++i) {
    INFO("value " << i);
    if (std::isnan(returns[0][i])) CHECK(std::isnan(returns[1][i]));  // no update before the first evaluation
    else CHECK(returns[0][i] == returns[1][i]);
  }
}
