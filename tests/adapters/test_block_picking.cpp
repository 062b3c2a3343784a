// Block-Picking on Bullet (cosil/adapters/bullet/block_picking.hpp): the rules of docs/domains.md §5.4–§5.5 on
// hand-worked cases, the renderer against Bullet's own ray test, the expert, determinism and the noise option.
#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "cosil/adapters/bullet/block_picking.hpp"
#include "cosil/core/check_env.hpp"

using namespace cosil;
using bullet::BlockPicking;
using bullet::BlockPickingExpert;
using bullet::BlockPickingOptions;
namespace bp = cosil::envs::block_picking;

namespace {
using Action = BlockPicking::ActionSpace::Action;
using Obs = BlockPicking::Observation;

/// Resets `env` with the first seed from `seed` on whose episode the movable block is in `slot` (0 = A, 1 = B).
Obs reset_with_slot(BlockPicking& env, int slot, std::uint64_t seed = 1) {
  for (;; ++seed) {
    Rng rng(seed);
    Obs o = env.reset(rng);
    if (env.movable_slot() == slot) return o;
  }
}
/// An action moving by (dx, dy, dz) metres (each within ±0.05) with the gripper open or closed.
Action move(double dx, double dy, double dz, bool open) {
  return {open ? 1.0f : -1.0f, static_cast<float>(dx / 0.05), static_cast<float>(dy / 0.05), static_cast<float>(dz / 0.05)};
}
/// Steps until the end effector is within 2 mm of (x, y, z) (or 20 steps), keeping the opening; the last step.
Step<Obs> go_to(BlockPicking& env, double x, double y, double z, bool open) {
  Step<Obs> st{};
  for (int k = 0; k < 20; ++k) {
    const auto e = env.end_effector();
    const double dx = std::clamp(x - e[0], -0.05, 0.05), dy = std::clamp(y - e[1], -0.05, 0.05), dz = std::clamp(z - e[2], -0.05, 0.05);
    st = env.step(move(dx, dy, dz, open));
    const auto f = env.end_effector();
    if (st.done() || std::hypot(f[0] - x, f[1] - y, f[2] - z) < 2e-3) break;
  }
  return st;
}
double slot_y(int slot) { return slot == 0 ? BlockPicking::slot_a[1] : BlockPicking::slot_b[1]; }
}  // namespace

TEST_CASE("Block-Picking: the start, the workspace clipping and the truncation at 50", "[block-picking][bullet]") {
  BlockPicking env;
  reset_with_slot(env, 0);
  const auto e = env.end_effector();
  CHECK(e[0] == Approx(0.5).margin(1e-4));
  CHECK(e[1] == Approx(0.0).margin(1e-4));
  CHECK(e[2] == Approx(0.2).margin(1e-4));
  CHECK(env.opening() == Approx(1.0).margin(1e-3));
  CHECK(env.block_centre(0)[1] == Approx(0.12).margin(1e-4));  // slot A: the movable block
  // pushing past the workspace's corners: the target is clipped, the end effector stops at the box
  Step<Obs> st{};
  // (each step moves from where the last one ended, within 1e-3 of its target: 10 steps for 0.4 m)
  for (int t = 0; t < 10; ++t) st = env.step({1, 1, -1, 1});
  auto f = env.end_effector();
  CHECK(f[0] == Approx(0.7).margin(2e-3));
  CHECK(f[1] == Approx(-0.2).margin(2e-3));
  CHECK(f[2] == Approx(0.25).margin(2e-3));
  for (int t = 0; t < 10; ++t) st = env.step({1, -1, 1, -1});
  f = env.end_effector();
  CHECK(f[0] == Approx(0.3).margin(2e-3));
  CHECK(f[1] == Approx(0.2).margin(2e-3));
  CHECK(f[2] == Approx(0.01).margin(2e-3));
  CHECK_FALSE(st.done());
  int t = 20;
  while (!st.done()) {
    st = env.step({1, 0, 0, 0});
    ++t;
  }
  CHECK(t == 50);
  CHECK(st.truncated);
  CHECK_FALSE(st.terminated);
  CHECK(st.reward == 0.0);
}

TEST_CASE("Block-Picking: the fixed block stops the gripper", "[block-picking][bullet]") {
  BlockPicking env;
  for (const int movable : {0, 1}) {
    reset_with_slot(env, movable);
    const int fixed = 1 - movable;
    // closed fingers straight down onto the fixed block's centre: they rest on its top (0.05), not at 0.01
    go_to(env, 0.5, slot_y(fixed), 0.15, false);
    go_to(env, 0.5, slot_y(fixed), 0.01, false);
    const auto e = env.end_effector();
    INFO("movable slot " << movable);
    CHECK(e[2] == Approx(0.05).margin(2e-3));
    CHECK(env.block_centre(fixed)[2] == Approx(0.025).margin(1e-6));
    // and sideways: the fingers, low beside it, cannot pass through it
    go_to(env, 0.5, slot_y(fixed) + 0.09, 0.05, false);
    go_to(env, 0.5, slot_y(fixed) + 0.09, 0.02, false);
    go_to(env, 0.5, slot_y(fixed), 0.02, false);
    CHECK(env.end_effector()[1] > slot_y(fixed) + 0.025);
    CHECK(env.block_centre(fixed)[1] == Approx(slot_y(fixed)).margin(1e-6));
  }
}

