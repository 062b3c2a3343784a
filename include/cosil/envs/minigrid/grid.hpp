// cosil/envs/minigrid/grid.hpp — the MiniGrid world shared by Minigrid-Memory and Minigrid-Crossing
// (docs/domains.md §6.2, §6.4, §6.5): cells, the egocentric 7×7×3 view with MiniGrid's visibility sweep, the
// turn/forward actions, and the shortest-path state expert over (x, y, direction).
#pragma once

#include <array>
#include <cstdint>
#include <deque>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::envs::minigrid {

/// OBJECT codes of the view's first channel.
enum Object : std::uint8_t { unseen = 0, empty = 1, wall = 2, floor = 3, door = 4, key = 5, ball = 6, box = 7, goal = 8, lava = 9, agent = 10 };
/// COLOR codes of the second channel.
enum Color : std::uint8_t { red = 0, green = 1, blue = 2, purple = 3, yellow = 4, grey = 5 };

struct Cell {
  std::uint8_t object = empty, color = red, state = 0;
  bool operator==(const Cell&) const = default;
  /// Walls (and closed doors) block the view; everything else is see-through.
  bool see_through() const { return object != wall && !(object == door && state != 0); }
  /// Cells the agent may step onto: empty, goal, lava (keys, balls and walls are not overlappable).
  bool overlappable() const { return object == empty || object == goal || object == lava || object == floor; }
};

inline Cell wall_cell() { return {wall, grey, 0}; }

/// Actions of both domains: Discrete(3).
enum Action : int { turn_left = 0, turn_right = 1, forward = 2 };

/// Direction vectors: 0 east, 1 south, 2 west, 3 north (y grows downwards).
inline constexpr std::array<int, 4> dir_dx{1, 0, -1, 0};
inline constexpr std::array<int, 4> dir_dy{0, 1, 0, -1};

class Grid {
 public:
  Grid() = default;
  Grid(int width, int height) : width_(width), height_(height), cells_(static_cast<std::size_t>(width * height)) {}

  int width() const { return width_; }
  int height() const { return height_; }
  bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < width_ && y < height_; }
  /// Cells outside the grid read as walls (as MiniGrid's slice does).
  Cell get(int x, int y) const { return inside(x, y) ? cells_[static_cast<std::size_t>(y * width_ + x)] : wall_cell(); }
  void set(int x, int y, Cell c) {
    if (!inside(x, y)) throw Error("minigrid: cell (" + std::to_string(x) + ", " + std::to_string(y) + ") is outside the grid");
    cells_[static_cast<std::size_t>(y * width_ + x)] = c;
  }
  void wall_rect(int x0, int y0, int w, int h) {
    for (int x = x0; x < x0 + w; ++x) {
      set(x, y0, wall_cell());
      set(x, y0 + h - 1, wall_cell());
    }
    for (int y = y0; y < y0 + h; ++y) {
      set(x0, y, wall_cell());
      set(x0 + w - 1, y, wall_cell());
    }
  }

 private:
  int width_ = 0, height_ = 0;
  std::vector<Cell> cells_;
};

struct Pose {
  int x = 0, y = 0, dir = 0;
  bool operator==(const Pose&) const = default;
};

inline constexpr int view_size = 7;
inline constexpr int view_values = view_size * view_size * 3;
using View = std::array<std::uint8_t, view_values>;

