#include <catch2/catch.hpp>

#include <cmath>
#include <vector>

#include "cosil/adapters/box2d/lunar_lander.hpp"
#include "cosil/core/check_env.hpp"

using namespace cosil;
using box2d::LunarLanderP;
using box2d::LunarLanderSim;
using box2d::LunarLanderV;

namespace {
double shaping(const LunarLanderSim::State& s) {
  return -100 * std::hypot(double(s[0]), double(s[1])) - 100 * std::hypot(double(s[2]), double(s[3])) -
         100 * std::abs(double(s[4])) + 10 * s[6] + 10 * s[7];
}

struct Returns {
  double mean = 0, sd = 0;
  int rested = 0, crashed = 0, truncated = 0;
};

template <class Env, class Policy>
Returns run_episodes(Env& env, Policy policy, int episodes, std::uint64_t seed) {
  Rng rng(seed);
  Returns r;
  double sum = 0, sq = 0;
  for (int e = 0; e < episodes; ++e) {
    env.reset(rng);
    double ret = 0;
    Step<typename Env::Observation> st;
    do {
      st = env.step(policy(env.state()));
      ret += st.reward;
    } while (!st.done());
    if (st.truncated) ++r.truncated;
    else if (st.reward == 100.0) ++r.rested;
    else if (st.reward == -100.0) ++r.crashed;
    sum += ret;
    sq += ret * ret;
  }
  r.mean = sum / episodes;
  r.sd = std::sqrt(std::max(0.0, sq / episodes - r.mean * r.mean));
  return r;
}
}  // namespace

TEST_CASE("LunarLander: terrain, the flat pad and the starting pose", "[box2d][lunarlander]") {
  LunarLanderSim sim;
  for (std::uint64_t seed : {1u, 2u, 3u}) {
    const auto s = sim.reset(seed);
    CHECK(sim.helipad_x1() == Approx(8.0));
    CHECK(sim.helipad_x2() == Approx(12.0));
    CHECK(sim.helipad_y() == Approx(40.0 / 12.0));
    // The moon: the floor edge plus 10 terrain edges; the two over the pad [8, 12] are flat at 0.99 H/4 = 3.30
    // (heights 3..7 set to H/4, smoothed over three neighbours with gym's factor 0.33).
    const b2Body* moon = sim.world()->GetBodyList();
    while (moon && moon->GetType() != b2_staticBody) moon = moon->GetNext();
    REQUIRE(moon != nullptr);
    int edges = 0, flat = 0;
    for (const b2Fixture* f = moon->GetFixtureList(); f; f = f->GetNext()) {
      const auto* e = static_cast<const b2EdgeShape*>(f->GetShape());
      ++edges;
      if (e->m_vertex1.x >= 8.0f - 1e-4f && e->m_vertex2.x <= 12.0f + 1e-4f && e->m_vertex1.y != 0.0f) {
        CHECK(e->m_vertex1.y == Approx(0.99 * 40.0 / 12.0).epsilon(1e-5));
        CHECK(e->m_vertex2.y == Approx(0.99 * 40.0 / 12.0).epsilon(1e-5));
        CHECK(f->GetFriction() == Approx(0.1f));
        ++flat;
      }
    }
    CHECK(edges == 11);
    CHECK(flat == 2);
    // After the first step the lander is near the top centre, level, slightly pushed; no leg touches.
    // (The random push of up to 1000 N acts for one step of 1/50 s on a hull of about 4.8 kg.)
    CHECK(std::abs(s[0]) < 0.01f);
    CHECK(s[1] == Approx((40.0 / 3.0 - (40.0 / 12.0 + 18.0 / 30.0)) / (40.0 / 6.0)).margin(0.05));
    CHECK(std::abs(s[4]) < 0.01f);
    CHECK(s[6] == 0.0f);
    CHECK(s[7] == 0.0f);
    // Lander 5.0 density hull, two 1.0 density legs; the hull collides only with the ground (mask 0x001).
    CHECK(sim.lander()->GetFixtureList()->GetFilterData().categoryBits == 0x0010);
    CHECK(sim.lander()->GetFixtureList()->GetFilterData().maskBits == 0x0001);
    CHECK(sim.leg(0)->GetFixtureList()->GetFilterData().categoryBits == 0x0020);
  }
}

