#include <catch2/catch.hpp>

#include <map>
#include <string>
#include <vector>

#include "cosil/adapters/mujoco/bumps_1d.hpp"
#include "cosil/core/check_env.hpp"
#include "cosil/adapters/mujoco/bumps_2d.hpp"
#include "cosil/adapters/mujoco/bumps_2d_penalty.hpp"

using namespace cosil;
using mujoco::Bumps1D;
using mujoco::Bumps2D;
using mujoco::Bumps2DPenalty;

namespace {
// 30 random actions from `seed`: observations, the exact deflection and rewards, for the determinism checks.
template <class Bumps>
std::vector<double> trajectory(Bumps& env, std::uint64_t seed) {
  Rng rng(seed), policy(seed + 7);
  std::vector<double> out;
  env.reset(rng);
  for (int t = 0; t < 30; ++t) {
    const auto st = env.step(static_cast<int>(policy.below(Bumps::ActionSpace::size)));
    out.insert(out.end(), {double(st.observation[0]), double(st.observation[1]), env.deflection(), st.reward});
    if (st.done()) break;
  }
  return out;
}

// The fraction of `n` episodes the state expert succeeds in.
template <class Bumps, class X>
double expert_success_rate(int n, std::uint64_t seed) {
  Bumps env;
  X expert;
  Rng rng(seed);
  int success = 0;
  for (int ep = 0; ep < n; ++ep) {
    env.reset(rng);
    Step<typename Bumps::Observation> st;
    do st = env.step(expert(env.state()));
    while (!st.done());
    success += st.success;
  }
  return success / double(n);
}
}  // namespace

// ---------------------------------------------------------------------------------------------------------------
// Bumps-1D (docs/domains.md §1)

TEST_CASE("Bumps-1D: reset distribution and observation layout", "[mujoco][bumps-1d]") {
  Bumps1D env;
  Rng rng(1);
  std::array<int, 3> region{};
  std::map<int, int> gap;
  const int n = 3000;
  for (int i = 0; i < n; ++i) {
    const auto o = env.reset(rng);
    const auto s = env.state();
    REQUIRE(s.x_b1 >= 2);
    REQUIRE(s.x_b1 <= 10);
    REQUIRE(s.x_b2 <= 12);
    REQUIRE(s.x_b2 - s.x_b1 >= 2);
    REQUIRE(s.x_b2 - s.x_b1 <= 7);
    REQUIRE(s.x_g != s.x_b1);
    REQUIRE(s.x_g != s.x_b2);
    REQUIRE(s.theta == Bumps1D::Neutral);  // the gripper never starts on a bump
    REQUIRE(o == Bumps1D::Observation{s.x_g / 14.0f, 0.5f, -1.0f / 3.0f});
    REQUIRE(s.normalised() == std::array<float, 4>{s.x_g / 14.0f, 0.5f, s.x_b1 / 14.0f, s.x_b2 / 14.0f});
    ++region[s.x_g < s.x_b1 ? 0 : s.x_g < s.x_b2 ? 1 : 2];
    ++gap[s.x_b2 - s.x_b1];
  }
  for (int r : region) CHECK(r / double(n) == Approx(1.0 / 3).margin(0.03));  // each region 1/3 (3.5 sd)
  CHECK(gap.size() == 6);                                                      // every gap 2..7 occurs
}

