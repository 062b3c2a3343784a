// cosil/envs/block_picking_view.hpp — what Block-Picking's agent sees: the 84 × 84 × 3 top-down observation
// (docs/domains.md §5.3), independent of the physics engine that moves the blocks.
//
//   channel 0  the heightmap under a camera plane c = p_ee,z + 0.06, by vertical rays that ignore the gripper,
//              mapped to the reference renderer's depth values (or linearly, value = h), with the gripper stamp:
//              two 6 × 6 squares holding p_ee,z where the fingers are
//   channel 1  the holding flag, broadcast
//   channel 2  the last reward, broadcast
//
// Layout: pixel (i, j) channel k at index (i·84 + j)·3 + k — height × width × channels with the channel fastest,
// the layout the library's convolutions read directly (cosil/nn/conv.hpp), so a stored observation is fed to the
// CNN as it is. Row i ↔ x increasing (top row x ≈ 0.3), column j ↔ y increasing: the pixel centres are
// x_i = 0.3 + (i + ½)·0.4/84, y_j = −0.2 + (j + ½)·0.4/84.
//
// The rays are intersected with the blocks' boxes analytically (slabs in each box's frame): exact for boxes, the
// same answer as a physics engine's ray test (checked against Bullet's in tests/adapters/test_block_picking.cpp),
// 2.3 µs per image against Bullet's 1.0 ms for 7,056 ray queries (docs/performance.md).
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <vector>

#include "cosil/core/error.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"

namespace cosil::envs::block_picking {

inline constexpr int image = 84, channels = 3;
inline constexpr int observation_size = image * image * channels;
inline constexpr double x_min = 0.3, x_max = 0.7, y_min = -0.2, y_max = 0.2, z_min = 0.01, z_max = 0.25;
inline constexpr double workspace = 0.4;       ///< side of the square the image covers (m)
inline constexpr double camera_offset = 0.06;  ///< c = p_ee,z + 0.06: the reference's gripper z offset

inline double pixel_x(int i) { return x_min + (i + 0.5) * workspace / image; }
inline double pixel_y(int j) { return y_min + (j + 0.5) * workspace / image; }
inline constexpr int index(int i, int j, int k) { return (i * image + j) * channels + k; }

/// The observation space: 84 × 84 × 3 floats, stored by the replay buffer packed — the 7,056 depth values, then
/// one value of each broadcast channel (holding, last reward): 28,232 bytes instead of 84,672, exactly.
struct ObservationSpace : cosil::ObservationSpace<float, image, image, channels> {
  using packed_scalar = float;
  static constexpr int packed_size = image * image + 2;
  static void pack(const Observation& o, float* out) {
    for (int p = 0; p < image * image; ++p) out[p] = o[static_cast<std::size_t>(3 * p)];
    for (int k = 1; k < 3; ++k) {
      const float v = o[static_cast<std::size_t>(k)];
      for (int p = 1; p < image * image; ++p)
        if (!(o[static_cast<std::size_t>(3 * p + k)] == v))  // (NaN never equals: the training loop's guard names it first)
          require(false, "Block-Picking observation channel", k, "is not one value broadcast over the image: it cannot be packed");
      out[image * image + k - 1] = v;
    }
  }
  template <class Column>
  static void unpack(const float* in, Column& column) {
    using T = std::decay_t<decltype(column[0])>;
    for (int p = 0; p < image * image; ++p) {
      column[3 * p] = static_cast<T>(in[p]);
      column[3 * p + 1] = static_cast<T>(in[image * image]);
      column[3 * p + 2] = static_cast<T>(in[image * image + 1]);
    }
  }
};
static_assert(PackedObservationSpace<ObservationSpace>);

/// How heights become channel-0 values.
enum class DepthMapping {
  reference,  ///< the reference's TinyRenderer depth, linearised as if perspective (docs/domains.md §5.3)
  linear,     ///< value = h
};

/// The reference renderer's value for a surface at height h under the camera plane c: ≈ h·(1.05 … 1.2).
///   n' = (2 − c)/(2 + c), z_c = 1 − 2h/c, d = (n' + z_c)/(2n' + z_c(1 − n')), depth = (1 − c)/(1 − c·d);
/// the image value is max(depth) − depth, and the ground (h = 0, d = 1, depth = 1) is always in view.
inline double reference_depth(double h, double c) {
  const double n = (2.0 - c) / (2.0 + c), zc = 1.0 - 2.0 * h / c;
  const double d = (n + zc) / (2.0 * n + zc * (1.0 - n));
  return (1.0 - c) / (1.0 - c * d);
}

/// A box in the world: centre, half extents and rotation (columns = the box's axes in world coordinates).
struct OrientedBox {
  std::array<double, 3> centre{}, half{};
  std::array<std::array<double, 3>, 3> axes{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};  ///< axes[a] = box axis a in world
};

/// The height at which a vertical ray from (x, y, c) downwards first meets `box`; −∞ when it misses. A ray that
/// starts inside the box sees it at c (geometry above the camera plane is not in view).
inline double vertical_hit(const OrientedBox& box, double x, double y, double c) {
  const double px = x - box.centre[0], py = y - box.centre[1], pz = c - box.centre[2];
  double enter = -std::numeric_limits<double>::infinity(), leave = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const auto& u = box.axes[static_cast<std::size_t>(a)];
    const double o = u[0] * px + u[1] * py + u[2] * pz;  // origin along axis a
    const double d = -u[2];                              // the ray's direction (0, 0, −1) along axis a
    const double h = box.half[static_cast<std::size_t>(a)];
    if (std::abs(d) < 1e-12) {
      if (o < -h || o > h) return -std::numeric_limits<double>::infinity();
      continue;
    }
    double t0 = (-h - o) / d, t1 = (h - o) / d;
    if (t0 > t1) std::swap(t0, t1);
    enter = std::max(enter, t0);
    leave = std::min(leave, t1);
  }
  if (enter > leave || leave < 0) return -std::numeric_limits<double>::infinity();
  return c - std::max(enter, 0.0);
}

