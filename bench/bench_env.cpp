// cosil-bench env: environment steps per second with the state expert acting (reset when an episode ends),
// for every domain this build has. The expert's own time is included: it is queried at every step in training.
#include <cstdio>
#include <functional>
#include <map>

#include "bench_common.hpp"
#include "cosil/envs/car_flag.hpp"
#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"
#if COSIL_HAVE_MUJOCO
#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/adapters/mujoco/bumps_2d.hpp"
#endif
#if COSIL_HAVE_BOX2D
#include "cosil/adapters/box2d/lunar_lander.hpp"
#endif
#if COSIL_HAVE_BULLET
#include "cosil/adapters/bullet/block_picking.hpp"
#endif

namespace cosil::bench {

namespace {
struct EnvRun {
  double seconds = 0, reward_sum = 0;  // the sum keeps the compiler from dropping the steps
  long steps = 0, episodes = 0;
};

template <class E, class X>
EnvRun run_env(long steps, std::uint64_t seed) {
  E env;
  X expert;
  Rng rng(seed);
  EnvRun r;
  env.reset(rng);
  const double t0 = now_seconds();
  for (long i = 0; i < steps; ++i) {
    const auto st = env.step(expert(env.state()));
    r.reward_sum += st.reward;
    if (st.done()) {
      env.reset(rng);
      ++r.episodes;
    }
  }
  r.seconds = now_seconds() - t0;
  r.steps = steps;
  return r;
}

const std::map<std::string, std::function<EnvRun(long, std::uint64_t)>>& domains() {
  static const std::map<std::string, std::function<EnvRun(long, std::uint64_t)>> d{
      {"car-flag", run_env<envs::CarFlag, envs::CarFlagExpert>},
      {"minigrid-memory", run_env<envs::MinigridMemory, envs::MinigridMemoryExpert>},
      {"minigrid-crossing", run_env<envs::MinigridCrossing, envs::MinigridCrossingExpert>},
#if COSIL_HAVE_MUJOCO
      {"bumps-1d", run_env<mujoco::Bumps1D, mujoco::Bumps1DExpert>},
      {"bumps-2d", run_env<mujoco::Bumps2D, mujoco::Bumps2DExpert>},
#endif
#if COSIL_HAVE_BOX2D
      {"lunarlander-p", run_env<box2d::LunarLanderP, box2d::LunarLanderHeuristic>},
      {"lunarlander-v", run_env<box2d::LunarLanderV, box2d::LunarLanderHeuristic>},
#endif
#if COSIL_HAVE_BULLET
      {"block-picking", run_env<bullet::BlockPicking, bullet::BlockPickingExpert>},
#endif
  };
  return d;
}
}  // namespace

int env_main(int argc, char** argv) {
  const Options opt(argc, argv, 2, {{"domain", "car-flag"}, {"steps", "20000"}, {"seed", "0"}, {"repeats", "3"}});
  std::vector<std::string> names;
  for (const auto& [name, run] : domains()) names.push_back(name);
  if (opt.help()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : "|") + n;
    std::printf("cosil-bench env --domain %s: environment steps/s with the state expert acting\n%s", list.c_str(),
                opt.usage().c_str());
    return 0;
  }
  const std::string requested = opt.str("domain");
#if !COSIL_HAVE_MUJOCO
  if (requested == "bumps-1d" || requested == "bumps-2d")
    throw Error("--domain " + requested + ": the MuJoCo adapter is off in this build (libmujoco-dev, libqhull-dev)");
#endif
#if !COSIL_HAVE_BOX2D
  if (requested == "lunarlander-p" || requested == "lunarlander-v")
    throw Error("--domain " + requested + ": the Box2D adapter is off in this build (libbox2d-dev)");
#endif
#if !COSIL_HAVE_BULLET
  if (requested == "block-picking") throw Error("--domain block-picking: the Bullet adapter is off in this build (libbullet-dev)");
#endif
  const std::string domain = opt.choice("domain", names);
  const long steps = opt.integer("steps", 1, 100000000);
  const int repeats = opt.integer("repeats", 1, 100);
  const auto seed = static_cast<std::uint64_t>(opt.integer("seed", 0, 1 << 30));
  std::vector<double> rates;
  EnvRun last;
  const CpuSample before = CpuSample::take();
  const double t0 = now_seconds();
  for (int r = 0; r < repeats; ++r) {
    last = domains().at(domain)(steps, seed + static_cast<std::uint64_t>(r));
    rates.push_back(static_cast<double>(last.steps) / last.seconds);
  }
  const double load = other_load(before, CpuSample::take(), now_seconds() - t0);
  JsonLine j;
  j.field("bench", "env").field("domain", domain).field("steps", steps).field("repeats", repeats)
      .field("env_steps_per_s", median(rates))
      .field("mean_episode_length", last.episodes ? static_cast<double>(last.steps) / static_cast<double>(last.episodes) : 0.0)
      .field("reward_per_step", last.reward_sum / static_cast<double>(last.steps)).field("other_load", load).field("build_flags", COSIL_BUILD_FLAGS);
  std::printf("%s\n", j.str().c_str());
  return 0;
}

}  // namespace cosil::bench
