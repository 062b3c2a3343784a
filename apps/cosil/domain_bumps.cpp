#include "app.hpp"
#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/adapters/mujoco/bumps_2d.hpp"

namespace cosil::app {
// algorithms.md §4.2: γ 0.9, lr 3e-4, 20 evaluation episodes every 5 iterations, D̄ = 1 nat; SAC-D's target
// entropy ratio 0.7.
DomainEntry bumps_1d_entry() {
  DomainInfo d;
  d.name = "bumps-1d";
  d.description = "Bumps-1D (MuJoCo, 100 steps): feel both bumps with the soft finger, push the right one right";
  d.iterations = 500;  // 100 x (5 + 500) = 50,500 env steps
  d.updates_per_step = 1.0;
  d.gamma = 0.9;
  d.lr = 3e-4;
  d.alpha_lr = 1e-3;
  d.eval_interval = 5;
  d.eval_episodes = 20;
  d.target_divergence = 1.0;
  return make_entry<mujoco::Bumps1D, mujoco::Bumps1DExpert>(d);
}

DomainEntry bumps_2d_entry() {
  DomainInfo d;
  d.name = "bumps-2d";
  d.description = "Bumps-2D (MuJoCo, 100 steps): touch both bumps, then stay on the large one";
  d.iterations = 1000;  // 100 x (5 + 1000) = 100,500 env steps
  d.updates_per_step = 1.0;
  d.gamma = 0.9;
  d.lr = 3e-4;
  d.alpha_lr = 3e-4;
  d.eval_interval = 5;
  d.eval_episodes = 20;
  d.target_divergence = 1.0;
  return make_entry<mujoco::Bumps2D, mujoco::Bumps2DExpert>(d);
}
}  // namespace cosil::app
