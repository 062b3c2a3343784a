#include <catch2/catch.hpp>

#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"

using namespace cosil;
using namespace cosil::envs;
namespace mg = cosil::envs::minigrid;

namespace {
// the view's cell at (view x, view y): (object, colour, state)
std::array<int, 3> view_cell(const mg::View& v, int x, int y) {
  const std::size_t o = static_cast<std::size_t>((y * 7 + x) * 3);
  return {v[o], v[o + 1], v[o + 2]};
}
}  // namespace

TEST_CASE("MiniGrid view: rotation, walls beyond the grid and occlusion, hand-worked", "[envs][minigrid]") {
  // a 5×5 room (walls on the border), agent at (2, 2) facing east, a green key at (3, 2)
  mg::Grid g(5, 5);
  g.wall_rect(0, 0, 5, 5);
  g.set(3, 2, mg::Cell{mg::key, mg::green, 0});
  const auto v = mg::egocentric_view(g, {2, 2, 0});
  CHECK(view_cell(v, 3, 6) == std::array<int, 3>{1, 0, 0});  // the agent's own cell encodes as empty
  CHECK(view_cell(v, 3, 5) == std::array<int, 3>{5, 1, 0});  // the key right in front
  CHECK(view_cell(v, 3, 4) == std::array<int, 3>{2, 5, 0});  // then the east wall (x = 4)
  CHECK(view_cell(v, 3, 3) == std::array<int, 3>{0, 0, 0});  // behind the wall: unseen
  CHECK(view_cell(v, 2, 6) == std::array<int, 3>{1, 0, 0});  // to the agent's left (north): (2, 1), empty
  CHECK(view_cell(v, 1, 6) == std::array<int, 3>{2, 5, 0});  // (2, 0): the north wall
  CHECK(view_cell(v, 0, 6) == std::array<int, 3>{0, 0, 0});  // beyond it: outside the grid, hidden by the wall
  CHECK(view_cell(v, 5, 6) == std::array<int, 3>{2, 5, 0});  // to the right (south): (2, 4) wall
  // facing north from (2, 2): the key is now on the right, at view (4, 6)
  const auto n = mg::egocentric_view(g, {2, 2, 3});
  CHECK(view_cell(n, 4, 6) == std::array<int, 3>{5, 1, 0});
  CHECK(view_cell(n, 3, 5) == std::array<int, 3>{1, 0, 0});  // (2, 1)
  CHECK(view_cell(n, 3, 4) == std::array<int, 3>{2, 5, 0});  // (2, 0)
}

TEST_CASE("MiniGrid moves: turns, blocked forward, keys are not overlappable", "[envs][minigrid]") {
  mg::Grid g(5, 5);
  g.wall_rect(0, 0, 5, 5);
  g.set(3, 2, mg::Cell{mg::key, mg::green, 0});
  mg::Pose p{2, 2, 0};
  CHECK(mg::move(g, p, mg::forward) == p);  // the key blocks
  CHECK(mg::move(g, p, mg::turn_left).dir == 3);
  CHECK(mg::move(g, p, mg::turn_right).dir == 1);
  CHECK(mg::move(g, {2, 2, 1}, mg::forward) == mg::Pose{2, 3, 1});
  CHECK(mg::move(g, {2, 3, 1}, mg::forward) == mg::Pose{2, 3, 1});  // the south wall
  CHECK_THROWS_AS(mg::move(g, p, 3), Error);
}

