// cosil/train/defaults.hpp — a domain's paper defaults (docs/algorithms.md §4.2, §4.3): the values a run on that
// domain starts from. Each domain declares them next to its environment (`Env::paper_defaults`); the cosil
// program, the examples and the tests read them from there.
#pragma once

#include "cosil/learner/config.hpp"
#include "cosil/train/config.hpp"

namespace cosil {

struct PaperDefaults {
  int iterations = 1000;              ///< n_iter: N_total = limit × (5 + n_iter)
  double updates_per_step = 1.0;      ///< ρ
  double gamma = 0.9;
  double lr = 3e-4;                   ///< actor and critic
  double alpha_lr = 3e-4;
  int eval_interval = 5;              ///< iterations
  int eval_episodes = 20;
  double target_divergence = 1.0;     ///< COSIL's D̄, in the domain's divergence units
  double target_entropy_ratio = 0.7;  ///< discrete SAC: H̄ = ratio × ln|A|
  int observation_embedding = 32;
  int action_embedding = 8;
  long replay_capacity = 1'000'000;  ///< transitions

  /// Writes these values into a learner's and a trainer's configuration (other fields stay as they are).
  void apply(LearnerConfig& learner, TrainConfig& train) const {
    learner.gamma = gamma;
    learner.actor_lr = learner.critic_lr = lr;
    learner.alpha_lr = alpha_lr;
    learner.target_divergence = target_divergence;
    learner.target_entropy_ratio = target_entropy_ratio;
    learner.observation_embedding = observation_embedding;
    learner.action_embedding = action_embedding;
    train.replay_capacity = replay_capacity;
    train.iterations = iterations;
    train.updates_per_step = updates_per_step;
    train.eval_interval = eval_interval;
    train.eval_episodes = eval_episodes;
  }
};

}  // namespace cosil
