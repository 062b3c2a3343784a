// cosil-bench rollout: environment steps per second of the training loop's collection with N environments stepped
// together, one batched forward of the actor per step (TrainConfig::envs): PPO (GRU(128), untrained; its rollouts,
// docs/algorithms.md §2.13) or COSIL (LSTM(128), untrained, the state expert labelling every step; an iteration
// plays one episode per environment) collects R × B episodes' worth of steps through the training loop, and the
// loop's collection time (TrainResult::collection_seconds: acting, environment steps, expert labels, recording) is
// reported beside the whole run's. The updates are kept minimal (PPO: one epoch, one minibatch; COSIL: one update
// of one episode per iteration, no warm-up): they are not what is measured.
#include <cstdio>
#include <string>

#include "bench_common.hpp"
#include "cosil/envs/car_flag.hpp"
#include "cosil/envs/minigrid_memory.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/train/trainer.hpp"

namespace cosil::bench {

namespace {
template <class Agent, class E, class... X>
int run_rollouts(const Options& opt, const std::string& domain, const std::string& method, const char* memory, X... expert) {
  const int envs = opt.integer("envs", 1, 4096), B = opt.integer("episodes", 1, 4096), R = opt.integer("rollouts", 1, 100000);
  const auto seed = static_cast<std::uint64_t>(opt.integer("seed", 0, 1 << 30));
  nn::set_num_threads(opt.integer("threads", 1, 256));
  LearnerConfig cfg;
  cfg.ppo_epochs = 1;  // the update is not what is measured: keep it short
  cfg.ppo_minibatches = 1;
  Agent agent = Agent::template for_observations<observation_space_t<E>>(cfg, seed);
  E env, eval_env;
  TrainConfig t;
  t.envs = envs;
  if constexpr (Agent::sampling == Sampling::on_policy) {
    t.batch_episodes = B;
  } else {
    t.batch_episodes = 1;
    t.warmup_episodes = 0;
    t.updates_per_step = 1e-9;  // one update per iteration
  }
  t.env_steps = static_cast<long>(R) * B * env.episode_limit();
  t.eval_interval = 1 << 30;
  t.eval_episodes = 1;
  t.seed = seed;
  t.progress_line = false;
  Trainer trainer(agent, env, eval_env, expert..., t);
  const CpuSample c0 = CpuSample::take();
  const double start = now_seconds();
  const TrainResult r = trainer.run();
  const double wall = now_seconds() - start;
  JsonLine j;
  j.field("bench", "rollout").field("domain", domain).field("method", method).field("memory", memory).field("envs", envs)
      .field("episodes", r.episodes).field("updates", static_cast<long>(r.updates)).field("env_steps", r.env_steps)
      .field("collection_s", r.collection_seconds).field("collection_env_steps_per_s", static_cast<double>(r.env_steps) / r.collection_seconds)
      .field("wall_s", wall).field("env_steps_per_s", static_cast<double>(r.env_steps) / wall)
      .field("other_load", other_load(c0, CpuSample::take(), wall)).field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}
}  // namespace

int rollout_main(int argc, char** argv) {
  const Options opt(argc, argv, 2,
                    {{"domain", "car-flag"}, {"method", "ppo"}, {"envs", "1"}, {"episodes", "16"}, {"rollouts", "4"}, {"threads", "1"}, {"seed", "0"}});
  if (opt.help()) {
    std::printf("cosil-bench rollout --domain car-flag|minigrid-memory --method ppo|cosil --envs N: collection steps/s\n%s",
                opt.usage().c_str());
    return 0;
  }
  const std::string domain = opt.choice("domain", {"car-flag", "minigrid-memory"});
  const std::string method = opt.choice("method", {"ppo", "cosil"});
  if (domain == "car-flag") {
    if (method == "ppo") return run_rollouts<Ppo<Box<1>, memory::Gru<128>>, envs::CarFlag>(opt, domain, method, "gru");
    return run_rollouts<Learner<SquaredDistance, Box<1>, memory::Lstm<128>>, envs::CarFlag>(opt, domain, method, "lstm", envs::CarFlagExpert{});
  }
  using M = envs::MinigridMemory;
  if (method == "ppo") return run_rollouts<Ppo<action_space_t<M>, memory::Gru<128>>, M>(opt, domain, method, "gru");
  return run_rollouts<Learner<CrossEntropy, action_space_t<M>, memory::Lstm<128>>, M>(opt, domain, method, "lstm", envs::MinigridMemoryExpert{});
}

}  // namespace cosil::bench
