// Plugging your own environment and state expert into cosil through the concepts of cosil/core.
//
// The environment is the two-step cue task: a cue (left or right) is shown at t = 0 and hidden at t = 1,
// where the agent must act on it. A memoryless policy cannot do better than chance; the state expert,
// which reads the true state, always succeeds. This program checks the concepts at compile time, the
// environment and its expert at run time (cosil::check_env), and plays both for 1000 episodes.
#include <cstdio>

#include "cosil/core/check_env.hpp"
#include "cosil/cosil.hpp"

struct CueEnv {
  using ActionSpace = cosil::Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 2>;  // [cue or 0, time]
  using State = int;                                           // the cue

  ObservationSpace::Observation reset(cosil::Rng& rng) {
    cue_ = static_cast<int>(rng.below(2));
    t_ = 0;
    return {cue_ ? 1.0f : -1.0f, 0.0f};
  }
  cosil::Step<ObservationSpace::Observation> step(const int& action) {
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

static_assert(cosil::PrivilegedEnv<CueEnv>, "CueEnv must be a privileged environment");

template <cosil::PrivilegedEnv E, class Policy>
double success_rate(E& env, Policy&& choose, int episodes, cosil::Rng& rng) {
  int successes = 0;
  for (int i = 0; i < episodes; ++i) {
    env.reset(rng);
    cosil::Step<cosil::observation_t<E>> step{};
    do step = env.step(choose(env, rng));
    while (!step.done());
    successes += step.success;
  }
  return static_cast<double>(successes) / episodes;
}

int main() {
  CueEnv env;
  cosil::Rng rng(0);
  auto expert = [](const CueEnv::State& cue) { return cue; };
  static_assert(cosil::Expert<decltype(expert), CueEnv>);
  // the rules the training loop relies on: finite values, flags, seeding, the expert's actions in the space
  const cosil::EnvReport report = cosil::check_env(env, expert, rng);
  std::printf("check_env: %s", report.text().c_str());
  if (!report.ok()) return 1;

  const double random = success_rate(
      env, [](const CueEnv&, cosil::Rng& r) { return CueEnv::ActionSpace::sample(r); }, 1000, rng);
  const double expert_rate = success_rate(
      env, [&](const CueEnv& e, cosil::Rng&) { return expert(e.state()); }, 1000, rng);
  std::printf("cosil %s — two-step cue task, 1000 episodes each\n", cosil::version);
  std::printf("  random policy success: %.3f\n  state expert success:  %.3f\n", random, expert_rate);
  return expert_rate == 1.0 ? 0 : 1;
}
