// cosil/train/config.hpp — the training loop's settings (docs/algorithms.md §3.6, §3.7), with the paper's
// common defaults, validated when a Trainer is built (a bad value names itself), and their field list.
#pragma once

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <type_traits>

#include "cosil/core/error.hpp"

namespace cosil {

struct TrainConfig {
  int warmup_episodes = 5;        ///< n_init: uniform-random episodes (counted in L_max steps)
  int iterations = 1000;          ///< n_iter: one episode each
  long env_steps = 0;             ///< N_total; 0 = L_max·(n_init + n_iter) (§3.6)
  double updates_per_step = 1.0;  ///< ρ
  int batch_episodes = 32;        ///< B
  int envs = 1;                   ///< environments stepped together while collecting (on-policy: the rollout; off-policy: an iteration plays one episode per environment)
  long replay_capacity = 1'000'000;  ///< in transitions
  int eval_interval = 5;          ///< evaluate every this many iterations (§3.7)
  int eval_episodes = 20;         ///< K deterministic episodes
  int eval_envs = 32;             ///< at most this many evaluation episodes side by side, one batched forward per step
  int checkpoint_every = 100;     ///< iterations between checkpoints (and one at the end)
  std::uint64_t seed = 0;
  std::filesystem::path out;      ///< run folder ("" = write nothing)
  bool progress_line = true;      ///< on the terminal, if stderr is one
  bool resume = false;            ///< continue the run in `out` from its checkpoint (Trainer::restore)

  void validate() const {
    require(warmup_episodes >= 0, "warmup_episodes", warmup_episodes, "must be >= 0");
    require(iterations >= 0, "iterations", iterations, "must be >= 0");
    require(env_steps >= 0, "env_steps", env_steps, "must be >= 0");
    require(std::isfinite(updates_per_step) && updates_per_step > 0, "updates_per_step", updates_per_step, "must be > 0");
    require(batch_episodes >= 1, "batch_episodes", batch_episodes, "must be >= 1");
    require(envs >= 1 && envs <= 4096, "envs", envs, "must be in [1, 4096]");
    require(replay_capacity >= 1, "replay_capacity", replay_capacity, "must be >= 1");
    require(eval_interval >= 1, "eval_interval", eval_interval, "must be >= 1");
    require(eval_episodes >= 1, "eval_episodes", eval_episodes, "must be >= 1");
    require(eval_envs >= 1 && eval_envs <= 4096, "eval_envs", eval_envs, "must be in [1, 4096] (1: one episode at a time)");
    require(checkpoint_every >= 1, "checkpoint_every", checkpoint_every, "must be >= 1");
  }
};

/// Every field of a TrainConfig that defines a run (the output folder, the terminal display and resume excepted), in one
/// place: `v(name, member, help)`, as visit_fields(LearnerConfig&) (cosil/train/run_record.hpp).
template <class C, class V>
  requires std::is_same_v<std::remove_const_t<C>, TrainConfig>
void visit_fields(C& c, V&& v) {
  v("warmup_episodes", c.warmup_episodes, "n_init: uniform-random warm-up episodes (counted in episode limits)");
  v("iterations", c.iterations, "n_iter: iterations of one episode each");
  v("env_steps", c.env_steps, "N_total, the environment-step budget (0: limit x (warm-up + iterations))");
  v("updates_per_step", c.updates_per_step, "rho: gradient updates per collected environment step");
  v("batch_episodes", c.batch_episodes, "B: episodes per batch (transitions for the Markovian methods; the rollout of the on-policy methods)");
  v("envs", c.envs, "environments stepped together, one batched forward per step (off-policy: an iteration plays one episode per environment)");
  v("replay_capacity", c.replay_capacity, "replay capacity in transitions");
  v("eval_interval", c.eval_interval, "evaluate every this many iterations");
  v("eval_episodes", c.eval_episodes, "K deterministic evaluation episodes");
  v("eval_envs", c.eval_envs, "at most this many evaluation episodes side by side, one batched forward per step (1: one at a time)");
  v("checkpoint_every", c.checkpoint_every, "checkpoint every this many iterations (and at the end); --resume continues from it");
  v("seed", c.seed, "seed of initialisation, rollouts and updates (evaluation uses seed + 1)");
}

}  // namespace cosil
