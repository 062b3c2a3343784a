// Micro-tasks for the methods besides COSIL and SAC: TD3, DAgger and the Markovian memory; and the off-policy
// methods' collection from several environments. Fixed seeds, bounded retries, the direction of learning; each runs
// in seconds.
#include <catch2/catch.hpp>

#include <filesystem>

#include "core/toy_envs.hpp"
#include "cosil/core/io.hpp"
#include "learner/micro.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {
using test::small_config;
/// Only the final evaluation, over 200 episodes.
TrainConfig micro_train(int iterations, std::uint64_t seed) { return test::micro_train(iterations, seed, 1000000, 200); }

/// The best final success over at most `tries` seeds (bounded retries), stopping at the first ≥ `enough`.
template <class F>
double best_of(int tries, double enough, F&& run) {
  double best = 0;
  for (std::uint64_t seed = 0; seed < static_cast<std::uint64_t>(tries) && best < enough; ++seed) best = std::max(best, run(seed));
  return best;
}
}  // namespace

static_assert(Agent<Td3<Box<1>, memory::Lstm<8>>>);
static_assert(Agent<Dagger<CrossEntropy, Discrete<3>, memory::Gru<8>>>);
static_assert(Agent<Learner<Entropy, Box<2>, memory::None>>);
static_assert(!PrivilegedEnv<test::PlainCueEnv>);  // the trainer below never asks it for a state

TEST_CASE("TD3 reaches a visible goal (continuous, fully observable)", "[learner][micro][td3]") {
  using A = Td3<Box<1>, memory::Lstm<16>>;
  const double success = best_of(3, 0.95, [](std::uint64_t seed) {
    A agent = A::for_observations<test::VisibleGoalEnv::ObservationSpace>(small_config(), seed);
    test::VisibleGoalEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, micro_train(150, seed));  // no expert: a plain training loop
    const double s = trainer.run().final_eval.success_rate;
    INFO("seed " << seed << " success " << s);
    return s;
  });
  CHECK(success >= 0.95);
}

TEST_CASE("an untrained TD3 policy does not reach the goal (the TD3 test can fail)", "[learner][micro][td3]") {
  using A = Td3<Box<1>, memory::Lstm<16>>;
  A agent = A::for_observations<test::VisibleGoalEnv::ObservationSpace>(small_config(), 0);
  test::VisibleGoalEnv env;
  Rng rng(5);
  CHECK(evaluate(agent, env, 200, rng).success_rate < 0.7);
}

TEST_CASE("SAC-D trains on a plain Env without state() or an expert", "[learner][micro]") {
  using A = Learner<Entropy, Discrete<2>, memory::Gru<16>>;
  const double success = best_of(3, 0.95, [](std::uint64_t seed) {
    auto cfg = small_config();
    cfg.target_entropy = 0.1;
    A agent = A::for_observations<test::PlainCueEnv::ObservationSpace>(cfg, seed);
    test::PlainCueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, micro_train(400, seed));
    return trainer.run().final_eval.success_rate;
  });
  CHECK(success >= 0.95);
}

TEST_CASE("DAgger reaches the expert's success where the history holds what the expert acts on", "[learner][micro][dagger]") {
  using A = Dagger<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  const double success = best_of(3, 0.99, [](std::uint64_t seed) {
    A agent = A::for_observations<test::CueEnv::ObservationSpace>(small_config(), seed);
    test::CueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, micro_train(150, seed));
    return trainer.run().final_eval.success_rate;
  });
  CHECK(success >= 0.99);  // the expert's success is 1
}

