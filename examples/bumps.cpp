// Bumps-1D (MuJoCo adapter) with discrete COSIL: cross-entropy to the one-hot action of the state expert, which
// knows where the bumps are; the agent only feels them through the finger's deflection.
//
//   example_bumps [env_steps]      (default 3000; the paper's budget is 50,500)
#include <cstdio>
#include <cstdlib>

#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

using Agent = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<4>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  cosil::LearnerConfig config;  // the paper's Bumps-1D values (algorithms.md §4.2)
  config.gamma = 0.9;
  config.actor_lr = config.critic_lr = 3e-4;
  config.alpha_lr = 1e-3;
  config.target_divergence = 1.0;  // nats
  Agent agent = Agent::for_observations<cosil::mujoco::Bumps1D::ObservationSpace>(config, /*seed=*/0);
  cosil::TrainConfig train;
  train.env_steps = argc > 1 ? std::atol(argv[1]) : 3000;
  train.eval_episodes = 20;
  cosil::mujoco::Bumps1D env, eval_env;  // one shared mjModel, one mjData each
  cosil::Trainer trainer(agent, env, eval_env, cosil::mujoco::Bumps1DExpert{}, train);
  const auto r = trainer.run();
  std::printf("Bumps-1D, %ld env steps: success %.2f, return %.2f\n", r.env_steps, r.final_eval.success_rate,
              r.final_eval.mean_return);

  // Deployment, step by step: observations in, actions out, the memory carried in `state`.
  cosil::Rng rng(42);
  auto state = agent.initial_state();
  auto observation = env.reset(rng);
  for (int t = 0; t < env.episode_limit(); ++t) {
    const int action = agent.act(state, observation, /*deterministic=*/true, rng);
    const auto step = env.step(action);
    observation = step.observation;
    if (step.done()) {
      std::printf("deployed episode: %s after %d steps\n", step.success ? "pushed the right bump" : "failed", t + 1);
      break;
    }
  }
  return 0;
}
