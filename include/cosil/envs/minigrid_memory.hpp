// cosil/envs/minigrid_memory.hpp — Minigrid-Memory, MemoryS17Random (docs/domains.md §6).
//
// A cue object (key or ball) lies in a small room on the left; at the end of a corridor a key and a ball lie
// one above and one below the corridor's end. The agent must step next to the object that matches the cue.
// It sees only a 7×7 egocentric view, so when it starts far down the corridor it must first walk back to see
// the cue and then remember it. The state expert knows the cue and walks the shortest path.
#pragma once

#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"
#include "cosil/envs/minigrid/grid.hpp"

namespace cosil::envs {

/// Rewards [D10]: −0.05 per step, +5 for the correct object, −5 for the wrong one; or MiniGrid's own reward
/// (1 − 0.9·t/1445 on success, 0 otherwise) with `minigrid_reward`.
struct MinigridMemoryOptions {
  bool minigrid_reward = false;
};

class MinigridMemory {
 public:
  using ActionSpace = Discrete<3>;
  using ObservationSpace = cosil::ObservationSpace<std::uint8_t, 7, 7, 3>;  // [view_y][view_x][channel]
  using Observation = ObservationSpace::Observation;
  struct State {
    minigrid::Grid grid;
    minigrid::Pose pose;
    int cue = minigrid::key;  ///< the cue object's type (the expert's input)
    minigrid::Pose success, failure;
    /// [x, y, direction, cue is a key, the matching object's x, y], scaled to about [0, 1]: what an asymmetric
    /// critic reads (the grid's layout is fixed but for the hallway's end, which the objects' x gives).
    std::array<float, 6> features() const {
      const float n = static_cast<float>(size - 1);
      return {pose.x / n, pose.y / n, pose.dir / 3.0f, cue == minigrid::key ? 1.0f : 0.0f, success.x / n, success.y / n};
    }
  };

  static constexpr int size = 17, limit = 100, internal_max_steps = 5 * 17 * 17;
  /// Provisional (docs/algorithms.md §4.2, §5 item 5): the Bumps-2D schedule (1000 iterations, ρ 1, lr 3e-4, α lr
  /// 3e-4), γ 0.99, 10 evaluation episodes every 5 iterations, D̄ = 1 nat; SAC-D's H̄ = 0.7 ln 3.
  static constexpr PaperDefaults paper_defaults{.iterations = 1000, .updates_per_step = 1.0, .gamma = 0.99, .lr = 3e-4,
                                                .alpha_lr = 3e-4, .eval_interval = 5, .eval_episodes = 10,
                                                .target_divergence = 1.0, .target_entropy_ratio = 0.7};

  explicit MinigridMemory(MinigridMemoryOptions options = {}) : options_(options) {}

  Observation reset(Rng& rng) {
    using namespace minigrid;
    State s;
    s.grid = Grid(size, size);
    Grid& g = s.grid;
    g.wall_rect(0, 0, size, size);
    const int upper_room_wall = size / 2 - 2, lower_room_wall = size / 2 + 2, y_mid = size / 2;  // 6, 10, 8
    const int hallway_end = static_cast<int>(rng.integer(4, size - 3));  // randint(4, 15) exclusive: 4 … 14
    for (int x = 1; x < 5; ++x) {
      g.set(x, upper_room_wall, wall_cell());
      g.set(x, lower_room_wall, wall_cell());
    }
    g.set(4, upper_room_wall + 1, wall_cell());
    g.set(4, lower_room_wall - 1, wall_cell());
    for (int x = 5; x < hallway_end; ++x) {
      g.set(x, upper_room_wall + 1, wall_cell());
      g.set(x, lower_room_wall - 1, wall_cell());
    }
    for (int y = 0; y < size; ++y) {
      if (y != y_mid) g.set(hallway_end, y, wall_cell());
      g.set(hallway_end + 2, y, wall_cell());
    }
    s.pose = {static_cast<int>(rng.integer(1, hallway_end)), y_mid, 0};  // randint(1, hallway_end + 1)
    const int start_obj = rng.below(2) == 0 ? key : ball;
    g.set(1, y_mid - 1, Cell{static_cast<std::uint8_t>(start_obj), green, 0});
    const bool ball_first = rng.below(2) == 0;  // order [Ball, Key] or [Key, Ball]
    const int other0 = ball_first ? ball : key, other1 = ball_first ? key : ball;
    g.set(hallway_end + 1, y_mid - 2, Cell{static_cast<std::uint8_t>(other0), green, 0});
    g.set(hallway_end + 1, y_mid + 2, Cell{static_cast<std::uint8_t>(other1), green, 0});
    if (start_obj == other0) {
      s.success = {hallway_end + 1, y_mid - 1, 0};
      s.failure = {hallway_end + 1, y_mid + 1, 0};
    } else {
      s.success = {hallway_end + 1, y_mid + 1, 0};
      s.failure = {hallway_end + 1, y_mid - 1, 0};
    }
    s.cue = start_obj;
    s_ = std::move(s);
    steps_ = 0;
    return minigrid::egocentric_view(s_.grid, s_.pose);
  }

  Step<Observation> step(const int& action) {
    require(ActionSpace::contains(action), "Minigrid-Memory action", action, "must be 0, 1 or 2");
    ++steps_;
    s_.pose = minigrid::move(s_.grid, s_.pose, action);
    Step<Observation> st;
    st.reward = options_.minigrid_reward ? 0.0 : -0.05;
    const bool at_success = s_.pose.x == s_.success.x && s_.pose.y == s_.success.y;
    const bool at_failure = s_.pose.x == s_.failure.x && s_.pose.y == s_.failure.y;
    if (at_success) {
      st.reward = options_.minigrid_reward ? 1.0 - 0.9 * steps_ / internal_max_steps : 5.0;
      st.success = true;
      st.terminated = true;
    } else if (at_failure) {
      st.reward = options_.minigrid_reward ? 0.0 : -5.0;
      st.terminated = true;
    }
    st.truncated = !st.terminated && steps_ >= limit;
    st.observation = minigrid::egocentric_view(s_.grid, s_.pose);
    return st;
  }

  int episode_limit() const { return limit; }
  const State& state() const { return s_; }

 private:
  MinigridMemoryOptions options_;
  State s_;
  int steps_ = 0;
};

/// Shortest path to an object of the cue's type right of the start room (docs/domains.md §6.5); it ends on the
/// success cell, next to the matching object.
struct MinigridMemoryExpert {
  int operator()(const MinigridMemory::State& s) const {
    using namespace minigrid;
    return shortest_path_action(
        s.grid, s.pose, [](const Cell& c) { return c.object == empty || c.object == key || c.object == ball; },
        [&](int x, int y) { return x > 1 && s.grid.get(x, y).object == s.cue; });
  }
};

static_assert(PrivilegedEnv<MinigridMemory>);
static_assert(Expert<MinigridMemoryExpert, MinigridMemory>);

}  // namespace cosil::envs
