// cosil/adapters/mujoco/bumps_1d.hpp — Bumps-1D on MuJoCo (docs/domains.md §1). Needs the target cosil::mujoco.
//
// Two movable bumps lie on a table; a finger on a horizontal slide moves one cell at a time above them, with a
// compliant ("soft") or a stiff ("hard") wide finger. The agent must push the right bump to the right without
// disturbing the left one. It sees only its cell, the finger's deflection level θ and its last action, so it must
// find out which bump is the right one by touching both with the soft finger; the state expert knows where the
// bumps are and goes straight to the left side of the right bump, then pushes.
//
// The physics decides θ: a soft move that ends on a bump leaves the finger resting deflected on the dome
// (θ = LEFT arriving from the left, RIGHT arriving from the right), elsewhere θ = NEUTRAL. Pushes are logical
// (one cell, no simulation), as in the reference.
//
// The MuJoCo model and how it departs from the reference: bumps_model.hpp.
#pragma once

#include <algorithm>
#include <array>
#include <memory>

#include "cosil/adapters/mujoco/bumps_model.hpp"
#include "cosil/adapters/mujoco/simulation.hpp"
#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"

namespace cosil::mujoco {

/// The compiled Bumps-1D model, shared by all instances (compiled on first use; thread-safe).
inline const ModelPtr& bumps_1d_model() {
  static const ModelPtr model = compile_model(bumps_mjcf(BumpsModel::one_d()), "bumps-1d");
  return model;
}

class Bumps1D {
 public:
  using ActionSpace = Discrete<4>;  ///< 0 left-soft, 1 left-hard, 2 right-soft, 3 right-hard
  using ObservationSpace = cosil::ObservationSpace<float, 3>;  ///< [x_g/14, θ/2, a_exec/3]
  using Observation = ObservationSpace::Observation;

  enum Action : int { LeftSoft = 0, LeftHard = 1, RightSoft = 2, RightHard = 3 };
  enum Theta : int { Left = 0, Neutral = 1, Right = 2 };

  /// The privileged state: cells of the gripper and the bumps (x_b1 < x_b2: bump 2 is the right one), and θ.
  struct State {
    int x_g = 0, theta = Neutral, x_b1 = 0, x_b2 = 0;
    /// The reference's normalised vector (query_state()): [x_g/14, θ/2, x_b1/14, x_b2/14].
    std::array<float, 4> normalised() const {
      return {float(x_g) / max_cell, float(theta) / 2.0f, float(x_b1) / max_cell, float(x_b2) / max_cell};
    }
    /// What an asymmetric critic reads: the normalised vector (cosil/core/state_features.hpp).
    std::array<float, 4> features() const { return normalised(); }
  };

  // §1.1 constants.
  static constexpr int max_cell = 14;
  static constexpr double cell = 8.0;
  static constexpr double soft_stiffness = 50.0, hard_stiffness = 10000.0, file_stiffness = 1.0;
  static constexpr double drive_speed = 10.0;
  static constexpr double narrow_parking = -0.9;
  static constexpr double left_threshold = -0.11, right_threshold = 0.15;
  static constexpr int limit = 100;
  /// docs/algorithms.md §4.2: 500 iterations (100 × 505 = 50,500 steps), ρ 1, γ 0.9, lr 3e-4, α lr 1e-3, 20
  /// evaluation episodes every 5 iterations, D̄ = 1 nat; SAC-D's H̄ = 0.7 ln 4.
  static constexpr PaperDefaults paper_defaults{.iterations = 500, .updates_per_step = 1.0, .gamma = 0.9, .lr = 3e-4,
                                                .alpha_lr = 1e-3, .eval_interval = 5, .eval_episodes = 20,
                                                .target_divergence = 1.0, .target_entropy_ratio = 0.7};
  /// A move that has not reached its cell after this many simulation steps (40 s; a move normally takes about
  /// 400) is abandoned where it stands, so that a jammed finger cannot hang the program.
  static constexpr int max_move_steps = 20000;