/// The heightmap h(i, j) under the camera plane c over `boxes` (0 where only the ground is seen), row-major.
inline void heightmap(const std::vector<OrientedBox>& boxes, double c, std::array<float, image * image>& h) {
  h.fill(0.0f);
  for (const OrientedBox& b : boxes) {
    // the box's footprint, from its corners: only those pixels can see it
    double lo_x = b.centre[0], hi_x = b.centre[0], lo_y = b.centre[1], hi_y = b.centre[1];
    for (int corner = 0; corner < 8; ++corner) {
      double x = b.centre[0], y = b.centre[1];
      for (int a = 0; a < 3; ++a) {
        const double s = (corner >> a & 1) ? 1.0 : -1.0, e = s * b.half[static_cast<std::size_t>(a)];
        x += e * b.axes[static_cast<std::size_t>(a)][0];
        y += e * b.axes[static_cast<std::size_t>(a)][1];
      }
      lo_x = std::min(lo_x, x), hi_x = std::max(hi_x, x), lo_y = std::min(lo_y, y), hi_y = std::max(hi_y, y);
    }
    const auto first = [](double lo, double min) { return std::max(0, static_cast<int>(std::floor((lo - min) / workspace * image - 0.5))); };
    const auto last = [](double hi, double min) { return std::min(image - 1, static_cast<int>(std::ceil((hi - min) / workspace * image - 0.5))); };
    for (int i = first(lo_x, x_min); i <= last(hi_x, x_min); ++i)
      for (int j = first(lo_y, y_min); j <= last(hi_y, y_min); ++j) {
        const double z = vertical_hit(b, pixel_x(i), pixel_y(j), c);
        float& out = h[static_cast<std::size_t>(i * image + j)];
        if (z > out) out = static_cast<float>(std::min(z, c));
      }
  }
}

/// The gripper stamp's squares in pixel rows [r0, r0 + 6) and [r1, r1 + 6), columns [c0, c0 + 6), before clipping
/// to the image: half = round(5/128·84) = 3, d = int(45/128·84·open_ratio), px = int((x − 0.3)/0.4·84),
/// py = int((y + 0.2)/0.4·84); rows px − d//2 − 3 and px + d//2 − 3, columns py − 3 (the reference's, §5.3).
struct Stamp {
  int row0 = 0, row1 = 0, col = 0;
};
inline Stamp gripper_stamp(double ee_x, double ee_y, double open_ratio) {
  constexpr int half = 3;  // round(5/128 · 84) = round(3.28)
  const int d = static_cast<int>(45.0 / 128.0 * image * open_ratio);
  const int px = static_cast<int>((ee_x - x_min) / workspace * image), py = static_cast<int>((ee_y - y_min) / workspace * image);
  return {px - d / 2 - half, px + d / 2 - half, py - half};
}

/// Everything channel 0 … 2 are made of.
struct View {
  std::vector<OrientedBox> blocks;
  std::array<double, 3> ee{};  ///< the end effector (fingertip centre)
  double open_ratio = 1.0;      ///< the achieved opening, 0 (closed) … 1 (open)
  bool holding = false;
  double last_reward = 0.0;
};

