// Block-Picking (Bullet adapter) with COSIL, composed at compile time: the agent sees an 84×84 depth image (two
// identical blocks, the gripper's stamp, the holding flag) and must probe to find the movable block; the state
// expert knows which block it is and picks it.
//
//   example_block_picking [env_steps] [batch_episodes]      (default 300 and 4; the paper's budget is 100,250)
//
// A pixel update is expensive (four 84×84 CNNs; docs/performance.md): the default budget only shows the program
// end to end, it does not train a useful policy.
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "cosil/adapters/bullet/block_picking.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/trainer.hpp"

// Continuous COSIL: squared distance to the expert's (opening, dx, dy, dz), LSTM(128) memory.
using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<4>, cosil::memory::Lstm<128>>;
using Env = cosil::bullet::BlockPicking;

int main(int argc, char** argv) {
  const long steps = argc > 1 ? std::atol(argv[1]) : 300;
  cosil::LearnerConfig config;  // the paper's Block-Picking values (CNNs of 128, action embedding 16, ρ 0.2, ...)
  cosil::TrainConfig train;
  Env::paper_defaults.apply(config, train);
  train.batch_episodes = argc > 2 ? std::atoi(argv[2]) : 4;
  train.eval_episodes = 2;
  Agent agent = Agent::for_env<Env>(config, /*seed=*/0);

  train.env_steps = steps;
  Env env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::bullet::BlockPickingExpert{}, train);
  const auto result = trainer.run();
  std::printf("trained %ld env steps (%ld updates): evaluation success %.2f\n", result.env_steps, result.final_eval.updates,
              result.final_eval.success_rate);

  // Deployment: the actor alone, read back from its file, one depth image in and one gripper command out per step.
  const auto policy_file = std::filesystem::temp_directory_path() / "example_block_picking_policy.cosil";
  agent.save_policy(policy_file);
  auto policy = cosil::Policy<cosil::Box<4>, cosil::memory::Lstm<128>>::load<Env::ObservationSpace>(policy_file);
  std::filesystem::remove(policy_file);
  cosil::Rng rng(123);
  policy.reset();
  auto observation = env.reset(rng);
  int t = 0;
  bool success = false;
  for (; t < env.episode_limit(); ++t) {
    const auto step = env.step(policy.step(observation));
    observation = step.observation;
    success = step.success;
    if (step.done()) break;
  }
  std::printf("deployed episode: %s after %d steps\n", success ? "picked the movable block" : "no pick", t + 1);
  return 0;
}