/// The agent's egocentric 7×7×3 view (docs/domains.md §6.4), stored [view_y][view_x][channel] — the HWC layout of
/// the reference's channels-first (3, 7, 7) = [channel][view_y][view_x] tensor. The agent sits at view
/// (x 3, y 6), facing −y.
inline View egocentric_view(const Grid& g, const Pose& p) {
  // 1. the 7×7 slice in front of the agent
  int top_x = 0, top_y = 0;
  switch (p.dir) {
    case 0: top_x = p.x; top_y = p.y - 3; break;
    case 1: top_x = p.x - 3; top_y = p.y; break;
    case 2: top_x = p.x - 6; top_y = p.y - 3; break;
    default: top_x = p.x - 3; top_y = p.y - 6; break;
  }
  std::array<Cell, 49> v{}, r{};
  for (int j = 0; j < view_size; ++j)
    for (int i = 0; i < view_size; ++i) v[static_cast<std::size_t>(j * 7 + i)] = g.get(top_x + i, top_y + j);
  // 2. rotate left (dir + 1) times: new(j, 6 − i) = old(i, j)
  for (int k = 0; k < p.dir + 1; ++k) {
    for (int i = 0; i < view_size; ++i)
      for (int j = 0; j < view_size; ++j) r[static_cast<std::size_t>((6 - i) * 7 + j)] = v[static_cast<std::size_t>(j * 7 + i)];
    v = r;
  }
  // 3. visibility: MiniGrid's process_vis sweep from the agent's cell (3, 6)
  std::array<bool, 49> seen{};
  auto at = [](int i, int j) { return static_cast<std::size_t>(j * 7 + i); };
  seen[at(3, 6)] = true;
  for (int j = view_size - 1; j >= 0; --j) {
    for (int i = 0; i < view_size - 1; ++i) {
      if (!seen[at(i, j)] || !v[at(i, j)].see_through()) continue;
      seen[at(i + 1, j)] = true;
      if (j > 0) {
        seen[at(i + 1, j - 1)] = true;
        seen[at(i, j - 1)] = true;
      }
    }
    for (int i = view_size - 1; i >= 1; --i) {
      if (!seen[at(i, j)] || !v[at(i, j)].see_through()) continue;
      seen[at(i - 1, j)] = true;
      if (j > 0) {
        seen[at(i - 1, j - 1)] = true;
        seen[at(i, j - 1)] = true;
      }
    }
  }
  // 4. the agent's own cell is empty (nothing is carried); invisible cells encode as zeros
  v[at(3, 6)] = Cell{};
  View out{};
  for (int j = 0; j < view_size; ++j)
    for (int i = 0; i < view_size; ++i) {
      const std::size_t o = static_cast<std::size_t>((j * 7 + i) * 3);
      if (!seen[at(i, j)]) continue;
      const Cell& c = v[at(i, j)];
      out[o] = c.object;
      out[o + 1] = c.object == empty ? 0 : c.color;
      out[o + 2] = c.object == empty ? 0 : c.state;
    }
  return out;
}

/// Applies turn-left / turn-right / forward; forward moves only onto overlappable cells. Returns the pose.
inline Pose move(const Grid& g, Pose p, int action) {
  if (action == turn_left) p.dir = (p.dir + 3) % 4;
  else if (action == turn_right) p.dir = (p.dir + 1) % 4;
  else if (action == forward) {
    const int nx = p.x + dir_dx[static_cast<std::size_t>(p.dir)], ny = p.y + dir_dy[static_cast<std::size_t>(p.dir)];
    if (g.get(nx, ny).overlappable()) {
      p.x = nx;
      p.y = ny;
    }
  } else {
    throw Error("minigrid action = " + std::to_string(action) + ": must be 0 (left), 1 (right) or 2 (forward)");
  }
  return p;
}

/// The state expert of docs/domains.md §6.5 / §7.3: breadth-first search over (x, y, dir) from the agent's pose,
/// moving only through `traversable` cells; returns the first action of a shortest path to any pose whose
/// cell satisfies `is_goal`. Ties between equal-length paths go to the action tried first (left, right,
/// forward). Returns `forward` if no goal is reachable.
template <class Traversable, class IsGoal>
int shortest_path_action(const Grid& g, const Pose& start, Traversable&& traversable, IsGoal&& is_goal) {
  const int W = g.width(), H = g.height();
  auto index = [&](const Pose& p) { return (p.y * W + p.x) * 4 + p.dir; };
  std::vector<int> first(static_cast<std::size_t>(W * H * 4), -1);
  std::deque<Pose> queue;
  if (is_goal(start.x, start.y)) return forward;
  first[static_cast<std::size_t>(index(start))] = -2;
  queue.push_back(start);
  while (!queue.empty()) {
    const Pose p = queue.front();
    queue.pop_front();
    for (int a = 0; a < 3; ++a) {
      Pose q = p;
      if (a == turn_left) q.dir = (p.dir + 3) % 4;
      else if (a == turn_right) q.dir = (p.dir + 1) % 4;
      else {
        q.x += dir_dx[static_cast<std::size_t>(p.dir)];
        q.y += dir_dy[static_cast<std::size_t>(p.dir)];
        if (!g.inside(q.x, q.y) || !traversable(g.get(q.x, q.y))) continue;
      }
      const auto qi = static_cast<std::size_t>(index(q));
      if (first[qi] != -1) continue;
      const int origin = first[static_cast<std::size_t>(index(p))];
      first[qi] = origin == -2 ? a : origin;
      if (is_goal(q.x, q.y)) return first[qi];
      queue.push_back(q);
    }
  }
  return forward;
}

}  // namespace cosil::envs::minigrid
