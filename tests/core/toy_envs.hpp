// Toy environments for the tests: the two-step cue task of cosil/core/concepts.hpp, and a continuous one.
#pragma once

#include "cosil/core/concepts.hpp"

namespace cosil::test {

/// A cue (±1) is shown at t = 0 and hidden at t = 1; acting on it at t = 1 earns +1, else −1.
struct CueEnv {
  using ActionSpace = Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 2>;  // [cue or 0, time]
  using State = int;

  ObservationSpace::Observation reset(Rng& rng) {
    cue_ = static_cast<int>(rng.below(2));
    t_ = 0;
    return {cue_ ? 1.0f : -1.0f, 0.0f};
  }
  Step<ObservationSpace::Observation> step(const int& action) {
    ++t_;
    const bool last = t_ == 2;
    const double reward = last ? (action == cue_ ? 1.0 : -1.0) : 0.0;
    return {{0.0f, static_cast<float>(t_)}, reward, last, false, last && reward > 0};
  }
  int episode_limit() const { return 2; }
  State state() const { return cue_; }

 private:
  int cue_ = 0, t_ = 0;
};

inline int cue_expert(const int& cue) { return cue; }

/// A 1-D point must reach one side, x·goal ≥ 0.5; the side is shown at t = 0 only ([x, cue]), so a policy
/// must remember it. Continuous action in [-1, 1], 0.1 per step; 20 steps.
struct HiddenGoalEnv {
  using ActionSpace = Box<1>;
  using ObservationSpace = cosil::ObservationSpace<float, 2>;
  using State = std::array<float, 2>;  // position, goal side

  ObservationSpace::Observation reset(Rng& rng) {
    x_ = 0.0f;
    goal_ = rng.below(2) ? 1.0f : -1.0f;
    t_ = 0;
    return {x_, goal_};
  }
  Step<ObservationSpace::Observation> step(const ActionSpace::Action& a) {
    x_ += 0.1f * ActionSpace::clip(a)[0];
    ++t_;
    const bool reached = x_ * goal_ >= 0.5f, wrong = x_ * goal_ <= -0.5f;
    return {{x_, 0.0f}, reached ? 1.0 : wrong ? -1.0 : -0.01, reached || wrong, !reached && !wrong && t_ >= 20, reached};
  }
  int episode_limit() const { return 20; }
  State state() const { return {x_, goal_}; }

 private:
  float x_ = 0.0f, goal_ = 1.0f;
  int t_ = 0;
};

}  // namespace cosil::test
