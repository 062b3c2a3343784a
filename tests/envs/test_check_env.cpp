// cosil::check_env (cosil/core/check_env.hpp): each deliberately broken environment has its one fault reported,
// naming it; the shipped domains without adapters pass (the MuJoCo and Box2D ones in tests/adapters).
#include <catch2/catch.hpp>

#include <cmath>
#include <limits>

#include "core/toy_envs.hpp"
#include "cosil/core/check_env.hpp"
#include "cosil/envs/car_flag.hpp"
#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"

using namespace cosil;

namespace {
enum class Fault { none, nan_observation, inf_reward, unseeded, both_flags, never_ends };

/// The cue task with one fault.
template <Fault F>
struct Faulty : test::CueEnv {
  ObservationSpace::Observation reset(Rng& rng) {
    auto o = test::CueEnv::reset(rng);
    if (F == Fault::unseeded) o[1] = static_cast<float>(++resets_ % 3);  // a draw that is not from rng
    t_ = 0;
    return o;
  }
  Step<ObservationSpace::Observation> step(const int& a) {
    auto st = test::CueEnv::step(a);
    ++t_;
    if (F == Fault::nan_observation && t_ == 1) st.observation[0] = std::nanf("");
    if (F == Fault::inf_reward && t_ == 2) st.reward = std::numeric_limits<double>::infinity();
    if (F == Fault::both_flags && st.terminated) st.truncated = true;
    if (F == Fault::never_ends) st.terminated = st.truncated = false;
    return st;
  }

 private:
  int resets_ = 0, t_ = 0;
};

int bad_expert(const int& cue) { return cue + 5; }  // outside Discrete<2>

/// A continuous env that breaks at its action bound: +1 gives a NaN observation.
struct CornerEnv : test::HiddenGoalEnv {
  Step<ObservationSpace::Observation> step(const ActionSpace::Action& a) {
    auto st = test::HiddenGoalEnv::step(a);
    if (a[0] == 1.0f) st.observation[0] = std::nanf("");
    return st;
  }
};

template <class E>
EnvReport check_cue(E& env) {
  Rng rng(1);
  return check_env(env, test::cue_expert, rng);
}
}  // namespace

TEST_CASE("check_env passes a sound environment and its expert", "[check_env]") {
  test::CueEnv env;
  const auto r = check_cue(env);
  INFO(r.text());
  CHECK(r.ok());
  CHECK(r.notes.empty());
  test::PlainCueEnv plain;  // no state(): a note, not a problem
  Rng rng(2);
  const auto p = check_env(plain, rng);
  CHECK(p.ok());
  REQUIRE(p.notes.size() == 1);
  CHECK_THAT(p.notes[0], Catch::Contains("no state()"));
}

TEST_CASE("check_env reports each fault of a broken environment, naming it", "[check_env]") {
  auto only = [](const EnvReport& r, const char* text) {
    INFO(r.text());
    REQUIRE(r.problems.size() == 1);
    CHECK_THAT(r.problems[0], Catch::Contains(text));
  };
  Faulty<Fault::nan_observation> nan_obs;
  only(check_cue(nan_obs), "non-finite observation[0] = nan (episode 0, step 1)");
  Faulty<Fault::inf_reward> inf_reward;
  only(check_cue(inf_reward), "non-finite reward = inf (episode 0, step 2)");
  Faulty<Fault::unseeded> unseeded;
  only(check_cue(unseeded), "reset() with the same seed gave another episode");
  Faulty<Fault::both_flags> both;
  only(check_cue(both), "terminated and truncated both (episode 0, step 2)");
  test::CueEnv env;
  Rng rng(3);
  only(check_env(env, bad_expert, rng), "the expert's action 5 is outside the action space (episode 0, step 0)");
  CornerEnv corner;
  Rng rng2(4);
  only(check_env(corner, rng2), "non-finite observation[0] = nan");
  Faulty<Fault::never_ends> endless;  // a note: the trainer truncates at the limit
  const auto r = check_cue(endless);
  CHECK(r.ok());
  REQUIRE(r.notes.size() == 1);
  CHECK_THAT(r.notes[0], Catch::Contains("did not end within episode_limit() = 2"));
}

TEST_CASE("check_env passes the shipped domains without adapters", "[check_env][envs]") {
  Rng rng(5);
  envs::CarFlag car;
  envs::CarFlagExpert car_expert;
  auto r = check_env(car, car_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
  envs::MinigridMemory memory;
  envs::MinigridMemoryExpert memory_expert;
  r = check_env(memory, memory_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
  envs::MinigridCrossing crossing;
  envs::MinigridCrossingExpert crossing_expert;
  r = check_env(crossing, crossing_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
}
