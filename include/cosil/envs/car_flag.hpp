// cosil/envs/car_flag.hpp — Car-Flag (continuous), docs/domains.md §3.
//
// A car on a flat track [−1.1, 1.1] must reach the green flag ("heaven", +1) at one end and avoid the red one
// ("hell", −1) at the other; the sides are drawn per episode and hidden. The blue flag's region 0.3 ≤ x ≤ 0.7
// reveals heaven's side while the car is in it (observation `dir`), and heaven pays +1 only once the blue region
// was visited. The state expert drives at full throttle towards heaven: it succeeds only when heaven is on the
// right (it then passes the blue region on its way), i.e. in about half of the episodes, which makes it
// sub-optimal under partial observability by construction. The optimal history policy visits the blue flag,
// remembers the side, then drives to heaven.
#pragma once

#include <algorithm>
#include <array>

#include "cosil/core/concepts.hpp"
#include "cosil/train/defaults.hpp"

namespace cosil::envs {

class CarFlag {
 public:
  using ActionSpace = Box<1>;
  using ObservationSpace = cosil::ObservationSpace<float, 3>;  // [x, v, dir]
  using Observation = ObservationSpace::Observation;
  struct State {
    double x = 0, v = 0;
    int heaven = 1;  ///< +1: heaven on the right; −1: on the left (the expert's input)
    bool visited_blue = false, reached_heaven = false;
    /// [x, v, heaven side, blue flag visited]: what an asymmetric critic reads (cosil/core/state_features.hpp).
    std::array<float, 4> features() const {
      return {static_cast<float>(x), static_cast<float>(v), static_cast<float>(heaven), visited_blue ? 1.0f : 0.0f};
    }
  };

  static constexpr double min_position = -1.1, max_position = 1.1, max_speed = 0.07, power = 0.0015;
  static constexpr double blue_low = 0.3, blue_high = 0.7;  // priest at 0.5, half-width 0.2 (inclusive)
  static constexpr int limit = 160;
  /// docs/algorithms.md §4.2: 1000 iterations (160 × 1005 = 160,800 steps), ρ 1, γ 0.9, lr 1e-3, α lr 1e-3,
  /// 20 evaluation episodes every 5 iterations, D̄ = 1 squared action unit [D14].
  static constexpr PaperDefaults paper_defaults{.iterations = 1000, .updates_per_step = 1.0, .gamma = 0.9, .lr = 1e-3,
                                                .alpha_lr = 1e-3, .eval_interval = 5, .eval_episodes = 20,
                                                .target_divergence = 1.0};

  Observation reset(Rng& rng) {
    s_ = State{};
    s_.heaven = rng.below(2) == 0 ? 1 : -1;  // randint(2) == 0: heaven on the right
    s_.x = rng.uniform(-0.2, 0.2);
    steps_ = 0;
    return {static_cast<float>(s_.x), 0.0f, 0.0f};
  }

  Step<Observation> step(const ActionSpace::Action& action) {
    const double f = std::clamp(static_cast<double>(action[0]), -1.0, 1.0);
    s_.v = std::clamp(s_.v + power * f, -max_speed, max_speed);  // semi-implicit Euler, flat track
    s_.x = std::clamp(s_.x + s_.v, min_position, max_position);
    if (s_.x == min_position && s_.v < 0) s_.v = 0;  // left wall only, as in MountainCar
    ++steps_;
    const bool at_flag = s_.x >= 1.0 || s_.x <= -1.0;
    double dir = 0.0;
    if (s_.x >= blue_low && s_.x <= blue_high) {
      s_.visited_blue = true;
      dir = s_.heaven;
    }
    double reward = -0.01;
    if (at_flag) {
      const int side = s_.x >= 1.0 ? 1 : -1;
      if (side == s_.heaven) {
        if (s_.visited_blue) {
          reward += 1.0;
          s_.reached_heaven = true;
        }
      } else {
        reward -= 1.0;
      }
    }
    Step<Observation> st;
    st.observation = {static_cast<float>(s_.x), static_cast<float>(s_.v), static_cast<float>(dir)};
    st.reward = reward;
    st.terminated = at_flag;
    st.truncated = !at_flag && steps_ >= limit;
    st.success = s_.reached_heaven;
    return st;
  }

  int episode_limit() const { return limit; }
  State state() const { return s_; }

 private:
  State s_;
  int steps_ = 0;
};

/// Full throttle towards heaven (docs/domains.md §3.6).
struct CarFlagExpert {
  CarFlag::ActionSpace::Action operator()(const CarFlag::State& s) const { return {s.heaven > 0 ? 1.0f : -1.0f}; }
};

static_assert(PrivilegedEnv<CarFlag>);
static_assert(Expert<CarFlagExpert, CarFlag>);

}  // namespace cosil::envs
