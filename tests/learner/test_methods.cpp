// Micro-tasks for the methods besides COSIL and SAC: TD3, DAgger and the Markovian memory. Fixed seeds, bounded
// retries, the direction of learning; each runs in seconds.
#include <catch2/catch.hpp>

#include "core/toy_envs.hpp"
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