/// Channel-0 noise for sim-to-real transfer: Perlin gradient noise (below) of `amplitude` on a lattice of `cells`
/// × `cells` cells over the image; off when amplitude = 0.
struct DepthNoise {
  double amplitude = 0.0;
  int cells = 6;
};

/// 2-D Perlin gradient noise over the 84 × 84 pixel grid (Perlin 2002: random unit gradients at the lattice points,
/// the quintic fade 6t⁵ − 15t⁴ + 10t³). With unit gradients the raw field lies in [−√2/2, √2/2]; it is scaled by
/// √2·amplitude into [−amplitude, amplitude]. It is smooth: its slope is at most ≈ 3·amplitude per lattice cell, so
/// neighbouring pixels differ by at most ≈ 3·amplitude·cells/84. New gradients are drawn from `rng` on every call.
inline void perlin(int cells, double amplitude, Rng& rng, std::array<float, image * image>& out) {
  const int n = cells + 1;
  std::vector<std::array<double, 2>> g(static_cast<std::size_t>(n * n));
  for (auto& v : g) {
    const double a = rng.uniform(0.0, 2.0 * M_PI);
    v = {std::cos(a), std::sin(a)};
  }
  const auto fade = [](double t) { return t * t * t * (t * (t * 6.0 - 15.0) + 10.0); };
  const double scale = std::sqrt(2.0) * amplitude;
  for (int i = 0; i < image; ++i) {
    const double u = (i + 0.5) * cells / image;
    const int i0 = std::min(static_cast<int>(u), cells - 1);
    const double fu = u - i0, su = fade(fu);
    for (int j = 0; j < image; ++j) {
      const double v = (j + 0.5) * cells / image;
      const int j0 = std::min(static_cast<int>(v), cells - 1);
      const double fv = v - j0, sv = fade(fv);
      const auto dot = [&](int di, int dj) {
        const auto& q = g[static_cast<std::size_t>((i0 + di) * n + j0 + dj)];
        return q[0] * (fu - di) + q[1] * (fv - dj);
      };
      const double a = dot(0, 0) + su * (dot(1, 0) - dot(0, 0));
      const double b = dot(0, 1) + su * (dot(1, 1) - dot(0, 1));
      out[static_cast<std::size_t>(i * image + j)] = static_cast<float>(scale * (a + sv * (b - a)));
    }
  }
}

/// Writes the observation of `view` into `obs` (84·84·3 floats, layout above). `noise` (amplitude > 0) adds a
/// fresh Perlin field to the heightmap's values before the gripper is stamped.
template <class Observation>
void render(const View& view, DepthMapping mapping, const DepthNoise& noise, Rng& noise_rng, Observation& obs) {
  static_assert(std::tuple_size_v<Observation> == observation_size);
  const double c = view.ee[2] + camera_offset;
  std::array<float, image * image> h{};
  heightmap(view.blocks, c, h);
  std::array<float, image * image> value{};
  if (mapping == DepthMapping::linear) {
    value = h;
  } else {
    // value = max over the image of depth − depth; the ground's depth is 1 and it is always in view
    double deepest = -std::numeric_limits<double>::infinity();
    std::array<double, image * image> depth{};
    for (std::size_t p = 0; p < h.size(); ++p) deepest = std::max(deepest, depth[p] = reference_depth(h[p], c));
    for (std::size_t p = 0; p < h.size(); ++p) value[p] = static_cast<float>(deepest - depth[p]);
  }
  if (noise.amplitude > 0) {
    std::array<float, image * image> n{};
    perlin(noise.cells, noise.amplitude, noise_rng, n);
    for (std::size_t p = 0; p < value.size(); ++p) value[p] += n[p];
  }
  const Stamp s = gripper_stamp(view.ee[0], view.ee[1], view.open_ratio);
  for (const int r0 : {s.row0, s.row1})
    for (int i = std::max(r0, 0); i < std::min(r0 + 6, image); ++i)
      for (int j = std::max(s.col, 0); j < std::min(s.col + 6, image); ++j) value[static_cast<std::size_t>(i * image + j)] = static_cast<float>(view.ee[2]);
  const float holding = view.holding ? 1.0f : 0.0f, reward = static_cast<float>(view.last_reward);
  for (int p = 0; p < image * image; ++p) {
    obs[static_cast<std::size_t>(3 * p)] = value[static_cast<std::size_t>(p)];
    obs[static_cast<std::size_t>(3 * p + 1)] = holding;
    obs[static_cast<std::size_t>(3 * p + 2)] = reward;
  }
}

}  // namespace cosil::envs::block_picking
