// The update on two threads computes what it computes on one, bit for bit: every split the engine makes (a
// product's columns or 16-row blocks, a recurrent layer's sequences, an element-wise pass's columns, a bias sum's
// rows) keeps each value's order of operations, and the passes that run at once on two threads
// (nn::run_concurrently: the actor's pass beside the target critic's memory; PPO's actor beside its value network,
// forward and backward) share nothing they write. The
// batch is large enough that products, element-wise passes and time loops do split (thresholds in gemm.hpp and
// parallel.hpp). Vector observations only: Conv2d's weight-gradient sums are the one split that is not
// order-preserving (its partial sums per thread; test_gradcheck.cpp bounds them at 1e-13 relative).
#include <catch2/catch.hpp>

#include <vector>

#include "cosil/divergence/hybrid.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/replay/episode_replay.hpp"

using namespace cosil;

namespace {
template <class Agent, class Space>
std::vector<nn::Matrix<float>> parameters_after_updates(int threads) {
  using Obs = ObservationSpace<float, 6>;
  nn::set_num_threads(threads);
  LearnerConfig cfg;  // the spec's networks: LSTM/GRU(128), MLPs [128, 128]
  Agent agent = Agent::template for_observations<Obs>(cfg, 3);
  EpisodeReplay<Obs, Space> replay(10000);
  Rng rng(5);
  for (int e = 0; e < 8; ++e) {  // 8 episodes of 40-110 steps: ≈ 600 observation slots
    typename EpisodeReplay<Obs, Space>::EpisodeT ep;
    Obs::Observation o{};
    ep.begin(o, Space::sample(rng));
    for (int t = 0; t < 40 + 10 * e; ++t) {
      for (auto& x : o) x = static_cast<float>(rng.uniform(-2, 2));
      ep.record(Space::sample(rng), rng.normal(), t == 39 + 10 * e && e % 2 == 0, o, Space::sample(rng));
    }
    replay.add(ep);
  }
  EpisodeBatch<float> batch;
  replay.pack_episodes(std::vector<std::size_t>{0, 1, 2, 3, 4, 5, 6, 7}, batch);
  for (int k = 0; k < 3; ++k) agent.update(batch);
  std::vector<nn::Matrix<float>> values;
  auto take = [&](const nn::ParameterList<float>& list) {
    for (const auto& ref : list) values.push_back(ref.parameter->value);
  };
  take(agent.actor_parameters());
  if constexpr (requires { agent.critic_parameters(); }) take(agent.critic_parameters());
  if constexpr (requires { agent.target_parameters(); }) {
    take(agent.target_parameters());
    take(agent.auxiliary_parameters());
  } else if constexpr (requires { agent.value_parameters(); }) {
    take(agent.value_parameters());
    take(agent.auxiliary_parameters());
  } else {
    take(agent.actor_target_parameters());
    take(agent.critic_target_parameters());
  }
  nn::set_num_threads(1);
  return values;
}

template <class Agent, class Space>
void check_two_threads_match_one() {
  const auto one = parameters_after_updates<Agent, Space>(1);
  const auto two = parameters_after_updates<Agent, Space>(2);
  REQUIRE(one.size() == two.size());
  REQUIRE(one.size() > 10);
  for (std::size_t i = 0; i < one.size(); ++i) {
    INFO("parameter " << i << " (" << one[i].rows() << " x " << one[i].cols() << ")");
    CHECK((one[i].array() == two[i].array()).all());
  }
}
}  // namespace

TEST_CASE("two threads give one thread's update bit for bit: COSIL, continuous, LSTM", "[learner][threads]") {
  check_two_threads_match_one<Learner<SquaredDistance, Box<2>, memory::Lstm<128>>, Box<2>>();
}

TEST_CASE("two threads give one thread's update bit for bit: SAC-D and ADV-Off, discrete, GRU", "[learner][threads]") {
  check_two_threads_match_one<Learner<Entropy, Discrete<3>, memory::Gru<128>>, Discrete<3>>();
  check_two_threads_match_one<Learner<Advisor<CrossEntropy>, Discrete<3>, memory::Gru<128>>, Discrete<3>>();
}

TEST_CASE("two threads give one thread's update bit for bit: TD3, LSTM", "[learner][threads]") {
  check_two_threads_match_one<Td3<Box<2>, memory::Lstm<128>>, Box<2>>();
}

TEST_CASE("two threads give one thread's update bit for bit: PPO and ADV-On, discrete", "[learner][threads][ppo]") {
  check_two_threads_match_one<Ppo<Discrete<3>, memory::Gru<128>>, Discrete<3>>();
  check_two_threads_match_one<AdvOn<CrossEntropy, Discrete<3>, memory::Lstm<128>>, Discrete<3>>();
}