TEST_CASE("DAgger imitates but does not gather information the expert never needed", "[learner][micro][dagger]") {
  // LookEnv: the expert commits at once (it knows the goal); the history never shows the goal unless the agent
  // looks, which the expert never does. DAgger learns the expert's imitable behaviour — commit at once — and so
  // stays at a guess, while COSIL's reward term teaches it to look.
  using Bc = Dagger<CrossEntropy, Discrete<3>, memory::Lstm<16>>;
  Bc bc = Bc::for_observations<test::LookEnv::ObservationSpace>(small_config(), 0);
  test::LookEnv env, eval_env;
  Trainer trainer(bc, env, eval_env, &test::look_expert, micro_train(200, 0));
  const auto result = trainer.run();
  INFO("DAgger success " << result.final_eval.success_rate << ", length " << result.final_eval.mean_length);
  CHECK(result.final_eval.mean_length == Approx(1.0));  // commits at once, like the expert
  CHECK(result.final_eval.success_rate > 0.3);
  CHECK(result.final_eval.success_rate < 0.7);

  using Cosil = Learner<CrossEntropy, Discrete<3>, memory::Lstm<16>>;
  const double cosil = best_of(3, 0.95, [](std::uint64_t seed) {
    auto cfg = small_config();
    cfg.target_divergence = 2.0;  // looking first costs ≈ 3 nats at t = 0 and 0 after: ⟨D⟩ ≈ 1.5 < D̄
    Cosil agent = Cosil::for_observations<test::LookEnv::ObservationSpace>(cfg, seed);
    test::LookEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::look_expert, micro_train(400, seed));
    return trainer.run().final_eval.success_rate;
  });
  CHECK(cosil >= 0.95);
}

TEST_CASE("Markovian SAC solves the fully observable cue task and fails the hidden one", "[learner][micro][markov]") {
  using Markov = Learner<Entropy, Discrete<2>, memory::None>;
  auto cfg = small_config();
  cfg.target_entropy = 0.1;
  const double visible = best_of(3, 0.95, [&](std::uint64_t seed) {
    Markov agent = Markov::for_observations<test::FullCueEnv::ObservationSpace>(cfg, seed);
    test::FullCueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, micro_train(400, seed));
    return trainer.run().final_eval.success_rate;
  });
  CHECK(visible >= 0.95);
  Markov agent = Markov::for_observations<test::CueEnv::ObservationSpace>(cfg, 0);
  test::CueEnv env, eval_env;
  Trainer trainer(agent, env, eval_env, micro_train(400, 0));
  const double hidden = trainer.run().final_eval.success_rate;
  INFO("Markovian SAC on the hidden cue: " << hidden);
  CHECK(hidden < 0.7);  // at t = 1 it sees no cue: a guess (the recurrent SAC-D test above solves it)
}

TEST_CASE("off-policy methods collect from several environments: the same learning, deterministic, the budget kept",
          "[learner][micro][envs]") {
  // envs = N: an iteration plays one episode per environment (one batched forward per step), then ρ × its steps
  // updates. Learning as with one environment: COSIL on the cue task (sampled actions), TD3 on the visible goal
  // (the deterministic action plus each environment's own noise).
  using Cosil = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
  const auto cosil_run = [](int envs, std::uint64_t seed, const std::filesystem::path& out) {
    auto cfg = small_config();
    cfg.target_divergence = 0.1;
    Cosil agent = Cosil::for_observations<test::CueEnv::ObservationSpace>(cfg, seed);
    test::CueEnv env, eval_env;
    TrainConfig t = test::micro_train(300, seed, 50, 100);
    t.envs = envs;
    t.out = out;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
    return trainer.run();
  };
  const double cosil = best_of(3, 0.95, [&](std::uint64_t seed) { return cosil_run(4, seed, "").final_eval.success_rate; });
  CHECK(cosil >= 0.95);

  using Td3A = Td3<Box<1>, memory::Lstm<16>>;
  const auto td3_run = [](int envs, std::uint64_t seed) {
    Td3A agent = Td3A::for_observations<test::VisibleGoalEnv::ObservationSpace>(small_config(), seed);
    test::VisibleGoalEnv env, eval_env;
    TrainConfig t = micro_train(150, seed);
    t.envs = envs;
    Trainer trainer(agent, env, eval_env, t);
    const long total = trainer.total_env_steps();
    const TrainResult r = trainer.run();
    // the last iteration starts no more episodes than the budget can take: it passes it by less than one episode
    CHECK(r.env_steps >= total);
    CHECK(r.env_steps < total + env.episode_limit());
    return r;
  };
  const double td3 = best_of(3, 0.95, [&](std::uint64_t seed) { return td3_run(3, seed).final_eval.success_rate; });
  CHECK(td3 >= 0.95);
  (void)td3_run(5, 7);  // the budget check again: other episode lengths, another count

  // deterministic for a fixed count: the same files twice; fewer, larger bursts of updates than one environment,
  // the same number of updates per collected step
  const auto dir = std::filesystem::temp_directory_path() / "cosil_test_off_policy_envs";
  std::filesystem::remove_all(dir);
  const TrainResult a = cosil_run(4, 1, dir / "a"), b = cosil_run(4, 1, dir / "b"), one = cosil_run(1, 1, "");
  CHECK(io::read_all(dir / "a" / "policy.cosil") == io::read_all(dir / "b" / "policy.cosil"));
  CHECK(a.final_eval.mean_return == b.final_eval.mean_return);
  CHECK(a.env_steps == one.env_steps);  // every CueEnv episode is 2 steps: both end on the budget exactly
  CHECK(a.updates == one.updates);
  // 7 environments do not divide the 600 steps after the warm-up (14 per iteration): the last iteration plays only
  // the 6 episodes the budget still takes, and the run ends on the budget exactly, as with one environment
  CHECK(cosil_run(7, 1, "").env_steps == one.env_steps);
  // an evaluation each time the steps pass a multiple of eval_interval episode limits (CueEnv: at 50, 100, … 300
  // episodes, and the last at the end), and with several environments also one after the warm-up
  CHECK(one.evaluations.size() == 7);
  CHECK(a.evaluations.size() == one.evaluations.size() + 1);
  std::filesystem::remove_all(dir);
}

