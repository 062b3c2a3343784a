#include "app.hpp"
#include "cosil/envs/car_flag.hpp"

namespace cosil::app {
DomainEntry car_flag_entry() {
  DomainInfo d;
  d.name = "car-flag";
  d.description = "Car-Flag (continuous, 160 steps): find the blue flag, remember heaven's side, drive there";
  d.iterations = 1000;  // 160 x (5 + 1000) = 160,800 env steps
  d.updates_per_step = 1.0;
  d.gamma = 0.9;
  d.lr = 1e-3;
  d.alpha_lr = 1e-3;
  d.eval_interval = 5;
  d.eval_episodes = 20;
  d.target_divergence = 1.0;  // squared action units [D14]
  return make_entry<envs::CarFlag, envs::CarFlagExpert>(d);
}
}  // namespace cosil::app
