// Batched evaluation (cosil::play_evaluation_episodes, TrainConfig::eval_envs, cosil::Policy::act_batch): the K
// evaluation episodes played side by side with one batched forward per step are the episodes played one after
// another — episode by episode, for every kind of head and memory — and the one-environment path is the plain loop
// of act() and step(), bit for bit. Sampled evaluation (Acting::sampled, Policy::sample) likewise, and its samples
// follow the policy's distribution.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "cosil/core/spaces.hpp"
#include "cosil/envs/car_flag.hpp"
#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {

/// Episodes that differ from one another in length, success and return whatever the policy does, with a return
/// that depends on every action: reset draws a length L in 1 … 8 and a weight w in [0.5, 1.5); each step pays
/// w·(1 + a) (continuous a; discrete: w·a/2); the episode ends after L steps, a success when L is even. The
/// observation shows w and the time.
template <class Space>
struct VariedEpisodes {
  using ActionSpace = Space;
  using ObservationSpace = cosil::ObservationSpace<float, 2>;
  using State = float;
  ObservationSpace::Observation reset(Rng& rng) {
    length_ = 1 + static_cast<int>(rng.below(8));
    w_ = static_cast<float>(rng.uniform(0.5, 1.5));
    t_ = 0;
    return {w_, 0.0f};
  }
  Step<ObservationSpace::Observation> step(const typename Space::Action& a) {
    ++t_;
    double pay = 0;
    if constexpr (Space::is_discrete) pay = w_ * 0.5 * static_cast<double>(a);
    else pay = w_ * (1.0 + static_cast<double>(Space::clip(a)[0]));
    const bool end = t_ >= length_;
    return {{w_, static_cast<float>(t_) / 8.0f}, pay, end, false, end && length_ % 2 == 0};
  }
  int episode_limit() const { return 8; }
  State state() const { return w_; }

 private:
  int length_ = 1, t_ = 0;
  float w_ = 1.0f;
};

/// K episodes written out as the loop every user would write: reset, act, step until done or the limit.
template <class AgentT, class E>
std::vector<EpisodeOutcome> plain_loop(AgentT& agent, E& env, int episodes, Rng& rng) {
  std::vector<EpisodeOutcome> out;
  for (int i = 0; i < episodes; ++i) {
    auto state = agent.initial_state();
    auto obs = env.reset(rng);
    EpisodeOutcome o;
    Step<observation_t<E>> st{};
    do {
      st = env.step(agent.act(state, obs, true, rng));
      o.episode_return += st.reward;
      obs = st.observation;
      ++o.length;
    } while (!st.done() && o.length < env.episode_limit());
    o.success = st.success;
    out.push_back(o);
  }
  return out;
}

template <class AgentT, class E>
std::vector<EpisodeOutcome> side_by_side(AgentT& agent, int envs, int episodes, Rng& rng) {
  std::deque<E> pool(static_cast<std::size_t>(envs));
  std::vector<E*> pointers;
  for (E& e : pool) pointers.push_back(&e);
  return play_evaluation_episodes(agent, std::span<E* const>(pointers), episodes, rng);
}

/// The same episodes (lengths and successes equal, returns equal up to the batched products' rounding) and the same
/// random draws consumed, with 1, 3 and 7 environments for 20 episodes (slots that start several episodes each, and
/// a last round with fewer playing); and with one environment the plain loop bit for bit.
template <class AgentT, class E>
void check_same_episodes(AgentT& agent, double return_tolerance, bool varied) {
  constexpr int K = 20;
  Rng plain_rng(77), one_rng(77);
  E env;
  const auto expected = plain_loop(agent, env, K, plain_rng);
  const auto one = side_by_side<AgentT, E>(agent, 1, K, one_rng);
  REQUIRE(one.size() == expected.size());
  for (int i = 0; i < K; ++i) {
    CHECK(one[i].episode_return == expected[i].episode_return);
    CHECK(one[i].length == expected[i].length);
    CHECK(one[i].success == expected[i].success);
  }
  CHECK(one_rng.uniform() == Rng(plain_rng).uniform());
  int distinct_lengths = 0;
  for (int i = 1; i < K; ++i) distinct_lengths += expected[i].length != expected[0].length;
  for (const int n : {3, 7, K, 32}) {
    INFO("environments side by side: " << n);
    Rng rng(77);
    const auto got = side_by_side<AgentT, E>(agent, n, K, rng);
    REQUIRE(got.size() == expected.size());
    for (int i = 0; i < K; ++i) {
      INFO("episode " << i);
      CHECK(got[i].length == expected[i].length);
      CHECK(got[i].success == expected[i].success);
      CHECK(std::abs(got[i].episode_return - expected[i].episode_return) <= return_tolerance * (1 + std::abs(expected[i].episode_return)));
    }
    CHECK(rng.uniform() == Rng(plain_rng).uniform());  // the resets drew what they draw one after another
  }
  if (varied) CHECK(distinct_lengths > 0);  // so that a slot replaying another episode, or acting for another, is seen  // the episodes differ, so that a slot replaying the wrong one would be seen
}