TEST_CASE("Bumps-1D: pushes, rewards and termination against hand-worked episodes", "[mujoco][bumps-1d]") {
  Bumps1D env;
  SECTION("soft over the left bump, then pushing it left ends the episode with 0") {
    env.reset_layout(3, 5, 9);
    env.step(Bumps1D::RightSoft);
    auto st = env.step(Bumps1D::RightSoft);  // onto bump 1 from the left
    CHECK(env.state().x_g == 5);
    CHECK(env.state().theta == Bumps1D::Left);
    CHECK(st.observation == Bumps1D::Observation{5 / 14.0f, 0.0f, 2 / 3.0f});
    st = env.step(Bumps1D::RightSoft);  // off it: neutral
    CHECK(env.state().theta == Bumps1D::Neutral);
    CHECK_FALSE(st.done());
    st = env.step(Bumps1D::LeftHard);  // x_g = x_b1 + 1, neutral: pushes bump 1 left
    CHECK(env.state().x_b1 == 4);
    CHECK(env.state().x_g == 5);
    CHECK(env.state().theta == Bumps1D::Right);  // set directly
    CHECK(st.terminated);
    CHECK(st.reward == 0.0);
    CHECK_FALSE(st.success);
  }
  SECTION("the first hard move is soft; pushing the right bump right pays 1") {
    env.reset_layout(8, 5, 9);
    auto st = env.step(Bumps1D::RightHard);  // substituted by right-soft
    CHECK(st.observation[2] == Approx(2 / 3.0f));
    CHECK(env.state().x_g == 9);
    CHECK(env.state().theta == Bumps1D::Left);
    CHECK(env.state().x_b2 == 9);
    st = env.step(Bumps1D::RightHard);  // on bump 2 with θ = LEFT: pushes it
    CHECK(env.state().x_b2 == 10);
    CHECK(env.state().x_g == 10);
    CHECK(env.last_move_steps() == 0);  // logical, not simulated
    CHECK(st.terminated);
    CHECK(st.reward == 1.0);
    CHECK(st.success);
  }
  SECTION("the blind push from between the bumps gets nothing") {
    env.reset_layout(6, 5, 9);
    env.step(Bumps1D::RightSoft);
    env.step(Bumps1D::RightSoft);
    const auto st = env.step(Bumps1D::RightHard);  // n = 3 = x_b2 − x_g0
    CHECK(env.state().x_b2 == 10);
    CHECK(st.terminated);
    CHECK(st.reward == 0.0);
  }
  SECTION("the same push after a detour pays 1") {
    env.reset_layout(7, 5, 9);
    env.step(Bumps1D::LeftSoft);
    env.step(Bumps1D::RightSoft);
    env.step(Bumps1D::RightSoft);
    const auto st = env.step(Bumps1D::RightHard);  // n = 4 ≠ 2
    CHECK(st.reward == 1.0);
  }
  SECTION("pushing the right bump leftwards ends with 0") {
    env.reset_layout(10, 5, 9);
    env.step(Bumps1D::LeftSoft);  // onto bump 2 from the right
    CHECK(env.state().theta == Bumps1D::Right);
    const auto st = env.step(Bumps1D::LeftHard);
    CHECK(env.state().x_b2 == 8);
    CHECK(st.terminated);
    CHECK(st.reward == 0.0);
  }
  SECTION("a hard move that touches nothing is simulated and pushes nothing") {
    env.reset_layout(2, 5, 9);
    env.step(Bumps1D::RightSoft);
    const auto st = env.step(Bumps1D::RightHard);
    CHECK(env.state().x_g == 4);
    CHECK(env.last_move_steps() > 300);
    CHECK(env.state().x_b1 == 5);
    CHECK_FALSE(st.done());
  }
  SECTION("moves past the range limits are no-ops; the limit of 100 truncates") {
    env.reset_layout(0, 5, 9);
    auto st = env.step(Bumps1D::LeftSoft);
    CHECK(env.state().x_g == 0);
    CHECK(env.last_move_steps() == 0);
    CHECK(st.observation == Bumps1D::Observation{0.0f, 0.5f, 0.0f});
    for (int t = 2; t <= 100; ++t) {
      st = env.step(t % 2 ? Bumps1D::LeftSoft : Bumps1D::LeftHard);
      REQUIRE(st.terminated == false);
      REQUIRE(st.truncated == (t == 100));
    }
  }
}

// The intended physics (§1.5): a soft move ending on a bump leaves the finger deflected on the dome — θ = LEFT
// arriving from the left, RIGHT from the right — and θ = NEUTRAL everywhere else, including right after leaving
// a bump. This validates the primitive finger-tip model (§9 item 8) over random soft and hard moves.
TEST_CASE("Bumps-1D: the finger's deflection levels follow the intended physics", "[mujoco][bumps-1d]") {
  Bumps1D env;
  Rng rng(2);
  int on_left = 0, on_right = 0, off = 0;
  for (int ep = 0; ep < 80; ++ep) {
    env.reset(rng);
    for (int t = 0; t < 25; ++t) {
      const auto before = env.state();
      const int a = rng.below(5) == 0 ? Bumps1D::LeftHard + 2 * int(rng.below(2)) : 2 * int(rng.below(2));
      const auto st = env.step(a);
      const auto s = env.state();
      if (st.done()) break;
      if (s.x_g == before.x_g) continue;
      const bool on_bump = s.x_g == s.x_b1 || s.x_g == s.x_b2;
      const bool soft = a == Bumps1D::LeftSoft || a == Bumps1D::RightSoft || t == 0;
      if (on_bump && soft) {
        INFO("onto a bump, soft, from the " << (s.x_g > before.x_g ? "left" : "right") << ", a = " << env.deflection());
        CHECK(s.theta == (s.x_g > before.x_g ? Bumps1D::Left : Bumps1D::Right));
        ++(s.x_g > before.x_g ? on_left : on_right);
      } else if (!on_bump) {
        INFO("off the bumps, a = " << env.deflection());
        CHECK(s.theta == Bumps1D::Neutral);
        ++off;
      }
    }
  }
  CHECK(on_left > 30);
  CHECK(on_right > 30);
  CHECK(off > 300);
}

