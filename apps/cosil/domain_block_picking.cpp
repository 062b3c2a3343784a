#include "app.hpp"
#include "cosil/adapters/bullet/block_picking.hpp"

namespace cosil::app {
DomainEntry block_picking_entry() {
  return make_entry<bullet::BlockPicking, bullet::BlockPickingExpert>(
      "block-picking", "Block-Picking (Bullet, 84x84x3 depth image, 50 steps): probe two blocks, pick the movable one");
}
DomainEntry block_picking_sim2real_entry() {
  return make_entry<bullet::BlockPickingSim2Real, bullet::BlockPickingExpert>(
      "block-picking-sim2real", "Block-Picking with the sim-to-real noise (block pose noise at reset, Perlin noise on the depth)");
}
}  // namespace cosil::app
