#include "app.hpp"
#include "cosil/adapters/box2d/lunar_lander.hpp"

namespace cosil::app {
DomainEntry lunarlander_p_entry() {
  return make_entry<box2d::LunarLanderP, box2d::LunarLanderHeuristic>(
      "lunarlander-p", "LunarLander-P (Box2D, 160 steps): sees x, y, angle and leg contacts; must infer the velocities");
}

DomainEntry lunarlander_v_entry() {
  return make_entry<box2d::LunarLanderV, box2d::LunarLanderHeuristic>(
      "lunarlander-v", "LunarLander-V (Box2D, 160 steps): sees vx, vy, angular velocity and leg contacts; must infer the pose");
}
}  // namespace cosil::app
