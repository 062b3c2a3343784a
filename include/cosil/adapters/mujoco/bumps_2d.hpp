// cosil/adapters/mujoco/bumps_2d.hpp — Bumps-2D on MuJoCo (docs/domains.md §2). Needs the target cosil::mujoco.
//
// The finger of Bumps-1D (always soft) moves on a 4 × 4 grid above a large and a small bump. The only reward is
// for staying on the large bump after both bumps have been touched; the agent tells them apart by the size of
// the finger's deflection (large: |a| > 0.2, small: 0.08 < |a| ≤ 0.2). The state expert knows where the large
// bump is and goes there directly (x first, then y) and stays; it ignores the touched flags, so it succeeds only
// when its path happens to cross the small bump first.
//
// The model (bumps_model.hpp) is the reference's (§2.8) rebuilt like Bumps-1D's: gravity on, time step 0.02, base
// at height 33, finger hinges damped 20, bumps of exact primitives as static (mocap) bodies placed at reset. The wrist's yaw is set kinematically before every simulation step (0 for
// x-moves, −π/2 for y-moves) so that the finger always swings in the plane of the motion; its velocity is zeroed
// too (the reference overwrites only the position).
#pragma once

#include <array>
#include <numbers>
#include <string>
#include <utility>

#include "cosil/adapters/mujoco/bumps_model.hpp"
#include "cosil/adapters/mujoco/simulation.hpp"
#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"

namespace cosil::mujoco {

/// The compiled Bumps-2D model, shared by all instances (compiled on first use; thread-safe).
inline const ModelPtr& bumps_2d_model() {
  static const ModelPtr model = compile_model(bumps_mjcf(BumpsModel::two_d()), "bumps-2d");
  return model;
}

class Bumps2D {
 public:
  using ActionSpace = Discrete<5>;  ///< 0 left (x−1), 1 right (x+1), 2 backward (y−1), 3 forward (y+1), 4 stay
  using ObservationSpace = cosil::ObservationSpace<float, 4>;  ///< [x_g/3, y_g/3, θ/4, a/4]
  using Observation = ObservationSpace::Observation;

  enum Action : int { Left = 0, Right = 1, Backward = 2, Forward = 3, Stay = 4 };

  /// The privileged state. Bump 1 is the large one (the target), bump 2 the small one.
  struct State {
    int x_g = 0, y_g = 0, theta = 2, x_b1 = 0, y_b1 = 0, x_b2 = 0, y_b2 = 0;
    bool touched1 = false, touched2 = false;
    /// The reference's normalised vector (query_state(); without the touched flags).
    std::array<float, 7> normalised() const {
      return {x_g / 3.0f, y_g / 3.0f, theta / 4.0f, x_b1 / 3.0f, y_b1 / 3.0f, x_b2 / 3.0f, y_b2 / 3.0f};
    }
    bool on_large_bump() const { return x_g == x_b1 && y_g == y_b1; }
    bool on_small_bump() const { return x_g == x_b2 && y_g == y_b2; }
    /// What an asymmetric critic reads: the normalised vector and the two touched flags.
    std::array<float, 9> features() const {
      const auto n = normalised();
      return {n[0], n[1], n[2], n[3], n[4], n[5], n[6], touched1 ? 1.0f : 0.0f, touched2 ? 1.0f : 0.0f};
    }
  };

  struct Options {
    /// The paper's reading: every Stay ends the episode (the reference ends it only on a successful Stay; §9 5).
    bool any_stay_terminates = false;
    /// −1: random layouts every episode [D11]; 0 or 1: the reference's fixed test layouts
    /// [x_g, y_g, x_b1, y_b1, x_b2, y_b2] = [0, 0, 1, 1, 3, 2] or [0, 0, 3, 2, 1, 1].
    int fixed_layout = -1;
  };

  // §2.1 constants.
  static constexpr int grid = 4;
  static constexpr double cell = 16.0;
  static constexpr double stiffness = 50.0;
  static constexpr double drive_speed = 10.0;
  static constexpr double narrow_parking = -0.9;
  static constexpr int limit = 100;
  /// docs/algorithms.md §4.2: 1000 iterations (100,500 steps), ρ 1, γ 0.9, lr 3e-4, α lr 3e-4, 20 evaluation
  /// episodes every 5 iterations, D̄ = 1 nat; SAC-D's H̄ = 0.7 ln 5.
  static constexpr PaperDefaults paper_defaults{.iterations = 1000, .updates_per_step = 1.0, .gamma = 0.9, .lr = 3e-4,
                                                .alpha_lr = 3e-4, .eval_interval = 5, .eval_episodes = 20,
                                                .target_divergence = 1.0, .target_entropy_ratio = 0.7};
  static constexpr int max_move_steps = 2000;  ///< 40 s of simulated time; a move normally takes about 80 steps

