// Car-Flag with COSIL, composed at compile time, then deployed step by step as a controller would run it.
//
//   example_car_flag [env_steps]      (default 4000; the paper's budget is 160,800)
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cosil/envs/car_flag.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/trainer.hpp"

// COSIL for continuous actions: squared distance to the expert's action, one action dimension, LSTM(128).
using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 4000;
  cosil::LearnerConfig config;  // the paper's Car-Flag values, declared next to the environment
  cosil::TrainConfig train;
  cosil::envs::CarFlag::paper_defaults.apply(config, train);
  Agent agent = Agent::for_observations<cosil::envs::CarFlag::ObservationSpace>(config, /*seed=*/0);

  train.env_steps = steps;
  train.updates_per_step = 0.5;
  cosil::envs::CarFlag env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::envs::CarFlagExpert{}, train);
  const auto result = trainer.run();
  std::printf("trained %ld env steps: success %.2f, return %.3f\n", result.env_steps, result.final_eval.success_rate,
              result.final_eval.mean_return);

  // Deployment as a controller program runs it: the actor alone, read back from its file (cosil::Policy), one
  // observation in and one action out per step, the memory carried inside the policy.
  const auto policy_file = std::filesystem::temp_directory_path() / "example_car_flag_policy.cosil";
  agent.save_policy(policy_file);
  auto policy = cosil::Policy<cosil::Box<1>, cosil::memory::Lstm<128>>::load<cosil::envs::CarFlag::ObservationSpace>(policy_file);
  std::filesystem::remove(policy_file);
  cosil::Rng rng(123);
  policy.reset();
  auto observation = env.reset(rng);
  for (int t = 0; t < env.episode_limit(); ++t) {
    const auto action = policy.step(observation);
    const auto step = env.step(action);
    observation = step.observation;
    if (step.done()) {
      std::printf("deployed episode: %s after %d steps\n", step.success ? "reached heaven" : "failed", t + 1);
      break;
    }
  }
  return 0;
}
