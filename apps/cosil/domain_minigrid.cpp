#include "app.hpp"
#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"

namespace cosil::app {
DomainEntry minigrid_memory_entry() {
  return make_entry<envs::MinigridMemory, envs::MinigridMemoryExpert>(
      "minigrid-memory", "Minigrid-Memory S17 (7x7x3 view, 100 steps): remember the cue object, go to its match");
}

DomainEntry minigrid_crossing_entry() {
  return make_entry<envs::MinigridCrossing, envs::MinigridCrossingExpert>(
      "minigrid-crossing", "Minigrid-Crossing S25N10, walls (7x7x3 view, 100 steps): find the openings to the goal");
}
}  // namespace cosil::app