TEST_CASE("the rollout policies act for several environments as for one: sampled, and TD3's noise per environment",
          "[learner][envs]") {
  // batch(…) with environment i's own stream gives the action the one-environment call gives with a copy of that
  // stream (up to the rounding of a K-wide product), and advances each acting state the same way
  using Obs = cosil::ObservationSpace<float, 2>;
  const auto check = [](auto& agent, const auto& policy) {
    constexpr int K = 4;
    using State = decltype(agent.initial_state());
    std::vector<State> alone(K), together(K);
    std::vector<Rng> alone_rng, together_rng;
    for (int i = 0; i < K; ++i) {
      alone[i] = together[i] = agent.initial_state();
      alone_rng.emplace_back(100 + i);
      together_rng.emplace_back(100 + i);
    }
    std::vector<State*> states;
    std::vector<Rng*> rngs;
    for (int i = 0; i < K; ++i) {
      states.push_back(&together[i]);
      rngs.push_back(&together_rng[i]);
    }
    Rng draw(3);
    std::vector<Obs::Observation> obs(K);
    std::vector<const Obs::Observation*> pointers;
    for (auto& o : obs) pointers.push_back(&o);
    std::vector<Box<1>::Action> actions;
    int differ = 0;
    for (int t = 0; t < 12; ++t) {
      const Obs::Observation same = {static_cast<float>(draw.uniform(-1, 1)), static_cast<float>(draw.uniform(-1, 1))};
      for (auto& o : obs) o = same;  // one observation for all: their actions differ by their streams alone
      policy.batch(agent, states, pointers, rngs, actions);
      REQUIRE(actions.size() == static_cast<std::size_t>(K));
      for (int i = 0; i < K; ++i) {
        const auto a = policy(agent, alone[i], obs[i], alone_rng[i]);
        CHECK(actions[i][0] == Approx(a[0]).margin(1e-5));
        CHECK((together[i].memory.h - alone[i].memory.h).cwiseAbs().maxCoeff() <= 1e-5f);
        CHECK((together[i].previous_action - alone[i].previous_action).cwiseAbs().maxCoeff() <= 1e-5f);
        if (i > 0 && std::abs(actions[i][0] - actions[0][0]) > 1e-3) ++differ;
      }
    }
    CHECK(differ > 0);  // each environment's own stream
  };
  auto sac = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(small_config(), 4);
  check(sac, rollout::StochasticPolicy{});
  auto td3 = Td3<Box<1>, memory::Lstm<16>>::for_observations<Obs>(small_config(), 5);
  check(td3, rollout::GaussianNoise{0.3});
}
