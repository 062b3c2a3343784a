// cosil::Policy: the deployable actor read back from any method's policy.cosil acts exactly as the agent's
// deterministic policy did, and a file of another shape, memory, action space or scalar type is refused with a
// message naming the mismatch.
#include <catch2/catch.hpp>

#include <filesystem>
#include <fstream>

#include "core/toy_envs.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/learner/td3.hpp"

using namespace cosil;

namespace {
std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("cosil_test_policy_" + name + ".cosil");
}

/// Plays the same observation sequence through the agent's deterministic act() and the loaded Policy.
template <class AgentT, class PolicyT>
void check_same_actions(AgentT& agent, const std::string& name) {
  using Obs = test::HiddenGoalEnv::ObservationSpace;
  const auto path = temp_file(name);
  agent.save_policy(path);
  auto policy = PolicyT::template load<Obs>(path);
  std::filesystem::remove(path);
  Rng rng(3), unused(4);
  for (int episode = 0; episode < 3; ++episode) {
    auto state = agent.initial_state();
    policy.reset();
    for (int t = 0; t < 12; ++t) {
      Obs::Observation o{static_cast<float>(rng.uniform(-1, 1)), static_cast<float>(rng.uniform(-1, 1))};
      const auto expected = agent.act(state, o, true, unused);
      const auto got = policy.step(o);
      CHECK(got == expected);
    }
  }
}
}  // namespace

TEST_CASE("Policy acts as the agent's deterministic policy, for every kind of head and memory", "[learner][policy]") {
  LearnerConfig cfg;
  cfg.mlp_hidden = 24;
  cfg.observation_embedding = 12;
  cfg.action_embedding = 5;
  using Obs = test::HiddenGoalEnv::ObservationSpace;
  SECTION("COSIL, continuous (squashed Gaussian), LSTM") {
    auto agent = Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(cfg, 1);
    check_same_actions<decltype(agent), Policy<Box<1>, memory::Lstm<16>>>(agent, "cosil");
    auto p = temp_file("head");
    agent.save_policy(p);
    CHECK(Policy<Box<1>, memory::Lstm<16>>::load<Obs>(p).head() == PolicyHead::squashed_gaussian);
    std::filesystem::remove(p);
  }
  SECTION("SAC-D, discrete (categorical), GRU") {
    auto agent = Learner<Entropy, Discrete<3>, memory::Gru<16>>::for_observations<Obs>(cfg, 2);
    check_same_actions<decltype(agent), Policy<Discrete<3>, memory::Gru<16>>>(agent, "sacd");
  }
  SECTION("TD3 (deterministic tanh), LSTM") {
    auto agent = Td3<Box<1>, memory::Lstm<16>>::for_observations<Obs>(cfg, 3);
    check_same_actions<decltype(agent), Policy<Box<1>, memory::Lstm<16>>>(agent, "td3");
    auto p = temp_file("td3head");
    agent.save_policy(p);
    CHECK(Policy<Box<1>, memory::Lstm<16>>::load<Obs>(p).head() == PolicyHead::deterministic_tanh);
    std::filesystem::remove(p);
  }
  SECTION("DAgger, discrete, and Markovian SAC") {
    auto bc = Dagger<CrossEntropy, Discrete<2>, memory::Lstm<16>>::for_observations<Obs>(cfg, 4);
    check_same_actions<decltype(bc), Policy<Discrete<2>, memory::Lstm<16>>>(bc, "dagger");
    auto markov = Learner<Entropy, Box<1>, memory::None>::for_observations<Obs>(cfg, 5);
    check_same_actions<decltype(markov), Policy<Box<1>, memory::None>>(markov, "markov");
  }
}

TEST_CASE("Policy refuses a file of another action space, memory, width or scalar type, naming the mismatch", "[learner][policy]") {
  using Obs = test::HiddenGoalEnv::ObservationSpace;
  LearnerConfig cfg;
  cfg.mlp_hidden = 24;
  const auto path = temp_file("refuse");
  Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(cfg, 1).save_policy(path);
  CHECK_THROWS_WITH((Policy<Box<2>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("action embedder takes 1 action inputs"));
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Gru<16>>::load<Obs>(path)), Catch::Contains("another memory type or width"));
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<32>>::load<Obs>(path)), Catch::Contains("another memory type or width"));
  CHECK_THROWS_WITH((Policy<Box<1>, memory::None>::load<Obs>(path)), Catch::Contains("memory 'none'"));
  CHECK_THROWS_WITH((Policy<Discrete<2>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("action embedder takes 1"));
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>, double>::load<Obs>(path)), Catch::Contains("holds float32 values, this Policy is float64"));
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>>::load(path, ObservationShape{3, {}})), Catch::Contains("is 32x2, the network's is 32x3"));
  // a checkpoint is not a policy file: it holds the critics, the optimisers, ...
  save_checkpoint(Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(cfg, 1), path);
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("a training checkpoint"));
  // a flipped byte, a truncated file, a missing file
  Learner<SquaredDistance, Box<1>, memory::Lstm<16>>::for_observations<Obs>(cfg, 1).save_policy(path);
  auto bytes = io::read_all(path);
  bytes[bytes.size() / 2] ^= 0x10;
  io::write_atomically(path, bytes);
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("checksum mismatch"));
  bytes.resize(bytes.size() / 3);
  io::write_atomically(path, bytes);
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("truncated"));
  std::filesystem::remove(path);
  CHECK_THROWS_WITH((Policy<Box<1>, memory::Lstm<16>>::load<Obs>(path)), Catch::Contains("cannot open"));
}