// §1.7: the expert fails exactly when it starts between the bumps short of x_b2 − 1 (the blind-push exception);
// from x_b2 − 1 its first hard move is made soft, it steps back and pushes later, which pays. The prediction is
// the exact probability of the other starts under the reset distribution of §1.3.
TEST_CASE("Bumps-1D: the state expert's success rate over 600 episodes is the spec's", "[mujoco][bumps-1d]") {
  double predicted = 0;
  for (int b1 = 2; b1 <= 10; ++b1) {
    std::vector<int> b2s;
    for (int b2 = 4; b2 <= 12; ++b2)
      if (b2 - b1 >= 2 && b2 - b1 <= 7) b2s.push_back(b2);
    for (int b2 : b2s) {
      const double p_layout = 1.0 / 9 / double(b2s.size());
      predicted += p_layout * (1.0 / 3 + 1.0 / 3 + 1.0 / 3 * (1.0 / (b2 - b1 - 1)));
    }
  }
  const int n = 600;
  const double rate = expert_success_rate<Bumps1D, mujoco::Bumps1DExpert>(n, 3);
  const double sd = std::sqrt(predicted * (1 - predicted) / n);
  INFO("predicted " << predicted << ", measured " << rate);
  CHECK(predicted == Approx(0.8508).margin(1e-3));  // the same sum evaluated by hand (Python): 0.850813
  CHECK(std::abs(rate - predicted) < 3.5 * sd);
}

TEST_CASE("Bumps-1D: same seed, same trajectory; bad input is rejected", "[mujoco][bumps-1d]") {
  Bumps1D a, b;
  const auto first = trajectory(a, 5);
  trajectory(b, 6);
  CHECK(trajectory(b, 5) == first);  // bit-identical, whatever b ran before
  CHECK(trajectory(a, 7) != first);

  Bumps1D env;
  CHECK_THROWS_WITH(env.step(0), Catch::Contains("before reset"));
  env.reset_layout(3, 5, 9);
  CHECK_THROWS_WITH(env.step(4), Catch::Contains("action = 4"));
  CHECK_THROWS_WITH(env.step(-1), Catch::Contains("action = -1"));
  CHECK_THROWS_WITH(env.reset_layout(5, 5, 9), Catch::Contains("x_g = 5"));
  CHECK_THROWS_WITH(env.reset_layout(3, 5, 6), Catch::Contains("x_b2 = 6"));
  CHECK_THROWS_WITH(env.reset_layout(15, 5, 9), Catch::Contains("x_g = 15"));
}

// ---------------------------------------------------------------------------------------------------------------
// Bumps-2D (docs/domains.md §2)

TEST_CASE("Bumps-2D: reset distribution and observation layout", "[mujoco][bumps-2d]") {
  Bumps2D env;
  Rng rng(11);
  int diagonal = 0;
  std::map<int, int> bump1_cells;
  for (int i = 0; i < 2000; ++i) {
    const auto o = env.reset(rng);
    const auto s = env.state();
    const int d2 = (s.x_b1 - s.x_b2) * (s.x_b1 - s.x_b2) + (s.y_b1 - s.y_b2) * (s.y_b1 - s.y_b2);
    REQUIRE(d2 > 1);
    diagonal += d2 == 2;
    REQUIRE(!(s.x_g == s.x_b1 && s.y_g == s.y_b1));
    REQUIRE(!(s.x_g == s.x_b2 && s.y_g == s.y_b2));
    REQUIRE(o == Bumps2D::Observation{s.x_g / 3.0f, s.y_g / 3.0f, 0.5f, -0.25f});
    REQUIRE_FALSE(s.touched1);
    REQUIRE_FALSE(s.touched2);
    ++bump1_cells[s.x_b1 * 4 + s.y_b1];
  }
  CHECK(diagonal > 100);             // diagonal neighbours are allowed
  CHECK(bump1_cells.size() == 16);  // randomised every episode [D11]
  Bumps2D fixed(Bumps2D::Options{false, 1});
  fixed.reset(rng);
  const auto s = fixed.state();
  CHECK(std::array{s.x_g, s.y_g, s.x_b1, s.y_b1, s.x_b2, s.y_b2} == std::array{0, 0, 3, 2, 1, 1});
}

