// Car-Flag with COSIL, composed at compile time, then deployed step by step as a controller would run it.
//
//   example_car_flag [env_steps]      (default 4000; the paper's budget is 160,800)
#include <cstdio>
#include <cstdlib>

#include "cosil/envs/car_flag.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

// COSIL for continuous actions: squared distance to the expert's action, one action dimension, LSTM(128).
using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 4000;
  cosil::LearnerConfig config;  // the paper's Car-Flag values (algorithms.md §4.2)
  config.gamma = 0.9;
  config.actor_lr = config.critic_lr = 1e-3;
  config.alpha_lr = 1e-3;
  config.target_divergence = 1.0;
  Agent agent = Agent::for_observations<cosil::envs::CarFlag::ObservationSpace>(config, /*seed=*/0);

  cosil::TrainConfig train;
  train.env_steps = steps;
  train.updates_per_step = 0.5;
  train.eval_episodes = 20;
  cosil::envs::CarFlag env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::envs::CarFlagExpert{}, train);
  const auto result = trainer.run();
  std::printf("trained %ld env steps: success %.2f, return %.3f\n", result.env_steps, result.final_eval.success_rate,
              result.final_eval.mean_return);

  // Deployment: only observations go in; the memory is carried in `state` from step to step.
  cosil::Rng rng(123);
  auto state = agent.initial_state();
  auto observation = env.reset(rng);
  for (int t = 0; t < env.episode_limit(); ++t) {
    const auto action = agent.act(state, observation, /*deterministic=*/true, rng);
    const auto step = env.step(action);
    observation = step.observation;
    if (step.done()) {
      std::printf("deployed episode: %s after %d steps\n", step.success ? "reached heaven" : "failed", t + 1);
      break;
    }
  }
  return 0;
}
