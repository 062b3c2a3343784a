// Block-Picking's observation without a physics engine (cosil/envs/block_picking_view.hpp): the depth mapping's
// worked values, the pixel grid's orientation, the ray–box intersection, the gripper stamp, the broadcast channels
// and the Perlin noise (docs/domains.md §5.3).
#include <catch2/catch.hpp>

#include <cmath>

#include "cosil/envs/block_picking_view.hpp"
#include "cosil/replay/episode_replay.hpp"

using namespace cosil;
namespace bp = cosil::envs::block_picking;

namespace {
using Obs = std::array<float, bp::observation_size>;

bp::OrientedBox cube(double x, double y, double yaw = 0.0) {
  bp::OrientedBox b;
  b.centre = {x, y, 0.025};
  b.half = {0.025, 0.025, 0.025};
  b.axes = {{{std::cos(yaw), std::sin(yaw), 0}, {-std::sin(yaw), std::cos(yaw), 0}, {0, 0, 1}}};
  return b;
}
float at(const Obs& o, int i, int j, int k) { return o[static_cast<std::size_t>(bp::index(i, j, k))]; }
}  // namespace

TEST_CASE("Block-Picking view: the reference depth mapping's worked values", "[block-picking]") {
  // value = max(depth) − depth = 1 − depth(h): the spec's examples
  CHECK(1.0 - bp::reference_depth(0.05, 0.26) == Approx(0.0583).margin(5e-5));
  CHECK(1.0 - bp::reference_depth(0.05, 0.11) == Approx(0.0529).margin(5e-5));
  CHECK(bp::reference_depth(0.0, 0.2) == Approx(1.0).epsilon(1e-12));  // the ground
  // mildly nonlinear: ≈ h·(1.05 … 1.2) for the heights a block can have under the camera
  for (const double c : {0.07, 0.11, 0.2, 0.31})
    for (const double h : {0.01, 0.025, 0.05}) {
      if (h >= c) continue;
      const double v = 1.0 - bp::reference_depth(h, c);
      INFO("c " << c << ", h " << h);
      CHECK(v / h > 1.0);
      CHECK(v / h < 1.25);
    }
}

TEST_CASE("Block-Picking view: rows follow x, columns follow y, and a block reads its height", "[block-picking]") {
  Obs obs{};
  Rng rng(1);
  bp::View v;
  v.blocks = {cube(0.35, 0.15)};  // near the top rows (small x) and the right columns (large y)
  v.ee = {0.65, -0.15, 0.2};      // the stamp far from the block
  bp::render(v, bp::DepthMapping::linear, {}, rng, obs);
  // pixel centres: x_i = 0.3 + (i + ½)·0.4/84
  CHECK(bp::pixel_x(0) == Approx(0.3 + 0.2 / 84));
  CHECK(bp::pixel_y(83) == Approx(0.2 - 0.2 / 84));
  const int i = static_cast<int>((0.35 - 0.3) / 0.4 * 84), j = static_cast<int>((0.15 + 0.2) / 0.4 * 84);
  CHECK(at(obs, i, j, 0) == Approx(0.05).margin(1e-6));
  CHECK(at(obs, j, i, 0) == 0.0f);  // transposed: the ground
  int covered = 0;
  for (int r = 0; r < 84; ++r)
    for (int c = 0; c < 84; ++c)
      if (at(obs, r, c, 0) > 0.04f && at(obs, r, c, 0) < 0.06f) {  // the block (the stamp holds 0.2)
        ++covered;
        CHECK(std::abs(bp::pixel_x(r) - 0.35) <= 0.025 + 1e-9);
        CHECK(std::abs(bp::pixel_y(c) - 0.15) <= 0.025 + 1e-9);
      }
  // a 0.05 m square covers 0.05/(0.4/84) = 10.5 pixels a side: 10 or 11
  CHECK(covered >= 100);
  CHECK(covered <= 121);
}