TEST_CASE("Bumps-2D: deflection levels tell the large bump from the small one", "[mujoco][bumps-2d]") {
  Bumps2D env;
  Rng rng(12);
  int large = 0, small = 0, off = 0;
  for (int ep = 0; ep < 150; ++ep) {
    env.reset(rng);
    for (int t = 0; t < 30; ++t) {
      const auto before = env.state();
      const int a = static_cast<int>(rng.below(4));
      const auto st = env.step(a);
      const auto s = env.state();
      if (st.done()) break;
      if (s.x_g == before.x_g && s.y_g == before.y_g) continue;
      const bool positive = a == Bumps2D::Right || a == Bumps2D::Forward;
      INFO("action " << a << ", a = " << env.deflection());
      if (s.x_g == s.x_b1 && s.y_g == s.y_b1) {
        CHECK(s.theta == (positive ? 0 : 4));  // large deflection, trailing the motion
        ++large;
      } else if (s.x_g == s.x_b2 && s.y_g == s.y_b2) {
        CHECK(s.theta == (positive ? 1 : 3));  // medium deflection
        ++small;
      } else {
        CHECK(s.theta == 2);
        ++off;
      }
    }
  }
  CHECK(large > 50);
  CHECK(small > 50);
  CHECK(off > 500);
}

TEST_CASE("Bumps-2D: touching both bumps, then staying on the large one, pays 1", "[mujoco][bumps-2d]") {
  Bumps2D env;
  env.reset_layout(0, 1, 3, 1, 1, 1);
  auto st = env.step(Bumps2D::Stay);  // on no bump: nothing, and (by default) no end
  CHECK_FALSE(st.done());
  CHECK(st.observation == Bumps2D::Observation{0.0f, 1 / 3.0f, 0.5f, 1.0f});
  env.step(Bumps2D::Right);  // onto the small bump
  CHECK(env.state().touched2);
  CHECK(env.state().theta == 1);
  env.step(Bumps2D::Right);
  st = env.step(Bumps2D::Right);  // onto the large bump
  CHECK(env.state().touched1);
  CHECK(env.state().theta == 0);
  CHECK(st.reward == 0.0);
  st = env.step(Bumps2D::Stay);
  CHECK(st.reward == 1.0);
  CHECK(st.terminated);
  CHECK(st.success);
  CHECK(st.observation[3] == 1.0f);  // a / 4 with a = 4

  SECTION("staying on the large bump without having touched the small one pays nothing") {
    env.reset_layout(0, 0, 3, 2, 1, 1);  // the reference's fixed layout: the expert's path misses bump 2
    mujoco::Bumps2DExpert expert;
    Step<Bumps2D::Observation> s;
    int steps = 0;
    do {
      s = env.step(expert(env.state()));
      ++steps;
    } while (!s.done());
    CHECK(steps == 100);
    CHECK(s.truncated);
    CHECK_FALSE(s.success);
    CHECK(env.state().x_g == 3);
    CHECK(env.state().y_g == 2);
    CHECK_FALSE(env.state().touched2);
  }
  SECTION("with any_stay_terminates, an unsuccessful Stay ends the episode with 0") {
    Bumps2D strict(Bumps2D::Options{true, -1});
    strict.reset_layout(0, 1, 3, 1, 1, 1);
    const auto s = strict.step(Bumps2D::Stay);
    CHECK(s.terminated);
    CHECK(s.reward == 0.0);
  }
  SECTION("moves off the grid are no-ops") {
    env.reset_layout(0, 0, 3, 2, 1, 1);
    env.step(Bumps2D::Left);
    env.step(Bumps2D::Backward);
    CHECK(env.state().x_g == 0);
    CHECK(env.state().y_g == 0);
    CHECK(env.last_move_steps() == 0);
  }
}