TEST_CASE("Block-Picking: closing on the movable block holds it, lifting it above 0.08 m succeeds", "[block-picking][bullet]") {
  BlockPicking env;
  for (const int movable : {0, 1}) {
    reset_with_slot(env, movable);
    go_to(env, 0.5, slot_y(movable), 0.07, true);
    Step<Obs> st = go_to(env, 0.5, slot_y(movable), 0.025, true);
    CHECK_FALSE(env.holding());
    st = env.step(move(0, 0, 0, false));  // close
    INFO("movable slot " << movable);
    REQUIRE(env.holding());
    CHECK(env.opening() == Approx(0.05 / BlockPicking::g_max).margin(0.02));
    CHECK(st.observation[static_cast<std::size_t>(bp::index(10, 10, 1))] == 1.0f);  // the holding channel
    CHECK_FALSE(st.done());
    st = env.step(move(0, 0, 0.05, false));  // 0.075: not yet
    CHECK(env.holding());
    CHECK_FALSE(st.done());
    CHECK(env.block_centre(movable)[2] == Approx(0.075).margin(3e-3));  // carried
    st = env.step(move(0, 0, 0.05, false));  // 0.125 > 0.08
    CHECK(st.terminated);
    CHECK(st.success);
    CHECK(st.reward == 1.0);
    CHECK(st.observation[static_cast<std::size_t>(bp::index(0, 0, 2))] == 1.0f);  // the last-reward channel
  }
}

TEST_CASE("Block-Picking: closing on the fixed block holds it, but lifting slides off", "[block-picking][bullet]") {
  BlockPicking env;
  for (const int movable : {0, 1}) {
    const int fixed = 1 - movable;
    reset_with_slot(env, movable);
    go_to(env, 0.5, slot_y(fixed), 0.07, true);
    go_to(env, 0.5, slot_y(fixed), 0.025, true);
    env.step(move(0, 0, 0, false));
    INFO("movable slot " << movable);
    CHECK(env.holding());  // squeezed: it counts as held (§5.4 step 4)
    bool success = false, still_held = true;
    for (int t = 0; t < 4; ++t) {
      const auto st = env.step(move(0, 0, 0.05, false));
      success = success || st.success;
      still_held = env.holding();
    }
    CHECK_FALSE(success);
    CHECK_FALSE(still_held);
    CHECK(env.end_effector()[2] > 0.15);  // the gripper went up, without the block
    CHECK(env.block_centre(fixed)[2] == Approx(0.025).margin(1e-6));
  }
}

TEST_CASE("Block-Picking: a block pushed out of the workspace ends the episode with 0", "[block-picking][bullet]") {
  BlockPicking env;
  reset_with_slot(env, 1);  // movable in B (y = 0), fixed in A (y = 0.12)
  go_to(env, 0.5, 0.05, 0.1, false);
  go_to(env, 0.5, 0.05, 0.02, false);
  Step<Obs> st{};
  int t = 0;
  for (; t < 10 && !st.done(); ++t) st = env.step(move(0, -0.05, 0, false));  // push it towards y = −0.2 and beyond
  CHECK(st.terminated);
  CHECK_FALSE(st.success);
  CHECK(st.reward == 0.0);
  CHECK(env.block_centre(1)[1] <= -0.2);
}

TEST_CASE("Block-Picking: the renderer sees what Bullet's ray test sees", "[block-picking][bullet]") {
  for (const bool noise : {false, true}) {
    BlockPicking env(BlockPickingOptions{.noise = noise});
    Rng rng(11);
    env.reset(rng);
    const std::vector<bp::OrientedBox> boxes = env.blocks();
    for (const double c : {0.26, 0.07}) {
      std::array<float, 84 * 84> h{};
      bp::heightmap(boxes, c, h);
      int differ = 0, seen = 0;
      for (int i = 0; i < 84; ++i)
        for (int j = 0; j < 84; ++j) {
          const double mine = h[static_cast<std::size_t>(i * 84 + j)], theirs = std::min(env.bullet_ray_height(bp::pixel_x(i), bp::pixel_y(j), c), c);
          seen += mine > 0 ? 1 : 0;
          differ += std::abs(mine - theirs) > 1e-4 ? 1 : 0;
        }
      INFO("noise " << noise << ", c " << c);
      CHECK(seen > 150);
      CHECK(differ <= 10);  // a few rays grazing an edge (Bullet rounds a box's edges by its 1 mm margin)
    }
  }
}