TEST_CASE("Block-Picking view: vertical rays meet boxes where they are, rotated or not", "[block-picking]") {
  const bp::OrientedBox flat = cube(0.5, 0.0), turned = cube(0.5, 0.0, M_PI / 4);
  CHECK(bp::vertical_hit(flat, 0.5, 0.0, 0.2) == Approx(0.05));
  CHECK(bp::vertical_hit(flat, 0.524, 0.024, 0.2) == Approx(0.05));
  CHECK(std::isinf(bp::vertical_hit(flat, 0.526, 0.0, 0.2)));
  // yawed by 45°: the corner reaches 0.025·√2 along x, the middle of an edge does not reach (0.5 + 0.026, 0.026)
  CHECK(bp::vertical_hit(turned, 0.5 + 0.035, 0.0, 0.2) == Approx(0.05));
  CHECK(std::isinf(bp::vertical_hit(turned, 0.5 + 0.026, 0.026, 0.2)));
  // a box tilted about x: the ray meets its sloped top between the two top edges' heights
  bp::OrientedBox tilted = cube(0.5, 0.0);
  const double a = 0.2;
  tilted.axes = {{{1, 0, 0}, {0, std::cos(a), std::sin(a)}, {0, -std::sin(a), std::cos(a)}}};
  const double y = 0.01, expected = 0.025 + 0.025 / std::cos(a) + y * std::tan(a);  // on the top face
  CHECK(bp::vertical_hit(tilted, 0.5, y, 0.2) == Approx(expected).epsilon(1e-12));
  // the camera plane inside the box: seen at the plane
  CHECK(bp::vertical_hit(flat, 0.5, 0.0, 0.03) == Approx(0.03));
}

TEST_CASE("Block-Picking view: the gripper stamp's rows and columns for given openings", "[block-picking]") {
  // ee (0.5, 0): px = py = 42; fully open d = int(29.53) = 29: rows 42 − 14 − 3 = 25 and 42 + 14 − 3 = 53, column 39
  bp::Stamp s = bp::gripper_stamp(0.5, 0.0, 1.0);
  CHECK(s.row0 == 25);
  CHECK(s.row1 == 53);
  CHECK(s.col == 39);
  s = bp::gripper_stamp(0.5, 0.0, 0.5);  // d = int(14.77) = 14: rows 42 − 7 − 3, 42 + 7 − 3
  CHECK(s.row0 == 32);
  CHECK(s.row1 == 46);
  s = bp::gripper_stamp(0.5, 0.0, 0.0);  // closed: both squares at 39
  CHECK(s.row0 == 39);
  CHECK(s.row1 == 39);
  s = bp::gripper_stamp(0.3, -0.2, 1.0);  // a corner: px = py = 0, clipped when drawn
  CHECK(s.row0 == -17);
  CHECK(s.col == -3);
  // drawn: p_ee,z in exactly the two 6 × 6 squares, over the heightmap; the broadcast channels everywhere
  Obs obs{};
  Rng rng(1);
  bp::View v;
  v.blocks = {cube(0.5, 0.0)};
  v.ee = {0.5, 0.0, 0.12};
  v.open_ratio = 1.0;
  v.holding = true;
  v.last_reward = 1.0;
  bp::render(v, bp::DepthMapping::reference, {}, rng, obs);
  int stamped = 0;
  for (int i = 0; i < 84; ++i)
    for (int j = 0; j < 84; ++j) {
      const bool in = ((i >= 25 && i < 31) || (i >= 53 && i < 59)) && j >= 39 && j < 45;
      if (in) CHECK(at(obs, i, j, 0) == 0.12f);
      stamped += at(obs, i, j, 0) == 0.12f ? 1 : 0;
      CHECK(at(obs, i, j, 1) == 1.0f);
      CHECK(at(obs, i, j, 2) == 1.0f);
    }
  CHECK(stamped == 72);
  CHECK(at(obs, 42, 42, 0) == Approx(1.0 - bp::reference_depth(0.05, 0.18)).epsilon(1e-6));  // the block, between the fingers
  // clipped at the image's corner: only the parts inside are drawn
  v.ee = {0.3, -0.2, 0.12};
  bp::render(v, bp::DepthMapping::linear, {}, rng, obs);
  stamped = 0;
  for (int i = 0; i < 84; ++i)
    for (int j = 0; j < 84; ++j) stamped += at(obs, i, j, 0) == 0.12f ? 1 : 0;
  CHECK(stamped == 6 * 3);  // the second square's rows 11 … 16 (row1 = 11), its columns 0 … 2 (col = −3)
}

