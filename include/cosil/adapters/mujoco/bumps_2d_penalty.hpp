// cosil/adapters/mujoco/bumps_2d_penalty.hpp — Bumps-2D with a penalty (docs/domains.md §2.9), the domain of the
// paper's "Limitations" experiment. Needs the target cosil::mujoco.
//
// The same finger, grid, bumps, moves and state expert as Bumps-2D (bumps_2d.hpp), with three changes that make
// the expert's advice costly: a Stay on the large bump before both bumps have been touched pays −100 (the task
// still pays 1 for a Stay on it after both); the episode ends at the second Stay (or at the successful one, or at
// the 100-step limit); and the observation carries the two touched flags instead of the last action, so the flags
// need no memory. The expert (Bumps2DExpert) still goes straight to the large bump and stays, so it collects the
// penalty whenever its path misses the small bump — most layouts. Imitating it is punished; the paper reports SAC
// ahead of COSIL and ADV-Off here. This follows the reference's `bumps_2d_penalty.py` (branch dev-domains).
#pragma once

#include "cosil/adapters/mujoco/bumps_2d.hpp"

namespace cosil::mujoco {

class Bumps2DPenalty {
 public:
  using ActionSpace = Bumps2D::ActionSpace;
  using ObservationSpace = cosil::ObservationSpace<float, 5>;  ///< [x_g/3, y_g/3, θ/4, touched1, touched2]
  using Observation = ObservationSpace::Observation;
  using State = Bumps2D::State;  ///< the expert's input, as in Bumps-2D

  /// Only the layout option applies: the Stays that end an episode are this variant's own rule.
  struct Options {
    int fixed_layout = -1;  ///< as Bumps2D::Options::fixed_layout
  };

  static constexpr double penalty = -100.0;      ///< a Stay on the large bump before both bumps were touched
  static constexpr int stays_per_episode = 2;    ///< the episode ends at the second Stay
  static constexpr int limit = Bumps2D::limit;
  static constexpr PaperDefaults paper_defaults = Bumps2D::paper_defaults;

  Bumps2DPenalty() : Bumps2DPenalty(Options{}) {}
  explicit Bumps2DPenalty(Options options) : inner_(Bumps2D::Options{false, options.fixed_layout}) {}

  Observation reset(Rng& rng) {
    inner_.reset(rng);
    stays_ = 0;
    return observe();
  }
  /// Starts an episode from a given layout (checked as Bumps2D::reset_layout).
  Observation reset_layout(int x_g, int y_g, int x_b1, int y_b1, int x_b2, int y_b2) {
    inner_.reset_layout(x_g, y_g, x_b1, y_b1, x_b2, y_b2);
    stays_ = 0;
    return observe();
  }

  Step<Observation> step(const int& action) {
    const Step<Bumps2D::Observation> inner = inner_.step(action);  // moves, θ, touched flags, the +1 for success
    const State& s = inner_.state();
    Step<Observation> st;
    st.observation = observe();
    st.reward = inner.reward;
    st.success = inner.success;
    if (action == Bumps2D::Stay) {
      ++stays_;
      if (s.on_large_bump() && !(s.touched1 && s.touched2)) st.reward += penalty;
    }
    st.terminated = st.success || stays_ >= stays_per_episode;
    st.truncated = !st.terminated && inner.truncated;
    return st;
  }

  int episode_limit() const { return limit; }
  State state() const { return inner_.state(); }
  int stays() const { return stays_; }
  double deflection() const { return inner_.deflection(); }

 private:
  Observation observe() const {
    const State& s = inner_.state();
    return {s.x_g / 3.0f, s.y_g / 3.0f, s.theta / 4.0f, s.touched1 ? 1.0f : 0.0f, s.touched2 ? 1.0f : 0.0f};
  }

  Bumps2D inner_;
  int stays_ = 0;
};

static_assert(PrivilegedEnv<Bumps2DPenalty>);
static_assert(Expert<Bumps2DExpert, Bumps2DPenalty>);

}  // namespace cosil::mujoco
