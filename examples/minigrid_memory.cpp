// Minigrid-Memory with discrete COSIL (cross-entropy to the one-hot expert action) and a GRU memory.
//
//   example_minigrid_memory [env_steps]      (default 3000; the spec's budget is 100,500)
#include <cstdio>
#include <cstdlib>

#include "cosil/envs/minigrid_memory.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

using Agent = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<3>, cosil::memory::Gru<128>>;

int main(int argc, char** argv) {
  cosil::LearnerConfig config;  // the (provisional) Minigrid values, declared next to the environment
  cosil::TrainConfig train;
  cosil::envs::MinigridMemory::paper_defaults.apply(config, train);
  Agent agent = Agent::for_observations<cosil::envs::MinigridMemory::ObservationSpace>(config, 0);
  train.env_steps = argc > 1 ? std::atol(argv[1]) : 3000;
  cosil::envs::MinigridMemory env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::envs::MinigridMemoryExpert{}, train);
  const auto r = trainer.run();
  std::printf("Minigrid-Memory, %ld env steps: success %.2f, return %.2f\n", r.env_steps, r.final_eval.success_rate,
              r.final_eval.mean_return);
  return 0;
}