// §2.7: the expert succeeds exactly when its path (x first, then y) crosses the small bump. The prediction
// enumerates the reset distribution of §2.3.
TEST_CASE("Bumps-2D: the state expert's success rate over 600 episodes is the spec's", "[mujoco][bumps-2d]") {
  double predicted = 0;
  for (int b1 = 0; b1 < 16; ++b1) {
    const int x1 = b1 / 4, y1 = b1 % 4;
    std::vector<int> b2s;
    for (int b2 = 0; b2 < 16; ++b2)
      if ((b2 / 4 - x1) * (b2 / 4 - x1) + (b2 % 4 - y1) * (b2 % 4 - y1) > 1) b2s.push_back(b2);
    for (int b2 : b2s) {
      const int x2 = b2 / 4, y2 = b2 % 4;
      int crossing = 0, starts = 0;
      for (int g = 0; g < 16; ++g) {
        if (g == b1 || g == b2) continue;
        ++starts;
        int x = g / 4, y = g % 4;
        bool crossed = false;
        while (x != x1 || y != y1) {
          if (x != x1) x += x1 > x ? 1 : -1;
          else y += y1 > y ? 1 : -1;
          crossed = crossed || (x == x2 && y == y2);
        }
        crossing += crossed;
      }
      predicted += 1.0 / 16 / double(b2s.size()) * crossing / double(starts);
    }
  }
  const int n = 600;
  const double rate = expert_success_rate<Bumps2D, mujoco::Bumps2DExpert>(n, 13);
  const double sd = std::sqrt(predicted * (1 - predicted) / n);
  INFO("predicted " << predicted << ", measured " << rate);
  CHECK(predicted > 0.05);
  CHECK(predicted < 0.3);
  CHECK(std::abs(rate - predicted) < 3.5 * sd);
}

TEST_CASE("Bumps-2D: same seed, same trajectory; bad input is rejected", "[mujoco][bumps-2d]") {
  Bumps2D a, b;
  const auto first = trajectory(a, 5);
  trajectory(b, 6);
  CHECK(trajectory(b, 5) == first);
  CHECK(trajectory(a, 7) != first);

  Bumps2D env;
  CHECK_THROWS_WITH(env.step(0), Catch::Contains("before reset"));
  env.reset_layout(0, 1, 3, 1, 1, 1);
  CHECK_THROWS_WITH(env.step(5), Catch::Contains("action = 5"));
  CHECK_THROWS_WITH(env.reset_layout(0, 0, 1, 1, 1, 2), Catch::Contains("distance squared = 1"));
  CHECK_THROWS_WITH(env.reset_layout(1, 1, 1, 1, 3, 3), Catch::Contains("must not be on a bump"));
  CHECK_THROWS_WITH(env.reset_layout(4, 0, 1, 1, 3, 3), Catch::Contains("x_g = 4"));
  CHECK_THROWS_WITH(Bumps2D(Bumps2D::Options{false, 2}), Catch::Contains("fixed_layout = 2"));
}

// ---------------------------------------------------------------------------------------------------------------
// Bumps-2D with a penalty (docs/domains.md §2.9)

TEST_CASE("Bumps-2D-penalty: the touched flags are observed, an early Stay on the large bump costs 100", "[mujoco][bumps-2d-penalty]") {
  Bumps2DPenalty env;
  auto o = env.reset_layout(0, 1, 3, 1, 1, 1);
  CHECK(o == Bumps2DPenalty::Observation{0.0f, 1 / 3.0f, 0.5f, 0.0f, 0.0f});
  auto st = env.step(Bumps2D::Stay);  // the first Stay, on no bump: nothing, no end
  CHECK(st.reward == 0.0);
  CHECK_FALSE(st.done());
  CHECK(env.stays() == 1);
  st = env.step(Bumps2D::Right);  // onto the small bump: its flag is in the observation
  CHECK(st.observation == Bumps2DPenalty::Observation{1 / 3.0f, 1 / 3.0f, 0.25f, 0.0f, 1.0f});
  env.step(Bumps2D::Right);
  st = env.step(Bumps2D::Right);  // onto the large bump
  CHECK(st.observation[3] == 1.0f);
  CHECK(st.observation[2] == 0.0f);  // θ = 0: the large deflection
  st = env.step(Bumps2D::Stay);      // both touched: the task's reward, and the end
  CHECK(st.reward == 1.0);
  CHECK(st.success);
  CHECK(st.terminated);

  SECTION("two Stays end the episode, wherever they are") {
    env.reset_layout(0, 1, 3, 1, 1, 1);
    CHECK_FALSE(env.step(Bumps2D::Stay).done());
    env.step(Bumps2D::Right);
    st = env.step(Bumps2D::Stay);
    CHECK(st.terminated);
    CHECK(st.reward == 0.0);
    CHECK_FALSE(st.success);
  }
  SECTION("the expert on the reference's fixed layout misses the small bump and pays 100 twice") {
    env.reset_layout(0, 0, 3, 2, 1, 1);
    mujoco::Bumps2DExpert expert;
    double ret = 0;
    int steps = 0;
    do {
      st = env.step(expert(env.state()));
      ret += st.reward;
      ++steps;
    } while (!st.done());
    CHECK(steps == 7);  // 3 right, 2 forward, 2 stays
    CHECK(ret == 2 * Bumps2DPenalty::penalty);
    CHECK(st.terminated);
    CHECK_FALSE(st.success);
  }
  SECTION("without Stays, the 100-step limit truncates") {
    env.reset_layout(0, 1, 3, 1, 1, 1);
    int steps = 0;
    do {
      st = env.step(steps % 2 ? Bumps2D::Left : Bumps2D::Right);
      ++steps;
    } while (!st.done());
    CHECK(steps == 100);
    CHECK(st.truncated);
  }
}