  Bumps1D() : model_(bumps_1d_model()), data_(make_data(model_.get())) {
    const mjModel* m = model_.get();
    q_base_ = qpos_of(m, "slide:gripah-base-x");
    mocap_bump1_ = m->body_mocapid[id_of(m, mjOBJ_BODY, "bump1")];
    mocap_bump2_ = m->body_mocapid[id_of(m, mjOBJ_BODY, "bump2")];
    q_wide_ = qpos_of(m, "hinge:wide-finger");
    v_wide_ = dof_of(m, "hinge:wide-finger");
    q_narrow_ = qpos_of(m, "hinge:narrow-finger");
    u_x_ = id_of(m, mjOBJ_ACTUATOR, "velocity:x");
    u_narrow_ = id_of(m, mjOBJ_ACTUATOR, "position:narrow-finger");
    site_x_ = m->sensor_adr[id_of(m, mjOBJ_SENSOR, "gripah-center")];
  }

  /// §1.3: bump 1 in 2..10, bump 2 two to seven cells to its right, the gripper in one of the three regions
  /// (left of, between, right of the bumps; each with probability 1/3), never on a bump.
  Observation reset(Rng& rng) {
    const int x_b1 = static_cast<int>(rng.integer(2, 10));
    int x_b2 = 0;
    do x_b2 = static_cast<int>(rng.integer(4, 12));
    while (x_b2 - x_b1 < 2 || x_b2 - x_b1 > 7);
    int x_g = 0;
    switch (rng.below(3)) {
      case 0: x_g = static_cast<int>(rng.integer(0, x_b1 - 1)); break;
      case 1: x_g = static_cast<int>(rng.integer(x_b1 + 1, x_b2 - 1)); break;
      default: x_g = static_cast<int>(rng.integer(x_b2 + 1, max_cell)); break;
    }
    return reset_layout(x_g, x_b1, x_b2);
  }

  /// Starts an episode from a given layout (tests, demonstrations, the reference's fixed test positions):
  /// cells in 0..14, the bumps at least 2 apart, the gripper on neither.
  Observation reset_layout(int x_g, int x_b1, int x_b2) {
    require(x_b1 >= 0 && x_b1 <= max_cell, "Bumps-1D x_b1", x_b1, "must be a cell in 0..14");
    require(x_b2 >= x_b1 + 2 && x_b2 <= max_cell, "Bumps-1D x_b2", x_b2, "must be in x_b1 + 2 .. 14");
    require(x_g >= 0 && x_g <= max_cell && x_g != x_b1 && x_g != x_b2, "Bumps-1D x_g", x_g,
            "must be a cell in 0..14 without a bump");
    s_.x_g = x_g;
    s_.x_b1 = x_b1;
    s_.x_b2 = x_b2;
    started_ = true;
    x_g0_ = s_.x_g;
    x_b10_ = s_.x_b1;
    x_b20_ = s_.x_b2;
    n_ = 0;

    const mjModel* m = model_.get();
    mjData* d = data_.get();
    mj_resetData(m, d);
    d->mocap_pos[3 * mocap_bump1_] = cell * s_.x_b1;
    d->mocap_pos[3 * mocap_bump2_] = cell * s_.x_b2;
    d->qpos[q_base_] = cell * s_.x_g;
    d->qpos[q_narrow_] = narrow_parking;
    d->ctrl[u_narrow_] = narrow_parking;
    apply_spring(d);
    mj_step(m, d);
    s_.theta = read_theta();
    return {float(s_.x_g) / max_cell, float(s_.theta) / 2.0f, -1.0f / 3.0f};
  }

