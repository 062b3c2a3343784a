#include "app.hpp"
#include "cosil/adapters/bullet/block_picking.hpp"

namespace cosil::app {
DomainEntry block_picking_entry() {
  return make_entry<bullet::BlockPicking, bullet::BlockPickingExpert>(
      "block-picking", "Block-Picking (Bullet, 84x84x3 depth image, 50 steps): probe two blocks, pick the movable one");
}
}  // namespace cosil::app