LearnerConfig small() {
  LearnerConfig cfg;
  cfg.mlp_hidden = 24;
  cfg.observation_embedding = 12;
  cfg.action_embedding = 5;
  return cfg;
}

/// The deployable Policy of `agent`, through the file save_policy writes (`name` keeps the tests' files apart).
template <class Space, class Memory, class Obs, class AgentT>
Policy<Space, Memory> saved_policy(const AgentT& agent, const char* name) {
  const auto path = std::filesystem::temp_directory_path() / (std::string("cosil_test_evaluation_") + name + ".cosil");
  agent.save_policy(path);
  auto policy = Policy<Space, Memory>::template load<Obs>(path);
  std::filesystem::remove(path);
  return policy;
}

}  // namespace

TEST_CASE("evaluation side by side plays the episodes of one after another, for every head and memory", "[learner][evaluation]") {
  using Continuous = VariedEpisodes<Box<1>>;
  using Categorical = VariedEpisodes<Discrete<3>>;
  SECTION("COSIL, squashed Gaussian, LSTM") {
    auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_env<Continuous>(small(), 1);
    check_same_episodes<decltype(agent), Continuous>(agent, 1e-5, true);
  }
  SECTION("SAC-D, categorical, GRU") {
    auto agent = Learner<Entropy, Discrete<3>, memory::Gru<16>>::for_env<Categorical>(small(), 2);
    check_same_episodes<decltype(agent), Categorical>(agent, 1e-5, true);
  }
  SECTION("TD3, deterministic tanh, LSTM") {
    auto agent = Td3<Box<1>, memory::Lstm<16>>::for_env<Continuous>(small(), 3);
    check_same_episodes<decltype(agent), Continuous>(agent, 1e-5, true);
  }
  SECTION("DAgger, Markovian SAC and PPO") {
    auto bc = Dagger<SquaredDistance, Box<1>, memory::Lstm<16>>::for_env<Continuous>(small(), 4);
    check_same_episodes<decltype(bc), Continuous>(bc, 1e-5, true);
    auto markov = Learner<Entropy, Box<1>, memory::None>::for_env<Continuous>(small(), 5);
    check_same_episodes<decltype(markov), Continuous>(markov, 1e-5, true);
    auto ppo = Ppo<Discrete<3>, memory::Gru<16>>::for_env<Categorical>(small(), 6);
    check_same_episodes<decltype(ppo), Categorical>(ppo, 1e-5, true);
  }
  SECTION("the paper's domains: Minigrid-Memory (SAC-D), Minigrid-Crossing (DAgger) and Car-Flag (COSIL)") {  // their own observation types and copies
    auto sacd = Learner<Entropy, Discrete<3>, memory::Lstm<16>>::for_env<envs::MinigridMemory>(small(), 7);
    check_same_episodes<decltype(sacd), envs::MinigridMemory>(sacd, 1e-5, false);
    auto bc = Dagger<CrossEntropy, Discrete<3>, memory::Lstm<16>>::for_env<envs::MinigridCrossing>(small(), 9);
    check_same_episodes<decltype(bc), envs::MinigridCrossing>(bc, 1e-5, false);
    auto cosil = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_env<envs::CarFlag>(small(), 8);
    check_same_episodes<decltype(cosil), envs::CarFlag>(cosil, 1e-4, false);
  }
}