  Step<Observation> step(const int& action) {
    require(action >= 0 && action < ActionSpace::size, "Bumps-1D action", action, "must be in 0..3");
    if (!started_) throw Error("Bumps-1D: step() called before reset()");
    last_move_steps_ = 0;
    int a = action;
    if (n_ == 0 && (a == LeftHard || a == RightHard)) a -= 1;  // §1.5 item 1: the first move is always soft
    ++n_;
    const int dir = a >= RightSoft ? +1 : -1;
    const bool hard = a == LeftHard || a == RightHard;
    const bool blocked = (dir < 0 && s_.x_g == 0) || (dir > 0 && s_.x_g == max_cell);  // item 3: a no-op
    if (!blocked) {
      const bool pushed = hard && push(dir);  // items 5–6: a logical push, no simulation
      if (!pushed) {
        s_.x_g += dir;
        move(dir, hard ? hard_stiffness : soft_stiffness);
        s_.theta = read_theta();
      }
    }

    Step<Observation> st;
    st.observation = {float(s_.x_g) / max_cell, float(s_.theta) / 2.0f, float(a) / 3.0f};
    st.terminated = s_.x_b1 != x_b10_ || s_.x_b2 != x_b20_;  // §1.6: any push ends the episode
    const bool between = x_b10_ < x_g0_ && x_g0_ < x_b20_;
    const bool blind_push = n_ == x_b20_ - x_g0_ && between;  // "go right, push the first bump met" gets nothing
    st.reward = (s_.x_b2 > x_b20_ && !blind_push) ? 1.0 : 0.0;
    st.success = st.reward == 1.0;
    st.truncated = !st.terminated && n_ >= limit;
    return st;
  }

  int episode_limit() const { return limit; }
  State state() const { return s_; }

  /// The finger's deflection a = −q(hinge:wide-finger) in radians (θ is its discretisation).
  double deflection() const { return -data_->qpos[q_wide_]; }
  /// The simulation steps the last move took (0 for a push or a no-op), and whether it was abandoned.
  int last_move_steps() const { return last_move_steps_; }
  const mjModel* model() const { return model_.get(); }
  const mjData* data() const { return data_.get(); }

 private:
  // §1.5 items 5–6: a hard move pushes the bump it touches in the right way.
  bool push(int dir) {
    for (int* bump : {&s_.x_b1, &s_.x_b2}) {
      const bool right_push = dir > 0 && ((s_.x_g == *bump - 1 && s_.theta == Neutral) || (s_.x_g == *bump && s_.theta == Left));
      const bool left_push = dir < 0 && ((s_.x_g == *bump + 1 && s_.theta == Neutral) || (s_.x_g == *bump && s_.theta == Right));
      if (right_push) {
        *bump += 1;
        s_.x_g += 1;
        s_.theta = read_theta();  // re-read from the unchanged simulation
        return true;
      }
      if (left_push) {
        *bump -= 1;
        s_.x_g -= 1;
        s_.theta = Right;  // set directly, as the reference does
        return true;
      }
    }
    return false;
  }

  // §1.5 item 4: drive the base at ±10 until the (one step stale) site position passes the target cell.
  void move(int dir, double stiffness) {
    stiffness_ = stiffness;
    mjData* d = data_.get();
    last_move_steps_ = drive_until_past(model_.get(), d, site_x_, cell * s_.x_g, dir, max_move_steps, [&](mjData* dd) {
      dd->ctrl[u_x_] = dir * drive_speed;  // not reset afterwards (the reference leaves it set)
      apply_spring(dd);
    });
    check_stable(d, "Bumps-1D");
  }

  void apply_spring(mjData* d) const { d->qfrc_applied[v_wide_] = -stiffness_ * d->qpos[q_wide_]; }

  int read_theta() const {
    const double a = deflection();
    if (a < left_threshold) return Left;
    if (a > right_threshold) return Right;
    return Neutral;
  }

  ModelPtr model_;
  DataPtr data_;
  int q_base_ = 0, mocap_bump1_ = 0, mocap_bump2_ = 0, q_wide_ = 0, v_wide_ = 0, q_narrow_ = 0, u_x_ = 0, u_narrow_ = 0,
      site_x_ = 0;
  State s_;
  int x_g0_ = 0, x_b10_ = 0, x_b20_ = 0, n_ = 0;
  double stiffness_ = file_stiffness;  // a model parameter in the reference: persists until a simulated move
  int last_move_steps_ = 0;
  bool started_ = false;
};

/// §1.7: to the left side of the right bump with the soft finger, then push it with the hard one.
struct Bumps1DExpert {
  int operator()(const Bumps1D::State& s) const {
    if (s.x_g >= s.x_b2) return Bumps1D::LeftSoft;
    if (s.x_g < s.x_b2 - 1) return Bumps1D::RightSoft;
    return Bumps1D::RightHard;
  }
};

static_assert(PrivilegedEnv<Bumps1D>);
static_assert(Expert<Bumps1DExpert, Bumps1D>);

}  // namespace cosil::mujoco
