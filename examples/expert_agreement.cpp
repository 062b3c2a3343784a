// A trained discrete policy against the state expert it imitated, on fresh episodes: how often its action is the
// expert's along its own trajectory, and where it ends. It tells a policy that has not generalised from its
// training episodes (low agreement on new layouts) from one that agrees but fails for another reason.
//
//   example_expert_agreement minigrid-crossing|minigrid-memory RUN/policy.cosil [episodes] [seed]
//
// The policy (of a run with the default memory, LSTM(128); another memory is refused naming it) is played
// deterministically (cosil::Policy::step), one episode at a time; at every step the expert is asked what it would
// do in the true state (it never acts). Prints one line.
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include "cosil/envs/minigrid_crossing.hpp"
#include "cosil/envs/minigrid_memory.hpp"
#include "cosil/learner/policy.hpp"

template <class Env, class ExpertT>
int agreement(const char* policy_file, int episodes, std::uint64_t seed) {
  using Space = typename Env::ActionSpace;
  auto policy = cosil::Policy<Space, cosil::memory::Lstm<128>>::template load<typename Env::ObservationSpace>(policy_file);
  Env env;
  ExpertT expert;
  cosil::Rng rng(seed);
  long steps = 0, agree = 0, successes = 0;
  long chosen[Space::size] = {}, advised[Space::size] = {};
  for (int e = 0; e < episodes; ++e) {
    auto observation = env.reset(rng);
    policy.reset();
    for (int t = 0; t < env.episode_limit(); ++t) {
      const int action = policy.step(observation), advice = expert(env.state());
      ++steps;
      agree += action == advice;
      ++chosen[action];
      ++advised[advice];
      const auto st = env.step(action);
      observation = st.observation;
      if (st.done()) {
        successes += st.success;
        break;
      }
    }
  }
  std::printf("%d episodes, success %.3f, agreement with the expert %.3f over %ld steps; actions chosen", episodes,
              static_cast<double>(successes) / episodes, static_cast<double>(agree) / static_cast<double>(steps), steps);
  for (long c : chosen) std::printf(" %ld", c);
  std::printf(", advised");
  for (long a : advised) std::printf(" %ld", a);
  std::printf("\n");
  return 0;
}

int main(int argc, char** argv) try {
  if (argc < 3) {
    std::fprintf(stderr, "usage: %s minigrid-crossing|minigrid-memory POLICY.cosil [episodes (100)] [seed (12345)]\n", argv[0]);
    return 2;
  }
  const int episodes = argc > 3 ? std::atoi(argv[3]) : 100;
  const auto seed = static_cast<std::uint64_t>(argc > 4 ? std::atoll(argv[4]) : 12345);
  if (episodes < 1) {
    std::fprintf(stderr, "episodes = '%s': must be a positive integer\n", argv[3]);
    return 2;
  }
  const std::string domain = argv[1];
  if (domain == "minigrid-crossing")
    return agreement<cosil::envs::MinigridCrossing, cosil::envs::MinigridCrossingExpert>(argv[2], episodes, seed);
  if (domain == "minigrid-memory")
    return agreement<cosil::envs::MinigridMemory, cosil::envs::MinigridMemoryExpert>(argv[2], episodes, seed);
  std::fprintf(stderr, "domain = '%s': must be minigrid-crossing or minigrid-memory\n", argv[1]);
  return 2;
} catch (const std::exception& e) {
  std::fprintf(stderr, "%s\n", e.what());
  return 1;
}
