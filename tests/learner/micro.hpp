// The small networks and short schedules of the micro-task tests (seconds per run).
#pragma once

#include "cosil/learner/config.hpp"
#include "cosil/train/trainer.hpp"

namespace cosil::test {

inline LearnerConfig small_config() {
  LearnerConfig c;
  c.gamma = 0.9;
  c.actor_lr = c.critic_lr = 1e-3;
  c.alpha_lr = 1e-3;
  c.mlp_hidden = 32;
  c.observation_embedding = 16;
  return c;
}

/// 20 warm-up episodes, batches of 16, `iterations` episodes; evaluations of `eval_episodes` every `eval_interval`.
inline TrainConfig micro_train(int iterations, std::uint64_t seed, int eval_interval = 50, int eval_episodes = 50) {
  TrainConfig t;
  t.warmup_episodes = 20;
  t.iterations = iterations;
  t.batch_episodes = 16;
  t.eval_interval = eval_interval;
  t.eval_episodes = eval_episodes;
  t.seed = seed;
  t.progress_line = false;
  return t;
}

}  // namespace cosil::test
