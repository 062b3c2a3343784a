// Micro-tasks that run in seconds: the direction of learning with fixed seeds.
#include <catch2/catch.hpp>

#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"
#include "core/toy_envs.hpp"

using namespace cosil;

namespace {
LearnerConfig small_config() {
  LearnerConfig c;
  c.gamma = 0.9;
  c.actor_lr = c.critic_lr = 1e-3;
  c.alpha_lr = 1e-3;
  c.mlp_hidden = 32;
  c.observation_embedding = 16;
  return c;
}
TrainConfig micro_train(int iterations, std::uint64_t seed) {
  TrainConfig t;
  t.warmup_episodes = 20;
  t.iterations = iterations;
  t.batch_episodes = 16;
  t.eval_interval = 50;
  t.eval_episodes = 50;
  t.seed = seed;
  t.progress_line = false;
  return t;
}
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