TEST_CASE("LunarLander-P and -V observe their fields of the full state; the expert reads the full state", "[box2d][lunarlander]") {
  LunarLanderP p;
  LunarLanderV v;
  Rng rp(5), rv(5);
  auto op = p.reset(rp);
  auto ov = v.reset(rv);
  box2d::LunarLanderHeuristic expert;
  for (int t = 0; t < 60; ++t) {
    const auto s = p.state();
    REQUIRE(v.state() == s);  // same seed, same actions: same state
    CHECK(op == LunarLanderP::Observation{s[0], s[1], s[4], s[6], s[7]});
    CHECK(ov == LunarLanderV::Observation{s[2], s[3], s[5], s[6], s[7]});
    const auto a = expert(s);
    const auto sp = p.step(a);
    const auto sv = v.step(a);
    op = sp.observation;
    ov = sv.observation;
    CHECK(sp.reward == sv.reward);
    CHECK_FALSE(sp.success);
  }
}

TEST_CASE("LunarLander: reward is the change in shaping minus fuel; actions are clipped", "[box2d][lunarlander]") {
  LunarLanderSim sim;
  auto prev = sim.reset(11);
  // main engine at 0.6 → power 0.8, fuel 0.24; side at −0.7 → power 0.7, fuel 0.021; no-op → no fuel.
  const double actions[][2] = {{0.6, -0.7}, {0.0, 0.0}, {-0.5, 0.3}, {1.0, 1.0}, {0.2, 0.6}};
  const double fuel[] = {0.3 * 0.8 + 0.03 * 0.7, 0.0, 0.0, 0.3 + 0.03, 0.3 * 0.6 + 0.03 * 0.6};
  for (int k = 0; k < 5; ++k) {
    const auto out = sim.step(actions[k][0], actions[k][1]);
    REQUIRE_FALSE(out.done);
    // gym shapes with the double state; the float32 copies differ by ≤ 6e-8 per field, ≤ 1e-4 in the reward
    CHECK(out.reward == Approx(shaping(out.state) - shaping(prev) - fuel[k]).margin(1e-4));
    prev = out.state;
  }
  // Clipping: (5, −9) acts exactly as (1, −1) from the same seed.
  LunarLanderSim a, b;
  a.reset(3);
  b.reset(3);
  for (int t = 0; t < 20; ++t) CHECK(a.step(5.0, -9.0).state == b.step(1.0, -1.0).state);
  // The engines act: full main thrust slows the fall compared with doing nothing.
  LunarLanderSim up, down;
  up.reset(4);
  down.reset(4);
  for (int t = 0; t < 30; ++t) {
    up.step(1.0, 0.0);
    down.step(0.0, 0.0);
  }
  CHECK(up.state()[3] > down.state()[3] + 0.1f);
}

