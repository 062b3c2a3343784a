// LunarLander-P (Box2D adapter) with COSIL, composed at compile time: the agent sees only the pose and the leg
// contacts and must infer the velocities from its history; the state expert (gym's heuristic) sees everything.
//
//   example_lunarlander [env_steps]      (default 3200; the paper's budget is 80,800)
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cosil/adapters/box2d/lunar_lander.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/trainer.hpp"

// Continuous COSIL: squared distance to the expert's (main, lateral) throttles, LSTM(128) memory.
using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<2>, cosil::memory::Lstm<128>>;

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 3200;
  cosil::LearnerConfig config;  // the paper's LunarLander values, declared next to the environment
  cosil::TrainConfig train;
  cosil::box2d::LunarLanderP::paper_defaults.apply(config, train);
  Agent agent = Agent::for_observations<cosil::box2d::LunarLanderP::ObservationSpace>(config, /*seed=*/0);

  train.env_steps = steps;
  cosil::box2d::LunarLanderP env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::box2d::LunarLanderHeuristic{}, train);
  const auto result = trainer.run();
  std::printf("trained %ld env steps: mean evaluation return %.1f\n", result.env_steps, result.final_eval.mean_return);

  // Deployment as a controller program runs it: the actor alone, read back from its file (cosil::Policy), one
  // observation in and one action out per step, the memory carried inside the policy.
  const auto policy_file = std::filesystem::temp_directory_path() / "example_lunarlander_p_policy.cosil";
  agent.save_policy(policy_file);
  auto policy = cosil::Policy<cosil::Box<2>, cosil::memory::Lstm<128>>::load<cosil::box2d::LunarLanderP::ObservationSpace>(policy_file);
  std::filesystem::remove(policy_file);
  cosil::Rng rng(123);
  policy.reset();
  auto observation = env.reset(rng);
  double ret = 0;
  for (int t = 0; t < env.episode_limit(); ++t) {
    const auto action = policy.step(observation);
    const auto step = env.step(action);
    ret += step.reward;
    observation = step.observation;
    if (step.done()) break;
  }
  std::printf("deployed episode: return %.1f\n", ret);
  return 0;
}