TEST_CASE("Minigrid-Memory: layout, rewards and termination", "[envs][minigrid-memory]") {
  MinigridMemory env;
  Rng rng(1);
  for (int ep = 0; ep < 200; ++ep) {
    env.reset(rng);
    const auto& s = env.state();
    const int he = s.success.x - 1;  // hallway_end
    CHECK(he >= 4);
    CHECK(he <= 14);
    CHECK(s.pose.y == 8);
    CHECK(s.pose.x >= 1);
    CHECK(s.pose.x <= he);
    CHECK(s.pose.dir == 0);
    CHECK((s.cue == mg::key || s.cue == mg::ball));
    CHECK(s.grid.get(1, 7).object == s.cue);
    // the success cell is next to the object that matches the cue
    const int above = s.grid.get(he + 1, 6).object;
    CHECK((s.success.y == 7) == (above == s.cue));
    CHECK(s.failure.y == 16 - s.success.y);
  }
  // an agent that only turns: −0.05 per step, truncated at 100
  env.reset(rng);
  double ret = 0;
  Step<MinigridMemory::Observation> st;
  for (int t = 0; t < 100; ++t) {
    st = env.step(mg::turn_left);
    ret += st.reward;
  }
  CHECK(st.truncated);
  CHECK_FALSE(st.terminated);
  CHECK(ret == Approx(-5.0));
}

TEST_CASE("Minigrid-Memory: the state expert always reaches the matching object (1000 episodes)", "[envs][minigrid-memory]") {
  MinigridMemory env;
  MinigridMemoryExpert expert;
  Rng rng(2);
  int successes = 0;
  for (int ep = 0; ep < 1000; ++ep) {
    env.reset(rng);
    Step<MinigridMemory::Observation> st;
    int steps = 0;
    do {
      st = env.step(expert(env.state()));
      ++steps;
    } while (!st.done());
    if (st.success) {
      CHECK(st.reward == Approx(5.0));
      ++successes;
    }
  }
  CHECK(successes == 1000);
}

TEST_CASE("Minigrid-Memory: the wrong object costs 5 and ends the episode", "[envs][minigrid-memory]") {
  MinigridMemory env;
  Rng rng(3);
  env.reset(rng);
  const auto fail = env.state().failure;
  // walk to the failure cell with the expert's search aimed at it
  Step<MinigridMemory::Observation> st;
  do {
    const int a = mg::shortest_path_action(
        env.state().grid, env.state().pose, [](const mg::Cell& c) { return c.object == mg::empty; },
        [&](int x, int y) { return x == fail.x && y == fail.y; });
    st = env.step(a);
  } while (!st.done());
  CHECK(st.terminated);
  CHECK_FALSE(st.success);
  CHECK(st.reward == Approx(-5.0));
}

TEST_CASE("Minigrid-Crossing: 10 rivers with one opening each on the way; the expert reaches the goal", "[envs][minigrid-crossing]") {
  MinigridCrossing env;
  MinigridCrossingExpert expert;
  Rng rng(4);
  int successes = 0, total_steps = 0;
  const int episodes = 1000;
  for (int ep = 0; ep < episodes; ++ep) {
    env.reset(rng);
    const auto& g = env.state().grid;
    CHECK(g.get(23, 23).object == mg::goal);
    CHECK(env.state().pose == mg::Pose{1, 1, 0});
    int rivers = 0;
    for (int k = 2; k <= 22; k += 2) {
      int walls_v = 0, walls_h = 0;
      for (int t = 1; t <= 23; ++t) {
        walls_v += g.get(k, t).object == mg::wall;
        walls_h += g.get(t, k).object == mg::wall;
      }
      rivers += walls_v >= 20;
      rivers += walls_h >= 20;
    }
    CHECK(rivers == 10);
    Step<MinigridCrossing::Observation> st;
    int steps = 0;
    do {
      st = env.step(expert(env.state()));
      ++steps;
    } while (!st.done());
    successes += st.success;
    total_steps += steps;
    if (st.success) CHECK(st.reward == 1.0);
  }
  INFO("mean expert episode length " << static_cast<double>(total_steps) / episodes);
  CHECK(successes == episodes);
}

TEST_CASE("Minigrid domains: same seed, same episode", "[envs][minigrid]") {
  MinigridMemory a, b;
  MinigridCrossing c, d;
  Rng ra(7), rb(7), rc(8), rd(8);
  CHECK(a.reset(ra) == b.reset(rb));
  CHECK(c.reset(rc) == d.reset(rd));
  for (int t = 0; t < 30; ++t) {
    const int act = t % 3;
    CHECK(a.step(act).observation == b.step(act).observation);
    CHECK(c.step(act).observation == d.step(act).observation);
  }
}
