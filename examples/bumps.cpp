// Bumps-1D (MuJoCo adapter) with discrete COSIL: cross-entropy to the one-hot action of the state expert, which
// knows where the bumps are; the agent only feels them through the finger's deflection.
//
//   example_bumps [env_steps]      (default 3000; the paper's budget is 50,500)
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/trainer.hpp"

using Agent = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<4>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  cosil::LearnerConfig config;  // the paper's Bumps-1D values, declared next to the environment
  cosil::TrainConfig train;
  cosil::mujoco::Bumps1D::paper_defaults.apply(config, train);
  Agent agent = Agent::for_observations<cosil::mujoco::Bumps1D::ObservationSpace>(config, /*seed=*/0);
  train.env_steps = argc > 1 ? std::atol(argv[1]) : 3000;
  cosil::mujoco::Bumps1D env, eval_env;  // one shared mjModel, one mjData each
  cosil::Trainer trainer(agent, env, eval_env, cosil::mujoco::Bumps1DExpert{}, train);
  const auto r = trainer.run();
  std::printf("Bumps-1D, %ld env steps: success %.2f, return %.2f\n", r.env_steps, r.final_eval.success_rate,
              r.final_eval.mean_return);

  // Deployment as a controller program runs it: the actor alone, read back from its file (cosil::Policy), one
  // observation in and one action out per step, the memory carried inside the policy.
  const auto policy_file = std::filesystem::temp_directory_path() / "example_bumps_1d_policy.cosil";
  agent.save_policy(policy_file);
  auto policy = cosil::Policy<cosil::Discrete<4>, cosil::memory::Lstm<128>>::load<cosil::mujoco::Bumps1D::ObservationSpace>(policy_file);
  std::filesystem::remove(policy_file);
  cosil::Rng rng(42);
  policy.reset();
  auto observation = env.reset(rng);
  for (int t = 0; t < env.episode_limit(); ++t) {
    const int action = policy.step(observation);
    const auto step = env.step(action);
    observation = step.observation;
    if (step.done()) {
      std::printf("deployed episode: %s after %d steps\n", step.success ? "pushed the right bump" : "failed", t + 1);
      break;
    }
  }
  return 0;
}
