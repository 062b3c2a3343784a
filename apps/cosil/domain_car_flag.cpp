#include "app.hpp"
#include "cosil/envs/car_flag.hpp"

namespace cosil::app {
DomainEntry car_flag_entry() {
  return make_entry<envs::CarFlag, envs::CarFlagExpert>(
      "car-flag", "Car-Flag (continuous, 160 steps): find the blue flag, remember heaven's side, drive there");
}
}  // namespace cosil::app
