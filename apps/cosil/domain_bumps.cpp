#include "app.hpp"
#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/adapters/mujoco/bumps_2d.hpp"
#include "cosil/adapters/mujoco/bumps_2d_penalty.hpp"

namespace cosil::app {
DomainEntry bumps_1d_entry() {
  return make_entry<mujoco::Bumps1D, mujoco::Bumps1DExpert>(
      "bumps-1d", "Bumps-1D (MuJoCo, 100 steps): feel both bumps with the soft finger, push the right one right");
}

DomainEntry bumps_2d_entry() {
  return make_entry<mujoco::Bumps2D, mujoco::Bumps2DExpert>(
      "bumps-2d", "Bumps-2D (MuJoCo, 100 steps): touch both bumps, then stay on the large one");
}

DomainEntry bumps_2d_penalty_entry() {
  return make_entry<mujoco::Bumps2DPenalty, mujoco::Bumps2DExpert>(
      "bumps-2d-penalty", "Bumps-2D with a penalty (MuJoCo, 100 steps): -100 for staying on the large bump too early");
}
}  // namespace cosil::app
