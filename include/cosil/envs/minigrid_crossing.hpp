// cosil/envs/minigrid_crossing.hpp — Minigrid-Crossing, SimpleCrossing S25N10 (docs/domains.md §7).
//
// A 25×25 room crossed by 10 rivers of walls (the paper's "stone"; lava as an option), each with one opening
// on a random path from the top-left start to the goal in the bottom-right corner; the agent sees a 7×7 view.
// The state expert walks the shortest path; the optimal history policy takes similar paths (a small
// optimality gap, where the paper finds BC ahead of COSIL with D̄ = 0).
#pragma once

#include <algorithm>

#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"
#include "cosil/envs/minigrid/grid.hpp"

namespace cosil::envs {

struct MinigridCrossingOptions {
  bool lava = false;             ///< lava rivers instead of walls
  bool minigrid_reward = false;  ///< 1 − 0.9·t/2500 on success instead of 1
};

class MinigridCrossing {
 public:
  using ActionSpace = Discrete<3>;
  using ObservationSpace = cosil::ObservationSpace<std::uint8_t, 7, 7, 3>;
  using Observation = ObservationSpace::Observation;
  static constexpr int size = 25, crossings = 10, limit = 100, internal_max_steps = 4 * 25 * 25;
  struct State {
    minigrid::Grid grid;
    minigrid::Pose pose;
    /// [x, y, direction] scaled to [0, 1], then one flag per interior cell (1: an obstacle), row by row: what an
    /// asymmetric critic reads. 532 floats, ≈ 2.1 kB a replayed step.
    std::array<float, 3 + (size - 2) * (size - 2)> features() const {
      std::array<float, 3 + (size - 2) * (size - 2)> f{};
      const float n = static_cast<float>(size - 1);
      f[0] = pose.x / n, f[1] = pose.y / n, f[2] = pose.dir / 3.0f;
      std::size_t i = 3;
      for (int y = 1; y < size - 1; ++y)
        for (int x = 1; x < size - 1; ++x) {
          const auto type = grid.get(x, y).object;
          f[i++] = type == minigrid::wall || type == minigrid::lava ? 1.0f : 0.0f;
        }
      return f;
    }
  };

  /// As Minigrid-Memory's (provisional, docs/algorithms.md §4.2), with the paper's D̄ = 0 for this domain.
  static constexpr PaperDefaults paper_defaults{.iterations = 1000, .updates_per_step = 1.0, .gamma = 0.99, .lr = 3e-4,
                                                .alpha_lr = 3e-4, .eval_interval = 5, .eval_episodes = 10,
                                                .target_divergence = 0.0, .target_entropy_ratio = 0.7};

  explicit MinigridCrossing(MinigridCrossingOptions options = {}) : options_(options) {}

  Observation reset(Rng& rng) {
    using namespace minigrid;
    State s;
    s.grid = Grid(size, size);
    Grid& g = s.grid;
    g.wall_rect(0, 0, size, size);
    s.pose = {1, 1, 0};
    g.set(size - 2, size - 2, Cell{goal, green, 0});
    const Cell obstacle = options_.lava ? Cell{lava, red, 0} : wall_cell();
    // rivers: (vertical, i) and (horizontal, j) for i, j = 2, 4, …, 22; shuffle, keep 10
    std::vector<std::pair<bool, int>> rivers;
    for (int i = 2; i < size - 2; i += 2) rivers.push_back({true, i});
    for (int j = 2; j < size - 2; j += 2) rivers.push_back({false, j});
    shuffle(rivers, rng);
    rivers.resize(crossings);
    std::vector<int> rivers_v, rivers_h;
    for (const auto& [vertical, k] : rivers) (vertical ? rivers_v : rivers_h).push_back(k);
    std::sort(rivers_v.begin(), rivers_v.end());
    std::sort(rivers_h.begin(), rivers_h.end());
    for (int j : rivers_h)
      for (int x = 1; x < size - 1; ++x) g.set(x, j, obstacle);
    for (int i : rivers_v)
      for (int y = 1; y < size - 1; ++y) g.set(i, y, obstacle);
    // a random path of openings from the first room to the last
    std::vector<char> path;  // 1: cross a vertical river (move right, "h"), 0: a horizontal one ("v")
    path.insert(path.end(), rivers_v.size(), 1);
    path.insert(path.end(), rivers_h.size(), 0);
    shuffle(path, rng);
    std::vector<int> limits_v{0}, limits_h{0};
    limits_v.insert(limits_v.end(), rivers_v.begin(), rivers_v.end());
    limits_v.push_back(size - 1);
    limits_h.insert(limits_h.end(), rivers_h.begin(), rivers_h.end());
    limits_h.push_back(size - 1);
    std::size_t room_i = 0, room_j = 0;
    for (const char h : path) {
      if (h) {
        const int x = limits_v[room_i + 1];
        const int y = static_cast<int>(rng.integer(limits_h[room_j] + 1, limits_h[room_j + 1] - 1));
        g.set(x, y, Cell{});
        ++room_i;
      } else {
        const int x = static_cast<int>(rng.integer(limits_v[room_i] + 1, limits_v[room_i + 1] - 1));
        const int y = limits_h[room_j + 1];
        g.set(x, y, Cell{});
        ++room_j;
      }
    }
    s_ = std::move(s);
    steps_ = 0;
    return minigrid::egocentric_view(s_.grid, s_.pose);
  }

  Step<Observation> step(const int& action) {
    require(ActionSpace::contains(action), "Minigrid-Crossing action", action, "must be 0, 1 or 2");
    ++steps_;
    s_.pose = minigrid::move(s_.grid, s_.pose, action);
    Step<Observation> st;
    const auto here = s_.grid.get(s_.pose.x, s_.pose.y).object;
    if (here == minigrid::goal) {
      st.reward = options_.minigrid_reward ? 1.0 - 0.9 * steps_ / internal_max_steps : 1.0;
      st.success = true;
      st.terminated = true;
    } else if (here == minigrid::lava) {
      st.terminated = true;
    }
    st.truncated = !st.terminated && steps_ >= limit;
    st.observation = minigrid::egocentric_view(s_.grid, s_.pose);
    return st;
  }

  int episode_limit() const { return limit; }
  const State& state() const { return s_; }

 private:
  template <class T>
  static void shuffle(std::vector<T>& v, Rng& rng) {  // Fisher–Yates
    for (std::size_t i = v.size(); i > 1; --i) std::swap(v[i - 1], v[static_cast<std::size_t>(rng.below(i))]);
  }

  MinigridCrossingOptions options_;
  State s_;
  int steps_ = 0;
};

/// Shortest path to the goal through empty cells (lava and walls are never entered), docs/domains.md §7.3.
struct MinigridCrossingExpert {
  int operator()(const MinigridCrossing::State& s) const {
    using namespace minigrid;
    return shortest_path_action(
        s.grid, s.pose, [](const Cell& c) { return c.object == empty || c.object == goal; },
        [&](int x, int y) { return s.grid.get(x, y).object == goal; });
  }
};

static_assert(PrivilegedEnv<MinigridCrossing>);
static_assert(Expert<MinigridCrossingExpert, MinigridCrossing>);

}  // namespace cosil::envs
