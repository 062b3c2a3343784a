#include <catch2/catch.hpp>

#include "cosil/core/concepts.hpp"
#include "toy_envs.hpp"

using namespace cosil;

// A conforming environment satisfies the concepts; types that miss one requirement are rejected.
static_assert(Env<test::CueEnv>);
static_assert(PrivilegedEnv<test::CueEnv>);
static_assert(Expert<decltype(&test::cue_expert), test::CueEnv>);
static_assert(PrivilegedEnv<test::HiddenGoalEnv>);

namespace {
struct NoState {  // an Env without a privileged state
  using ActionSpace = Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 1>;
  ObservationSpace::Observation reset(Rng&) { return {0.0f}; }
  Step<ObservationSpace::Observation> step(const int&) { return {}; }
  int episode_limit() const { return 1; }
};
struct NoLimit {  // misses episode_limit()
  using ActionSpace = Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 1>;
  ObservationSpace::Observation reset(Rng&) { return {0.0f}; }
  Step<ObservationSpace::Observation> step(const int&) { return {}; }
};
struct ResetWithoutRng {  // reset() takes no explicit RNG: hidden randomness is not allowed
  using ActionSpace = Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 1>;
  ObservationSpace::Observation reset() { return {0.0f}; }
  Step<ObservationSpace::Observation> step(const int&) { return {}; }
  int episode_limit() const { return 1; }
};
struct BadSpace {  // an action space the learners do not know
  struct ActionSpace {
    using Action = int;
  };
  using ObservationSpace = cosil::ObservationSpace<float, 1>;
  ObservationSpace::Observation reset(Rng&) { return {0.0f}; }
  Step<ObservationSpace::Observation> step(const int&) { return {}; }
  int episode_limit() const { return 1; }
};
}  // namespace

static_assert(Env<NoState> && !PrivilegedEnv<NoState>);
static_assert(!Env<NoLimit>);
static_assert(!Env<ResetWithoutRng>);
static_assert(!Env<BadSpace>);
static_assert(!Expert<int (*)(const std::string&), test::CueEnv>);
static_assert(ActionSpace<Discrete<3>> && ActionSpace<Box<2>> && !ActionSpace<int>);

TEST_CASE("the cue environment follows the Env contract", "[core][concepts]") {
  test::CueEnv env;
  Rng rng(7);
  int successes = 0;
  for (int episode = 0; episode < 200; ++episode) {
    const auto o0 = env.reset(rng);
    const int cue = env.state();
    CHECK(o0[0] == (cue ? 1.0f : -1.0f));
    const auto s1 = env.step(0);
    CHECK_FALSE(s1.done());
    CHECK(s1.observation[0] == 0.0f);  // the cue is hidden at t = 1
    const auto s2 = env.step(test::cue_expert(env.state()));
    CHECK(s2.terminated);
    CHECK_FALSE(s2.truncated);
    successes += s2.success;
  }
  CHECK(successes == 200);  // the state expert always succeeds
}

TEST_CASE("action spaces sample inside themselves and clip", "[core][spaces]") {
  Rng rng(1);
  for (int i = 0; i < 1000; ++i) {
    CHECK(Discrete<4>::contains(Discrete<4>::sample(rng)));
    CHECK(Box<3>::contains(Box<3>::sample(rng)));
  }
  CHECK(Box<2>::clip({2.0f, -3.0f}) == Box<2>::Action{1.0f, -1.0f});
  CHECK_FALSE(Discrete<4>::contains(4));
  CHECK_FALSE(Discrete<4>::contains(-1));
  STATIC_REQUIRE(cosil::ObservationSpace<std::uint8_t, 7, 7, 3>::size == 147);
}