TEST_CASE("Block-Picking: the expert succeeds in about 6-7 steps; always picking slot A, about half the time", "[block-picking][bullet]") {
  BlockPicking env;
  Rng rng(2024);
  int successes = 0, steps = 0;
  std::array<int, 2> slots{};
  const int episodes = 500;
  for (int e = 0; e < episodes; ++e) {
    env.reset(rng);
    ++slots[static_cast<std::size_t>(env.movable_slot())];
    Step<Obs> st{};
    int t = 0;
    do {
      st = env.step(BlockPickingExpert{}(env.state()));
      ++t;
    } while (!st.done());
    successes += st.success ? 1 : 0;
    steps += t;
  }
  CHECK(successes >= 495);
  CHECK(static_cast<double>(steps) / episodes >= 5.5);
  CHECK(static_cast<double>(steps) / episodes <= 7.5);
  CHECK(slots[0] > 200);  // A or B with probability ½ each [D13]
  CHECK(slots[1] > 200);
  // the expert's rule aimed at slot A, whatever the truth
  int picked = 0;
  for (int e = 0; e < 200; ++e) {
    env.reset(rng);
    Step<Obs> st{};
    do {
      BlockPicking::State s = env.state();
      s.block = {0.5f, 0.12f, 0.025f};
      st = env.step(BlockPickingExpert{}(s));
    } while (!st.done());
    picked += st.success ? 1 : 0;
  }
  CHECK(picked > 70);
  CHECK(picked < 130);
}

TEST_CASE("Block-Picking: same seed, same episode; noise changes the observations, not the rules", "[block-picking][bullet]") {
  const auto run = [](BlockPickingOptions options, std::uint64_t seed) {
    BlockPicking env(options);
    Rng rng(seed);
    std::vector<Obs> seen{env.reset(rng)};
    Rng acting(seed + 100);
    for (int t = 0; t < 12; ++t) {
      Action a = BlockPicking::ActionSpace::sample(acting);
      const auto st = env.step(a);
      seen.push_back(st.observation);
      if (st.done()) break;
    }
    return seen;
  };
  const auto a = run({}, 5);
  {  // whatever ran before in this process
    BlockPicking other;
    Rng r(99);
    other.reset(r);
    for (int t = 0; t < 10; ++t) other.step({-1, 0.3f, -0.2f, -1});
  }
  CHECK(run({}, 5) == a);
  CHECK(run({}, 6) != a);
  const auto noisy = run({.noise = true}, 5);
  CHECK(noisy != a);
  CHECK(run({.noise = true}, 5) == noisy);
  // with noise the expert still picks (blocks moved by ≤ 1 cm and turned by ≤ 0.15 rad)
  BlockPicking env({.noise = true});
  Rng rng(8);
  int successes = 0;
  for (int e = 0; e < 100; ++e) {
    env.reset(rng);
    Step<Obs> st{};
    do st = env.step(BlockPickingExpert{}(env.state()));
    while (!st.done());
    successes += st.success ? 1 : 0;
  }
  CHECK(successes >= 95);
  // linear depth: channel 0 holds the heights themselves
  BlockPicking linear({.depth = bp::DepthMapping::linear});
  Rng r3(1);
  const Obs o = linear.reset(r3);
  float highest = 0;
  for (int i = 0; i < 84; ++i)
    for (int j = 0; j < 84; ++j)
      if (j < 30 || j > 50) highest = std::max(highest, o[static_cast<std::size_t>(bp::index(i, j, 0))]);  // off the stamp's columns
  CHECK(highest == Approx(0.05).margin(1e-5));
}

TEST_CASE("Block-Picking: check_env finds nothing wrong; bad input is refused by name", "[block-picking][bullet]") {
  BlockPicking env;
  Rng rng(3);
  BlockPickingExpert expert;
  const auto report = check_env(env, expert, rng);
  INFO(report.text());
  CHECK(report.problems.empty());
  BlockPicking fresh;
  CHECK_THROWS_WITH(fresh.step({0, 0, 0, 0}), Catch::Contains("before reset"));
  env.reset(rng);
  CHECK_THROWS_WITH(env.step({std::nanf(""), 0, 0, 0}), Catch::Contains("Block-Picking action = nan"));
  CHECK_THROWS_WITH(BlockPicking({.perlin_amplitude = -1}), Catch::Contains("perlin_amplitude = -1"));
  CHECK_THROWS_WITH(BlockPicking({.perlin_cells = 0}), Catch::Contains("perlin_cells = 0"));
}
