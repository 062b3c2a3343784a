// Toy environments for the tests: the two-step cue task of cosil/core/concepts.hpp, and a continuous one.
#pragma once

#include "cosil/core/concepts.hpp"

namespace cosil::test {

/// A cue (±1) is shown at t = 0 and, with HideCue, hidden at t = 1; acting on it at t = 1 earns +1, else −1.
/// Without HideCue the cue stays in view: fully observable, so a Markovian policy can solve it.
template <bool HideCue>
struct CueTask {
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
    const float shown = HideCue ? 0.0f : (cue_ ? 1.0f : -1.0f);
    return {{shown, static_cast<float>(t_)}, reward, last, false, last && reward > 0};
  }
  int episode_limit() const { return 2; }
  State state() const { return cue_; }

 private:
  int cue_ = 0, t_ = 0;
};
using CueEnv = CueTask<true>;
using FullCueEnv = CueTask<false>;

inline int cue_expert(const int& cue) { return cue; }

/// The cue task without a state(): a plain Env, for the methods that need no expert.
struct PlainCueEnv : private CueEnv {
  using CueEnv::ActionSpace;
  using CueEnv::episode_limit;
  using CueEnv::ObservationSpace;
  using CueEnv::reset;
  using CueEnv::step;
};

/// Information gathering: a goal side (0 or 1) is hidden; action 2 "looks" (−0.1, the goal is shown in the next
/// observation), action 0 or 1 commits (+1 and success if it is the goal, −1 otherwise; the episode ends). The
/// state expert knows the goal and commits at once, so it never looks: an imitator that cannot see the goal
/// can only guess (success ≈ 0.5), while the best policy looks first (success 1). 4 steps.
struct LookEnv {
  using ActionSpace = Discrete<3>;
  using ObservationSpace = cosil::ObservationSpace<float, 2>;  // [goal shown (±1) or 0, time]
  using State = int;

  ObservationSpace::Observation reset(Rng& rng) {
    goal_ = static_cast<int>(rng.below(2));
    t_ = 0;
    return {0.0f, 0.0f};
  }
  Step<ObservationSpace::Observation> step(const int& action) {
    ++t_;
    if (action == 2) return {{goal_ ? 1.0f : -1.0f, static_cast<float>(t_)}, -0.1, false, t_ >= 4, false};
    const bool right = action == goal_;
    return {{0.0f, static_cast<float>(t_)}, right ? 1.0 : -1.0, true, false, right};
  }
  int episode_limit() const { return 4; }
  State state() const { return goal_; }

 private:
  int goal_ = 0, t_ = 0;
};

inline int look_expert(const int& goal) { return goal; }

/// A 1-D point must reach one side, x·goal ≥ 0.5; with HideGoal the side is shown at t = 0 only ([x, cue]), so
/// a policy must remember it, without it the side stays in view (fully observable). Continuous action in [-1, 1],
/// 0.1 per step; 20 steps.
template <bool HideGoal>
struct GoalTask {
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
    return {{x_, HideGoal ? 0.0f : goal_}, reached ? 1.0 : wrong ? -1.0 : -0.01, reached || wrong, !reached && !wrong && t_ >= 20, reached};
  }
  int episode_limit() const { return 20; }
  State state() const { return {x_, goal_}; }

 private:
  float x_ = 0.0f, goal_ = 1.0f;
  int t_ = 0;
};
using HiddenGoalEnv = GoalTask<true>;
using VisibleGoalEnv = GoalTask<false>;

}  // namespace cosil::test
