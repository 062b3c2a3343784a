// The asymmetric critic (critic_input = history+state, docs/algorithms.md §3.2): the critic reads the true state
// during training, the deployed policy file is the same either way, training records the state, and the option is
// refused where there is no state or no critic. Its one-update PyTorch references are in test_update_reference.cpp.
#include <catch2/catch.hpp>

#include <filesystem>

#include "core/toy_envs.hpp"
#include "learner/micro.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {
LearnerConfig asymmetric(LearnerConfig c = test::small_config()) {
  c.critic_input = CriticInput::history_and_state;
  return c;
}
std::filesystem::path temp_file(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("cosil_test_asymmetric_" + name + ".cosil");
}
nn::ParameterFileInfo saved_policy(const auto& agent, const std::string& name) {
  const auto path = temp_file(name);
  agent.save_policy(path);
  auto info = nn::inspect_parameters(io::read_all(path), path.string());
  std::filesystem::remove(path);
  return info;
}
}  // namespace

static_assert(FeaturedEnv<test::CueEnv> && state_feature_size_v<test::CueEnv> == 1);    // an int state
static_assert(FeaturedEnv<test::HiddenGoalEnv> && state_feature_size_v<test::HiddenGoalEnv> == 2);  // std::array<float, 2>
static_assert(!FeaturedEnv<test::PlainCueEnv>);

TEST_CASE("the asymmetric critic reads the state; the deployed policy file has the same tensors either way",
          "[learner][asymmetric]") {
  using A = Learner<CrossEntropy, Discrete<2>, memory::Lstm<8>>;
  A plain = A::for_env<test::CueEnv>(test::small_config(), 0);
  A asym = A::for_env<test::CueEnv>(asymmetric(), 0);
  CHECK(plain.critic_state_size() == 0);
  CHECK(asym.critic_state_size() == 1);
  auto has_state_embedder = [](const auto& list) {
    for (const auto& p : list)
      if (p.name.find("state_embedder") != std::string::npos) return true;
    return false;
  };
  CHECK(!has_state_embedder(plain.critic_parameters()));
  CHECK(has_state_embedder(asym.critic_parameters()));
  CHECK(has_state_embedder(asym.target_parameters()));
  CHECK(asym.critic_parameters().size() == plain.critic_parameters().size() + 2);

  const auto a = saved_policy(plain, "plain"), b = saved_policy(asym, "asym");
  REQUIRE(a.tensors.size() == b.tensors.size());
  for (std::size_t i = 0; i < a.tensors.size(); ++i) {
    INFO("tensor " << a.tensors[i].name);
    CHECK(a.tensors[i].name == b.tensors[i].name);
    CHECK(a.tensors[i].rows == b.tensors[i].rows);
    CHECK(a.tensors[i].cols == b.tensors[i].cols);
  }
  CHECK(a.scalar_size == b.scalar_size);
}

TEST_CASE("training with an asymmetric critic records the state and learns the cue task", "[learner][asymmetric][micro]") {
  using A = Learner<Entropy, Discrete<2>, memory::Lstm<16>>;
  double best = 0;
  for (std::uint64_t seed = 0; seed < 3 && best < 0.95; ++seed) {
    LearnerConfig c = asymmetric();
    c.target_entropy = 0.1;
    A agent = A::for_env<test::CueEnv>(c, seed);
    test::CueEnv env, eval_env;
    Trainer trainer(agent, env, eval_env, test::micro_train(400, seed, 1000000, 200));
    const double success = trainer.run().final_eval.success_rate;
    CHECK(trainer.replay().state_size() == 1);
    const auto& episode = trainer.replay().episode(0);
    CHECK(episode.states.size() == static_cast<std::size_t>(episode.transitions() + 1));
    INFO("seed " << seed << " success " << success);
    best = std::max(best, success);
  }
  CHECK(best >= 0.95);

  // the same through a continuous method, TD3, on the goal task (std::array<float, 2> state)
  using T = Td3<Box<1>, memory::Lstm<16>>;
  T td3 = T::for_env<test::HiddenGoalEnv>(asymmetric(), 0);
  CHECK(td3.critic_state_size() == 2);
  test::HiddenGoalEnv genv, geval;
  Trainer trainer(td3, genv, geval, test::micro_train(5, 0, 1000000, 5));
  trainer.run();
  CHECK(trainer.replay().state_size() == 2);
}

TEST_CASE("critic_input = history+state is refused without a state or without a critic, naming the option",
          "[learner][asymmetric][config]") {
  using A = Learner<Entropy, Discrete<2>, memory::Lstm<8>>;
  CHECK_THROWS_WITH(A::for_env<test::PlainCueEnv>(asymmetric(), 0), Catch::Contains("critic_input = history+state"));
  // a shape without the state's size (for_observations cannot know it)
  CHECK_THROWS_WITH(A::for_observations<test::CueEnv::ObservationSpace>(asymmetric(), 0),
                    Catch::Contains("critic_input = history+state"));
  using Bc = Dagger<CrossEntropy, Discrete<2>, memory::Lstm<8>>;
  CHECK_THROWS_WITH(Bc::for_env<test::CueEnv>(asymmetric(), 0), Catch::Contains("critic_input = history+state: DAgger has no critic"));
}