TEST_CASE("Policy::act_batch gives each episode the action act gives it", "[learner][evaluation][policy]") {
  using Obs = cosil::ObservationSpace<float, 2>;
  auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(small(), 7);
  auto policy = saved_policy<Box<1>, memory::Lstm<16>, Obs>(agent, "policy");
  constexpr int K = 5;
  std::vector<decltype(policy.initial_state())> alone(K), together(K);
  for (int i = 0; i < K; ++i) alone[i] = together[i] = policy.initial_state();
  std::vector<decltype(policy.initial_state())*> states;
  for (auto& s : together) states.push_back(&s);
  Rng rng(9);
  std::vector<Obs::Observation> obs(K);
  std::vector<const Obs::Observation*> pointers;
  for (auto& o : obs) pointers.push_back(&o);
  std::vector<Box<1>::Action> actions;
  for (int t = 0; t < 15; ++t) {
    for (auto& o : obs) o = {static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1))};
    policy.act_batch(states, pointers, actions);
    REQUIRE(actions.size() == static_cast<std::size_t>(K));
    for (int i = 0; i < K; ++i) {
      const auto a = policy.act(alone[i], obs[i]);
      CHECK(actions[i][0] == Approx(a[0]).margin(1e-5));
      CHECK((together[i].memory.h - alone[i].memory.h).cwiseAbs().maxCoeff() <= 1e-5f);
    }
  }
}

TEST_CASE("the trainer's evaluation with all episodes side by side matches it one at a time", "[learner][evaluation][train]") {
  using E = VariedEpisodes<Box<1>>;
  const auto run = [](int eval_envs) {
    auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_env<E>(small(), 11);
    E env, eval_env;
    TrainConfig tc;
    tc.warmup_episodes = 2;
    tc.iterations = 12;
    tc.batch_episodes = 4;
    tc.updates_per_step = 0.25;
    tc.eval_interval = 3;
    tc.eval_episodes = 9;
    tc.eval_envs = eval_envs;
    tc.seed = 5;
    tc.progress_line = false;
    Trainer trainer(agent, env, eval_env, [](const E::State&) { return Box<1>::Action{1.0f}; }, tc);
    return trainer.run();
  };
  const TrainResult one = run(1), all = run(TrainConfig{}.eval_envs), four = run(4);
  REQUIRE(one.evaluations.size() >= 4);
  CHECK(one.evaluations.front().mean_return != one.evaluations.back().mean_return);  // the policy changed between them
  for (const TrainResult* r : {&all, &four}) {
    REQUIRE(r->evaluations.size() == one.evaluations.size());
    for (std::size_t i = 0; i < one.evaluations.size(); ++i) {
      CHECK(r->evaluations[i].success_rate == one.evaluations[i].success_rate);
      CHECK(r->evaluations[i].mean_length == one.evaluations[i].mean_length);
      CHECK(r->evaluations[i].mean_return == Approx(one.evaluations[i].mean_return).margin(1e-5));
    }
    CHECK(r->updates == one.updates);  // evaluation draws nothing the training depends on
  }
  TrainConfig bad;
  bad.eval_envs = 0;
  CHECK_THROWS_WITH(bad.validate(), Catch::Contains("eval_envs = 0"));
}

// Sampled evaluation (cosil::Acting::sampled, `cosil eval --sampled`): the policy's samples, each episode from its
// own stream, so that episode i is the same with one environment or several; a saved Policy samples what the
// learner it came from samples; and the samples follow the policy's distribution, not its deterministic action.
TEST_CASE("sampled evaluation plays episode i alike side by side, and a saved Policy samples what its learner samples",
          "[learner][evaluation][sampled]") {
  using E = VariedEpisodes<Box<1>>;
  using Obs = E::ObservationSpace;
  auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_env<E>(small(), 21);
  auto policy = saved_policy<Box<1>, memory::Lstm<16>, Obs>(agent, "sampled");
  constexpr int K = 20;
  const auto play = [&](auto& who, int envs, Acting acting, Rng& rng) {
    std::deque<E> pool(static_cast<std::size_t>(envs));
    std::vector<E*> pointers;
    for (E& e : pool) pointers.push_back(&e);
    return play_evaluation_episodes(who, std::span<E* const>(pointers), K, rng, acting);
  };
  Rng one_rng(31), deterministic_rng(31);
  const auto one = play(agent, 1, Acting::sampled, one_rng);
  const auto deterministic = play(agent, 1, Acting::deterministic, deterministic_rng);
  int differ = 0;
  for (int i = 0; i < K; ++i) {
    CHECK(one[i].length == deterministic[i].length);  // the same episodes (lengths drawn by reset) ...
    differ += one[i].episode_return != deterministic[i].episode_return;  // ... acted on differently
  }
  CHECK(differ >= K / 2);
  SECTION("side by side") {
    for (const int n : {3, 7, K}) {
      INFO("environments side by side: " << n);
      Rng rng(31);
      const auto got = play(agent, n, Acting::sampled, rng);
      for (int i = 0; i < K; ++i) {
        INFO("episode " << i);
        CHECK(got[i].length == one[i].length);
        CHECK(std::abs(got[i].episode_return - one[i].episode_return) <= 1e-5 * (1 + std::abs(one[i].episode_return)));
      }
      CHECK(rng.uniform() == Rng(one_rng).uniform());
    }
  }
  SECTION("the saved Policy, one at a time and side by side") {
    for (const int n : {1, 7}) {
      INFO("environments side by side: " << n);
      Rng rng(31);
      const auto got = play(policy, n, Acting::sampled, rng);
      for (int i = 0; i < K; ++i) {
        INFO("episode " << i);
        if (n == 1) CHECK(got[i].episode_return == one[i].episode_return);  // the same code and streams: bit for bit
        CHECK(std::abs(got[i].episode_return - one[i].episode_return) <= 1e-5 * (1 + std::abs(one[i].episode_return)));
      }
    }
  }
}