  Bumps2D() : Bumps2D(Options{}) {}
  explicit Bumps2D(Options options) : options_(options), model_(bumps_2d_model()), data_(make_data(model_.get())) {
    require(options.fixed_layout >= -1 && options.fixed_layout <= 1, "Bumps-2D fixed_layout", options.fixed_layout,
            "must be -1 (random), 0 or 1");
    const mjModel* m = model_.get();
    q_x_ = qpos_of(m, "slide:gripah-base-x");
    q_y_ = qpos_of(m, "slide:gripah-base-y");
    q_yaw_ = qpos_of(m, "hinge:gripah-base");
    v_yaw_ = dof_of(m, "hinge:gripah-base");
    q_wide_ = qpos_of(m, "hinge:wide-finger");
    v_wide_ = dof_of(m, "hinge:wide-finger");
    q_narrow_ = qpos_of(m, "hinge:narrow-finger");
    u_x_ = id_of(m, mjOBJ_ACTUATOR, "velocity:x");
    u_y_ = id_of(m, mjOBJ_ACTUATOR, "velocity:y");
    u_narrow_ = id_of(m, mjOBJ_ACTUATOR, "position:narrow-finger");
    mocap_bump1_ = m->body_mocapid[id_of(m, mjOBJ_BODY, "bump1")];
    mocap_bump2_ = m->body_mocapid[id_of(m, mjOBJ_BODY, "bump2")];
    site_ = m->sensor_adr[id_of(m, mjOBJ_SENSOR, "gripah-center")];
  }

  /// §2.3: the bumps not 4-neighbours (squared distance > 1), the gripper on neither.
  Observation reset(Rng& rng) {
    if (options_.fixed_layout >= 0) {
      static constexpr int layouts[2][6] = {{0, 0, 1, 1, 3, 2}, {0, 0, 3, 2, 1, 1}};
      const int* l = layouts[options_.fixed_layout];
      return reset_layout(l[0], l[1], l[2], l[3], l[4], l[5]);
    }
    const int x_b1 = static_cast<int>(rng.below(grid)), y_b1 = static_cast<int>(rng.below(grid));
    int x_b2 = 0, y_b2 = 0, x_g = 0, y_g = 0;
    do {
      x_b2 = static_cast<int>(rng.below(grid));
      y_b2 = static_cast<int>(rng.below(grid));
    } while (square(x_b2 - x_b1) + square(y_b2 - y_b1) <= 1);
    do {
      x_g = static_cast<int>(rng.below(grid));
      y_g = static_cast<int>(rng.below(grid));
    } while ((x_g == x_b1 && y_g == y_b1) || (x_g == x_b2 && y_g == y_b2));
    return reset_layout(x_g, y_g, x_b1, y_b1, x_b2, y_b2);
  }

  /// Starts an episode from a given layout: cells in 0..3, the bumps not 4-neighbours, the gripper on neither.
  Observation reset_layout(int x_g, int y_g, int x_b1, int y_b1, int x_b2, int y_b2) {
    for (const auto& [name, v] : {std::pair{"x_g", x_g}, {"y_g", y_g}, {"x_b1", x_b1}, {"y_b1", y_b1},
                                  {"x_b2", x_b2}, {"y_b2", y_b2}})
      require(v >= 0 && v < grid, std::string("Bumps-2D ") + name, v, "must be a cell in 0..3");
    require(square(x_b2 - x_b1) + square(y_b2 - y_b1) > 1, "Bumps-2D bump distance squared",
            square(x_b2 - x_b1) + square(y_b2 - y_b1), "must be > 1 (the bumps may not be 4-neighbours)");
    require(!(x_g == x_b1 && y_g == y_b1) && !(x_g == x_b2 && y_g == y_b2), "Bumps-2D gripper cell",
            std::to_string(x_g) + "," + std::to_string(y_g), "must not be on a bump");
    s_ = State{x_g, y_g, 2, x_b1, y_b1, x_b2, y_b2};
    n_ = 0;
    started_ = true;

    const mjModel* m = model_.get();
    mjData* d = data_.get();
    mj_resetData(m, d);
    d->mocap_pos[3 * mocap_bump1_ + 0] = cell * s_.x_b1;
    d->mocap_pos[3 * mocap_bump1_ + 1] = cell * s_.y_b1;
    d->mocap_pos[3 * mocap_bump2_ + 0] = cell * s_.x_b2;
    d->mocap_pos[3 * mocap_bump2_ + 1] = cell * s_.y_b2;
    d->qpos[q_x_] = cell * s_.x_g;
    d->qpos[q_y_] = cell * s_.y_g;
    d->qpos[q_narrow_] = narrow_parking;
    d->ctrl[u_narrow_] = narrow_parking;
    apply_spring(d);
    mj_step(m, d);
    s_.theta = read_theta();
    return {s_.x_g / 3.0f, s_.y_g / 3.0f, s_.theta / 4.0f, -0.25f};
  }

