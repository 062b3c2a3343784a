#include <catch2/catch.hpp>

#include "cosil/envs/car_flag.hpp"

using namespace cosil;
using envs::CarFlag;

TEST_CASE("Car-Flag: reset, observation layout and the blue region", "[envs][car-flag]") {
  CarFlag env;
  Rng rng(1);
  for (int i = 0; i < 100; ++i) {
    const auto o = env.reset(rng);
    CHECK(o[0] >= -0.2f);
    CHECK(o[0] <= 0.2f);
    CHECK(o[1] == 0.0f);
    CHECK(o[2] == 0.0f);
  }
  // drive right from the reset position: dir shows heaven's side only inside [0.3, 0.7]
  env.reset(rng);
  const int heaven = env.state().heaven;
  bool seen_blue = false;
  for (int t = 0; t < 160; ++t) {
    const auto st = env.step({1.0f});
    const double x = env.state().x;
    if (x >= 0.3 && x <= 0.7) {
      CHECK(st.observation[2] == static_cast<float>(heaven));
      seen_blue = true;
    } else {
      CHECK(st.observation[2] == 0.0f);
    }
    CHECK(std::abs(st.observation[1]) <= 0.07f + 1e-7f);
    if (st.done()) break;
  }
  CHECK(seen_blue);
}

TEST_CASE("Car-Flag: dynamics and rewards against hand-worked steps", "[envs][car-flag]") {
  CarFlag env;
  Rng rng(2);
  env.reset(rng);
  const double x0 = env.state().x;
  auto st = env.step({1.0f});  // v = 0.0015, x = x0 + 0.0015
  CHECK(env.state().v == Approx(0.0015));
  CHECK(env.state().x == Approx(x0 + 0.0015));
  CHECK(st.reward == Approx(-0.01));
  st = env.step({5.0f});  // clipped to 1: v = 0.003
  CHECK(env.state().v == Approx(0.003));
  st = env.step({-1.0f});  // v = 0.0015
  CHECK(env.state().v == Approx(0.0015));
  CHECK_FALSE(st.done());
}

TEST_CASE("Car-Flag: heaven pays only after the blue region; hell costs 1; the limit truncates", "[envs][car-flag]") {
  CarFlag env;
  Rng rng(3);
  int right = 0, left = 0;
  for (int ep = 0; ep < 200; ++ep) {
    env.reset(rng);
    const int heaven = env.state().heaven;
    Step<CarFlag::Observation> st;
    double ret = 0;
    int steps = 0;
    do {
      st = env.step({-1.0f});  // always left: never visits the blue region
      ret += st.reward;
      ++steps;
    } while (!st.done());
    CHECK(st.terminated);
    CHECK_FALSE(st.success);
    if (heaven < 0) {  // reached heaven unvisited: −0.01 only, still terminates
      CHECK(ret == Approx(-0.01 * steps));
      ++left;
    } else {
      CHECK(ret == Approx(-0.01 * steps - 1.0));
      ++right;
    }
  }
  CHECK(left > 60);
  CHECK(right > 60);
  env.reset(rng);
  Step<CarFlag::Observation> st;
  for (int t = 0; t < 160; ++t) st = env.step({0.0f});
  CHECK(st.truncated);
  CHECK_FALSE(st.terminated);
}

TEST_CASE("Car-Flag: the state expert succeeds exactly when heaven is on the right (~50%)", "[envs][car-flag]") {
  CarFlag env;
  envs::CarFlagExpert expert;
  Rng rng(4);
  int successes = 0;
  const int episodes = 1000;
  for (int ep = 0; ep < episodes; ++ep) {
    env.reset(rng);
    const bool right = env.state().heaven > 0;
    Step<CarFlag::Observation> st;
    int steps = 0;
    do {
      st = env.step(expert(env.state()));
      ++steps;
    } while (!st.done());
    CHECK(st.success == right);
    CHECK(steps >= 31);
    CHECK(steps <= 45);
    successes += st.success;
  }
  // binomial(1000, 0.5): 4.5 standard deviations
  CHECK(successes == Approx(500).margin(72));
}

TEST_CASE("Car-Flag: same seed, same trajectory", "[envs][car-flag]") {
  CarFlag a, b;
  Rng ra(9), rb(9);
  a.reset(ra);
  b.reset(rb);
  for (int t = 0; t < 50; ++t) {
    const float u = static_cast<float>(std::sin(t));
    const auto sa = a.step({u}), sb = b.step({u});
    CHECK(sa.observation == sb.observation);
    CHECK(sa.reward == sb.reward);
  }
}