TEST_CASE("Policy::sample follows the policy's distribution, not its deterministic action", "[learner][evaluation][sampled][policy]") {
  constexpr int N = 20000;
  SECTION("categorical: the frequencies of the learner's sampled acting, every action drawn") {
    using Obs = cosil::ObservationSpace<float, 2>;
    auto agent = Learner<Entropy, Discrete<3>, memory::Gru<16>>::for_observations<Obs>(small(), 23);
    auto policy = saved_policy<Discrete<3>, memory::Gru<16>, Obs>(agent, "categorical");
    const Obs::Observation obs{0.3f, -0.7f};
    int from_policy[3] = {0, 0, 0}, from_learner[3] = {0, 0, 0};
    Rng rng_policy(41), rng_learner(42);
    for (int k = 0; k < N; ++k) {
      auto sp = policy.initial_state();
      auto sl = agent.initial_state();
      ++from_policy[policy.sample(sp, obs, rng_policy)];
      ++from_learner[agent.act(sl, obs, false, rng_learner)];
    }
    auto det_state = policy.initial_state();
    const int greedy = policy.act(det_state, obs);
    for (int a = 0; a < 3; ++a) {
      INFO("action " << a << ": " << from_policy[a] << " draws of the Policy, " << from_learner[a] << " of the learner");
      const double p = static_cast<double>(from_learner[a]) / N;
      CHECK(from_policy[a] > N / 20);  // an untrained policy is far from deterministic: every action is drawn
      // two independent binomial counts of the same p: their difference has std sqrt(2 N p (1 - p))
      CHECK(std::abs(from_policy[a] - from_learner[a]) <= 5 * std::sqrt(2.0 * N * p * (1 - p)) + 1);
    }
    CHECK(from_policy[greedy] == *std::max_element(from_policy, from_policy + 3));  // the mode is the greedy action
  }
  SECTION("squashed Gaussian: the pre-squash samples spread around the mean the deterministic action squashes") {
    using Obs = cosil::ObservationSpace<float, 2>;
    auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(small(), 24);
    auto policy = saved_policy<Box<1>, memory::Lstm<16>, Obs>(agent, "gaussian");
    const Obs::Observation obs{-0.2f, 0.5f};
    Rng rng(43);
    double sum = 0, sum2 = 0;
    for (int k = 0; k < N; ++k) {
      auto st = policy.initial_state();
      const float a = policy.sample(st, obs, rng)[0];
      REQUIRE(std::abs(a) < 1.0f);
      const double u = st.sample(0, 0);  // u = m + σ·ε, kept by the acting state
      CHECK(std::tanh(u) == Approx(a).margin(1e-6));
      sum += u;
      sum2 += u * u;
    }
    const double mean = sum / N, sd = std::sqrt(sum2 / N - mean * mean);
    auto det_state = policy.initial_state();
    const double m = std::atanh(static_cast<double>(policy.act(det_state, obs)[0]));
    CHECK(sd > 0.05);
    CHECK(std::abs(mean - m) <= 5 * sd / std::sqrt(static_cast<double>(N)));
  }
}