  Step<Observation> step(const int& action) {
    require(action >= 0 && action < ActionSpace::size, "Bumps-2D action", action, "must be in 0..4");
    if (!started_) throw Error("Bumps-2D: step() called before reset()");
    last_move_steps_ = 0;
    ++n_;
    double reward = 0.0;
    if (action == Stay) {
      s_.theta = read_theta();  // the simulation does not advance
      if (s_.on_large_bump() && s_.touched1 && s_.touched2) reward = 1.0;
    } else {
      const bool along_x = action == Left || action == Right;
      const int dir = (action == Right || action == Forward) ? +1 : -1;
      int& coordinate = along_x ? s_.x_g : s_.y_g;
      if (coordinate + dir >= 0 && coordinate + dir < grid) {  // moves off the grid are no-ops
        coordinate += dir;
        move(along_x, dir, cell * coordinate);
        s_.theta = read_theta();
        s_.touched1 = s_.touched1 || s_.on_large_bump();  // logical, not from contact
        s_.touched2 = s_.touched2 || s_.on_small_bump();
      }
    }
    Step<Observation> st;
    st.observation = {s_.x_g / 3.0f, s_.y_g / 3.0f, s_.theta / 4.0f, action / 4.0f};
    st.reward = reward;
    st.success = reward == 1.0;
    st.terminated = st.success || (options_.any_stay_terminates && action == Stay);
    st.truncated = !st.terminated && n_ >= limit;
    return st;
  }

  int episode_limit() const { return limit; }
  State state() const { return s_; }

  /// The finger's deflection a = −q(hinge:wide-finger) in radians.
  double deflection() const { return -data_->qpos[q_wide_]; }
  int last_move_steps() const { return last_move_steps_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }

  /// §2.1: 0 / 4 for a large deflection (either sign), 1 / 3 for a medium one, 2 neutral.
  static int theta_of(double a) {
    if (a < -0.2) return 0;
    if (a < -0.08) return 1;
    if (a > 0.2) return 4;
    if (a > 0.1) return 3;
    return 2;
  }

 private:
  static int square(int v) { return v * v; }

  void move(bool along_x, int dir, double target) {
    mjData* d = data_.get();
    const double yaw = along_x ? 0.0 : -std::numbers::pi / 2;
    last_move_steps_ = drive_until_past(model_.get(), d, site_ + (along_x ? 0 : 1), target, dir, max_move_steps,
                                        [&](mjData* dd) {
                                          dd->qpos[q_yaw_] = yaw;  // the finger swings in the plane of the motion
                                          dd->qvel[v_yaw_] = 0.0;
                                          dd->ctrl[u_x_] = along_x ? dir * drive_speed : 0.0;
                                          dd->ctrl[u_y_] = along_x ? 0.0 : dir * drive_speed;
                                          apply_spring(dd);
                                        });
    check_stable(d, "Bumps-2D");
  }

  void apply_spring(mjData* d) const { d->qfrc_applied[v_wide_] = -stiffness * d->qpos[q_wide_]; }
  int read_theta() const { return theta_of(deflection()); }

  Options options_;
  ModelPtr model_;
  DataPtr data_;
  int q_x_ = 0, q_y_ = 0, q_yaw_ = 0, v_yaw_ = 0, q_wide_ = 0, v_wide_ = 0, q_narrow_ = 0, u_x_ = 0, u_y_ = 0,
      u_narrow_ = 0, mocap_bump1_ = 0, mocap_bump2_ = 0, site_ = 0;
  State s_;
  int n_ = 0;
  bool started_ = false;
  int last_move_steps_ = 0;
};

/// §2.7: to the large bump, x first, then y, then stay (ignores the touched flags).
struct Bumps2DExpert {
  int operator()(const Bumps2D::State& s) const {
    const int dx = s.x_b1 - s.x_g, dy = s.y_b1 - s.y_g;
    if (dx > 0) return Bumps2D::Right;
    if (dx < 0) return Bumps2D::Left;
    if (dy > 0) return Bumps2D::Forward;
    if (dy < 0) return Bumps2D::Backward;
    return Bumps2D::Stay;
  }
};

static_assert(PrivilegedEnv<Bumps2D>);
static_assert(Expert<Bumps2DExpert, Bumps2D>);

}  // namespace cosil::mujoco