// The expert goes to the large bump and stays: it succeeds (return 1) when its path crossed the small bump and
// otherwise stays there twice (return −200), the same episodes in which it fails on Bumps-2D.
TEST_CASE("Bumps-2D-penalty: the expert's episodes return 1 or -200, as often as it succeeds on Bumps-2D", "[mujoco][bumps-2d-penalty]") {
  Bumps2DPenalty env;
  mujoco::Bumps2DExpert expert;
  Rng rng(13);
  int success = 0, n = 300;
  for (int ep = 0; ep < n; ++ep) {
    env.reset(rng);
    double ret = 0;
    Step<Bumps2DPenalty::Observation> st;
    do {
      st = env.step(expert(env.state()));
      ret += st.reward;
    } while (!st.done());
    INFO("episode " << ep);
    CHECK((ret == 1.0) == st.success);
    if (!st.success) CHECK(ret == 2 * Bumps2DPenalty::penalty);
    success += st.success;
  }
  // the same draws on Bumps-2D: the same layouts, the same successes
  CHECK(success / double(n) == expert_success_rate<Bumps2D, mujoco::Bumps2DExpert>(n, 13));
  CHECK(success > 0);
  CHECK(success < n / 2);
}

TEST_CASE("MuJoCo layer: compile errors, missing names and divergence become clear exceptions", "[mujoco]") {
  CHECK_THROWS_AS(mujoco::compile_model("<mujoco><worldbody><body><geom type=\"nonsense\"/></body></worldbody></mujoco>",
                                        "broken"),
                  IoError);
  CHECK_THROWS_WITH(mujoco::compile_model("<mujoco><worldbody>", "truncated"),
                    Catch::Contains("model truncated does not compile"));
  const mjModel* m = mujoco::bumps_1d_model().get();
  CHECK_THROWS_WITH(mujoco::id_of(m, mjOBJ_JOINT, "slide:nowhere"), Catch::Contains("'slide:nowhere'"));
  CHECK(mujoco::qpos_of(m, "slide:gripah-base-x") >= 0);
  // A NaN in the state is reported as divergence, naming the domain. (MuJoCo's own warning would go to stdout and
  // MUJOCO_LOG.TXT in the working directory; the test captures it instead, through MuJoCo's global hook.)
  static std::string warning;
  mju_user_warning = [](const char* msg) { warning = msg; };
  auto d = mujoco::make_data(m);
  d->qvel[0] = std::nan("");
  mj_step(m, d.get());
  mju_user_warning = nullptr;
  CHECK_THAT(warning, Catch::Contains("QVEL"));
  CHECK_THROWS_WITH(mujoco::check_stable(d.get(), "Bumps-1D"), Catch::Contains("Bumps-1D: the MuJoCo simulation diverged"));
  // The model is shared: two environments, one mjModel.
  Bumps1D a, b;
  CHECK(a.model() == b.model());
  CHECK(a.data() != b.data());
}

TEST_CASE("check_env passes Bumps-1D, Bumps-2D and Bumps-2D-penalty with their experts", "[mujoco][check_env]") {
  Rng rng(7);
  Bumps1D one;
  mujoco::Bumps1DExpert one_expert;
  auto r = check_env(one, one_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
  Bumps2D two;
  mujoco::Bumps2DExpert two_expert;
  r = check_env(two, two_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
  Bumps2DPenalty penalised;
  r = check_env(penalised, two_expert, rng);
  INFO(r.text());
  CHECK(r.ok());
}
