#include "app.hpp"
#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"

namespace cosil::app {
namespace {
// Minigrid settings are provisional (algorithms.md §4.2, §5 item 5): the Bumps-2D schedule, γ 0.99, 10 eval episodes.
DomainInfo minigrid_defaults() {
  DomainInfo d;
  d.iterations = 1000;  // 100 x (5 + 1000) = 100,500 env steps
  d.updates_per_step = 1.0;
  d.gamma = 0.99;
  d.lr = 3e-4;
  d.alpha_lr = 3e-4;
  d.eval_interval = 5;
  d.eval_episodes = 10;
  d.sac_target_ratio = 0.7;  // H-bar = 0.7 ln 3 = 0.769 nats
  return d;
}
}  // namespace

DomainEntry minigrid_memory_entry() {
  DomainInfo d = minigrid_defaults();
  d.name = "minigrid-memory";
  d.description = "Minigrid-Memory S17 (7x7x3 view, 100 steps): remember the cue object, go to its match";
  d.target_divergence = 1.0;  // nats
  return make_entry<envs::MinigridMemory, envs::MinigridMemoryExpert>(d);
}

DomainEntry minigrid_crossing_entry() {
  DomainInfo d = minigrid_defaults();
  d.name = "minigrid-crossing";
  d.description = "Minigrid-Crossing S25N10, walls (7x7x3 view, 100 steps): find the openings to the goal";
  d.target_divergence = 0.0;  // the paper's setting for this domain
  return make_entry<envs::MinigridCrossing, envs::MinigridCrossingExpert>(d);
}
}  // namespace cosil::app
