#include "app.hpp"
#include "cosil/adapters/box2d/lunar_lander.hpp"

namespace cosil::app {
namespace {
// algorithms.md §4.2: 500 iterations (160 x (5 + 500) = 80,800 env steps), ρ 0.2, γ 0.99, lr 3e-4, evaluation of
// 10 episodes every 4 iterations. D̄ = 0.1 squared action units: the released flags give no usable value [D14].
DomainInfo lunarlander_defaults() {
  DomainInfo d;
  d.iterations = 500;
  d.updates_per_step = 0.2;
  d.gamma = 0.99;
  d.lr = 3e-4;
  d.alpha_lr = 3e-4;
  d.eval_interval = 4;
  d.eval_episodes = 10;
  d.target_divergence = 0.1;
  return d;
}
}  // namespace

DomainEntry lunarlander_p_entry() {
  DomainInfo d = lunarlander_defaults();
  d.name = "lunarlander-p";
  d.description = "LunarLander-P (Box2D, 160 steps): sees x, y, angle and leg contacts; must infer the velocities";
  return make_entry<box2d::LunarLanderP, box2d::LunarLanderHeuristic>(d);
}

DomainEntry lunarlander_v_entry() {
  DomainInfo d = lunarlander_defaults();
  d.name = "lunarlander-v";
  d.description = "LunarLander-V (Box2D, 160 steps): sees vx, vy, angular velocity and leg contacts; must infer the pose";
  return make_entry<box2d::LunarLanderV, box2d::LunarLanderHeuristic>(d);
}
}  // namespace cosil::app