TEST_CASE("LunarLander: crash and off-screen give −100, coming to rest +100, and the limit truncates", "[box2d][lunarlander]") {
  // Doing nothing: the lander falls and its hull hits the ground (or it drifts off) — terminal, −100.
  LunarLanderP free_fall(1000);
  const auto nothing = [](const LunarLanderSim::State&) { return Box<2>::Action{0.0f, 0.0f}; };
  const Returns r0 = run_episodes(free_fall, nothing, 50, 21);
  CHECK(r0.crashed + r0.rested == 50);
  CHECK(r0.crashed >= 40);
  // Full side thrust to the right spins the lander away: it leaves the screen or crashes, −100.
  LunarLanderP sideways(1000);
  const auto right = [](const LunarLanderSim::State&) { return Box<2>::Action{1.0f, 1.0f}; };
  const Returns r1 = run_episodes(sideways, right, 20, 22);
  CHECK(r1.crashed == 20);
  // At the paper's 160-step limit the heuristic never comes to rest: every episode is truncated at 160.
  LunarLanderP env;
  CHECK(env.episode_limit() == 160);
  Rng rng(23);
  env.reset(rng);
  box2d::LunarLanderHeuristic expert;
  int steps = 0;
  Step<LunarLanderP::Observation> st;
  do {
    st = env.step(expert(env.state()));
    ++steps;
  } while (!st.done());
  CHECK(steps == 160);
  CHECK(st.truncated);
  CHECK_FALSE(st.terminated);
}

TEST_CASE("LunarLander: bad input is rejected", "[box2d][lunarlander]") {
  LunarLanderSim sim;
  CHECK_THROWS_WITH(sim.step(0.0, 0.0), Catch::Contains("before reset"));
  sim.reset(1);
  CHECK_THROWS_WITH(sim.step(std::nan(""), 0.0), Catch::Contains("action[0]"));
  CHECK_THROWS_WITH(sim.step(0.0, INFINITY), Catch::Contains("action[1]"));
  CHECK_THROWS_WITH(LunarLanderP(0), Catch::Contains("episode_limit = 0"));
}

TEST_CASE("LunarLander: same seed, same trajectory, whatever came before", "[box2d][lunarlander]") {
  const auto trajectory = [](LunarLanderV& env, std::uint64_t seed) {
    Rng rng(seed);
    std::vector<float> out;
    auto o = env.reset(rng);
    out.insert(out.end(), o.begin(), o.end());
    box2d::LunarLanderHeuristic expert;
    for (int t = 0; t < 160; ++t) {
      const auto st = env.step(expert(env.state()));
      out.insert(out.end(), st.observation.begin(), st.observation.end());
      out.push_back(float(st.reward));
      if (st.done()) break;
    }
    return out;
  };
  LunarLanderV a, b;
  const auto first = trajectory(a, 99);
  trajectory(b, 1);  // b has run another episode before
  CHECK(trajectory(b, 99) == first);
  CHECK(trajectory(a, 100) != first);
}

// gym's heuristic on the full state (docs/domains.md §4.5; the reference re-implementation measured 282 (sd 29) at the
// 1000-step limit and 159 (sd 22) at 160, over 300 episodes). With 100 episodes the standard error is about 3 and
// 2.2; the tolerances (±20, ±15) are about 6 standard errors, leaving room for Box2D 2.4 vs 2.3 differences and a
// different random generator while still failing on any real error in the dynamics or the reward.
TEST_CASE("LunarLander: the heuristic expert's returns at the 1000- and 160-step limits", "[box2d][lunarlander]") {
  box2d::LunarLanderHeuristic expert;
  LunarLanderP long_env(1000);
  const Returns r1000 = run_episodes(long_env, expert, 100, 1);
  CHECK(r1000.mean == Approx(282.0).margin(20.0));
  CHECK(r1000.rested >= 95);  // it lands and comes to rest (reference: 299 of 300)
  LunarLanderP env;
  const Returns r160 = run_episodes(env, expert, 100, 2);
  CHECK(r160.mean == Approx(159.0).margin(15.0));
  CHECK(r160.truncated == 100);
  CHECK(r160.sd > 5.0);  // episodes differ: terrain and push are random
}

TEST_CASE("check_env passes LunarLander-P and -V with the heuristic expert", "[box2d][check_env]") {
  Rng rng(8);
  LunarLanderP p;
  LunarLanderV v;
  box2d::LunarLanderHeuristic expert;
  auto r = check_env(p, expert, rng);
  INFO(r.text());
  CHECK(r.ok());
  r = check_env(v, expert, rng);
  INFO(r.text());
  CHECK(r.ok());
}