TEST_CASE("Block-Picking view: Perlin depth noise stays in range, is smooth and is drawn afresh", "[block-picking]") {
  Rng rng(7);
  std::array<float, 84 * 84> a{}, b{};
  const double amplitude = 0.01;
  for (const int cells : {2, 6, 12}) {
    bp::perlin(cells, amplitude, rng, a);
    double sum = 0, sq = 0, max_step = 0;
    for (int i = 0; i < 84; ++i)
      for (int j = 0; j < 84; ++j) {
        const double x = a[static_cast<std::size_t>(i * 84 + j)];
        CHECK(std::abs(x) <= amplitude * (1 + 1e-6));
        sum += x, sq += x * x;
        if (i + 1 < 84) max_step = std::max(max_step, std::abs(x - a[static_cast<std::size_t>((i + 1) * 84 + j)]));
        if (j + 1 < 84) max_step = std::max(max_step, std::abs(x - a[static_cast<std::size_t>(i * 84 + j + 1)]));
      }
    const double n = 84.0 * 84.0, sd = std::sqrt(sq / n - (sum / n) * (sum / n));
    INFO("cells " << cells << ", sd " << sd << ", largest step " << max_step);
    CHECK(sd > 0.1 * amplitude);                        // not flat
    CHECK(max_step <= 3.0 * amplitude * cells / 84.0);  // smooth at the lattice's scale
    CHECK(max_step > 0.1 * amplitude * cells / 84.0);
  }
  bp::perlin(6, amplitude, rng, b);
  bp::perlin(6, amplitude, rng, a);
  CHECK(a != b);  // a fresh field per call
  Rng r1(3), r2(3);
  bp::perlin(6, amplitude, r1, a);
  bp::perlin(6, amplitude, r2, b);
  CHECK(a == b);  // from the stream alone
  // in the observation: only channel 0 moves, and the stamp is drawn over the noise
  Obs clean{}, noisy{};
  bp::View v;
  v.blocks = {cube(0.5, 0.12)};
  v.ee = {0.5, 0.0, 0.2};
  bp::render(v, bp::DepthMapping::reference, {}, r1, clean);
  bp::render(v, bp::DepthMapping::reference, {amplitude, 6}, r1, noisy);
  int moved = 0;
  for (int p = 0; p < 84 * 84; ++p) {
    moved += clean[static_cast<std::size_t>(3 * p)] != noisy[static_cast<std::size_t>(3 * p)] ? 1 : 0;
    CHECK(std::abs(clean[static_cast<std::size_t>(3 * p)] - noisy[static_cast<std::size_t>(3 * p)]) <= amplitude * (1 + 1e-5));
    CHECK(clean[static_cast<std::size_t>(3 * p + 1)] == noisy[static_cast<std::size_t>(3 * p + 1)]);
  }
  CHECK(moved > 84 * 84 - 72 - 200);
  CHECK(at(noisy, 25, 39, 0) == 0.2f);
}

TEST_CASE("Block-Picking view: the replay stores an observation packed, exactly, in a third of the bytes", "[block-picking][replay]") {
  using Space = bp::ObservationSpace;
  Rng rng(5);
  bp::View v;
  v.blocks = {cube(0.5, 0.12), cube(0.5, 0.0, 0.1)};
  v.ee = {0.45, 0.05, 0.13};
  v.open_ratio = 0.7;
  v.holding = true;
  v.last_reward = 0.0;
  std::vector<Space::Observation> seen(4);
  for (int t = 0; t < 4; ++t) {
    v.ee[2] -= 0.02;
    v.holding = t % 2 == 0;
    bp::render(v, bp::DepthMapping::reference, {t == 3 ? 0.005 : 0.0, 6}, rng, seen[static_cast<std::size_t>(t)]);
  }
  using Replay = EpisodeReplay<Space, Box<4>>;
  Replay replay(100);
  Replay::EpisodeT e;
  e.begin(seen[0], {0, 0, 0, 0});
  for (int t = 1; t < 4; ++t) e.record({1, 0, 0, -1}, 0.0, false, seen[static_cast<std::size_t>(t)], {0, 0, 0, 0});
  REQUIRE(e.observations.size() == 4u * (84 * 84 + 2));
  replay.add(e);
  EpisodeBatch<float> b;
  replay.pack_episodes({0}, b);
  for (int k = 0; k < 4; ++k)
    for (int i = 0; i < bp::observation_size; ++i)
      REQUIRE(b.observations(i, b.layout.column(k, 0)) == seen[static_cast<std::size_t>(k)][static_cast<std::size_t>(i)]);
  // observations + actions + expert actions + reward + flag, per transition: ≈ 4/3 of one packed observation here
  const double per_observation = (84 * 84 + 2) * 4.0;
  CHECK(replay.bytes_per_transition() < 1.4 * per_observation);
  CHECK(per_observation / (bp::observation_size * 4.0) < 0.34);
  // a channel that is not broadcast cannot be packed exactly: refused
  Space::Observation odd = seen[0];
  odd[static_cast<std::size_t>(bp::index(5, 7, 2))] = 0.5f;
  float out[84 * 84 + 2];
  CHECK_THROWS_WITH(Space::pack(odd, out), Catch::Contains("channel = 2"));
}
