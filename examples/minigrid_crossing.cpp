// Minigrid-Crossing (walls) with COSIL at D-bar = 0 — the paper's setting — next to plain recurrent SAC-D.
//
//   example_minigrid_crossing [env_steps]      (default 2000 each; the spec's budget is 100,500)
#include <cstdio>
#include <cstdlib>

#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

using Cosil = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<3>, cosil::memory::Lstm<128>>;
using SacD = cosil::Learner<cosil::Entropy, cosil::Discrete<3>, cosil::memory::Lstm<128>>;

template <class Agent>
void run(const char* name, double target_divergence, long steps) {
  cosil::LearnerConfig config;  // the (provisional) Minigrid values, declared next to the environment
  cosil::TrainConfig train;
  cosil::envs::MinigridCrossing::paper_defaults.apply(config, train);
  config.target_divergence = target_divergence;
  Agent agent = Agent::template for_observations<cosil::envs::MinigridCrossing::ObservationSpace>(config, 0);
  train.env_steps = steps;
  cosil::envs::MinigridCrossing env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::envs::MinigridCrossingExpert{}, train);
  const auto r = trainer.run();
  std::printf("%-6s %ld env steps: success %.2f\n", name, r.env_steps, r.final_eval.success_rate);
}

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 2000;
  run<Cosil>("COSIL", 0.0, steps);
  run<SacD>("SAC-D", 0.0, steps);
  return 0;
}
