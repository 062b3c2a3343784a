// LunarLander-P (Box2D adapter) with COSIL, composed at compile time: the agent sees only the pose and the leg
// contacts and must infer the velocities from its history; the state expert (gym's heuristic) sees everything.
//
//   example_lunarlander [env_steps]      (default 3200; the paper's budget is 80,800)
#include <cstdio>
#include <cstdlib>

#include "cosil/adapters/box2d/lunar_lander.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

// Continuous COSIL: squared distance to the expert's (main, lateral) throttles, LSTM(128) memory.
using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<2>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 3200;
  cosil::LearnerConfig config;  // the paper's LunarLander values (algorithms.md §4.2)
  config.gamma = 0.99;
  config.actor_lr = config.critic_lr = 3e-4;
  config.alpha_lr = 3e-4;
  config.target_divergence = 0.1;
  Agent agent = Agent::for_observations<cosil::box2d::LunarLanderP::ObservationSpace>(config, /*seed=*/0);

  cosil::TrainConfig train;
  train.env_steps = steps;
  train.updates_per_step = 0.2;
  train.eval_episodes = 10;
  cosil::box2d::LunarLanderP env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::box2d::LunarLanderHeuristic{}, train);
  const auto result = trainer.run();
  std::printf("trained %ld env steps: mean evaluation return %.1f\n", result.env_steps, result.final_eval.mean_return);

  // Deployment: the controller sees only the 5 observed fields; the memory is carried in `state`.
  cosil::Rng rng(123);
  auto state = agent.initial_state();
  auto observation = env.reset(rng);
  double ret = 0;
  for (int t = 0; t < env.episode_limit(); ++t) {
    const auto action = agent.act(state, observation, /*deterministic=*/true, rng);
    const auto step = env.step(action);
    ret += step.reward;
    observation = step.observation;
    if (step.done()) break;
  }
  std::printf("deployed episode: return %.1f\n", ret);
  return 0;
}
