// Recurrent PPO and ADV-On (docs/algorithms.md §2.13): GAE against a hand-computed sequence with a termination and a
// truncation, minibatches of whole episodes gathered from a rollout, the on-policy schedule of the training loop,
// refusals, learning on the cue task (memory needed) and its fully observable twin (no memory), and ADV-On against
// PPO where the expert's information is hidden. Fixed seeds, bounded retries. The updates themselves are checked
// against PyTorch in test_update_reference.cpp.
#include <catch2/catch.hpp>

#include <array>
#include <cmath>
#include <filesystem>

#include "core/toy_envs.hpp"
#include "learner/micro.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/gae.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/replay/episode_replay.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {
using Replay = EpisodeReplay<ObservationSpace<float, 2>, Discrete<2>>;

/// Episodes of the given lengths; rewards 1, 2, 3, … in order of collection; episode i terminates iff `ends[i]`.
EpisodeBatch<double> batch_of(const std::vector<int>& lengths, const std::vector<bool>& ends) {
  Replay replay(100);
  float reward = 1, obs = 0;
  for (std::size_t i = 0; i < lengths.size(); ++i) {
    Replay::EpisodeT ep;
    ep.begin({obs++, static_cast<float>(i)}, 0);
    for (int t = 0; t < lengths[i]; ++t) ep.record(t % 2, reward++, ends[i] && t == lengths[i] - 1, {obs++, static_cast<float>(i)}, 1);
    replay.add(ep);
  }
  EpisodeBatch<double> b;
  std::vector<std::size_t> all(lengths.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  replay.pack_episodes(all, b);
  return b;
}
}  // namespace

TEST_CASE("GAE over whole episodes: a termination ends the bootstrap, a truncation bootstraps from the last value", "[ppo][gae]") {
  // episode 0: 3 transitions, terminates (rewards 1, 2, 3); episode 1: 2 transitions, truncated (rewards 4, 5)
  const EpisodeBatch<double> b = batch_of({3, 2}, {true, false});
  const double g = 0.9, l = 0.8;
  // V at each observation slot, by episode and slot: ep 0: 0.5, -1, 2, 7 (V_3 after the termination: never read);
  // ep 1: 1.5, 0.25, -3 (V_2 after the truncation: read)
  const std::array<std::array<double, 4>, 2> V{{{0.5, -1, 2, 7}, {1.5, 0.25, -3, 0}}};
  nn::Matrix<double> values(1, b.observation_slots);
  for (int r = 0; r < 2; ++r)
    for (int k = 0; k < b.layout.sorted_length(r); ++k) values(0, b.layout.column(k, r)) = V[b.layout.original(r)][k];
  nn::Matrix<double> A, R;
  generalized_advantages<double>(b, values, g, l, A, R);
  // by hand
  const double d02 = 3 - 2.0, d01 = 2 + g * 2 - (-1), d00 = 1 + g * (-1) - 0.5;
  const double a02 = d02, a01 = d01 + g * l * a02, a00 = d00 + g * l * a01;
  const double d11 = 5 + g * (-3) - 0.25, d10 = 4 + g * 0.25 - 1.5;
  const double a11 = d11, a10 = d10 + g * l * a11;
  const std::array<std::array<double, 3>, 2> expected{{{a00, a01, a02}, {a10, a11, 0}}};
  int checked = 0;
  for (int r = 0; r < 2; ++r) {
    const int e = b.layout.original(r);
    for (int t = 0; t + 1 < b.layout.sorted_length(r); ++t) {
      const int c = b.layout.column(t + 1, r) - b.layout.batch_size(0);
      INFO("episode " << e << ", t " << t);
      CHECK(A(0, c) == Approx(expected[e][t]).epsilon(1e-14));
      CHECK(R(0, c) == Approx(expected[e][t] + V[e][t]).epsilon(1e-14));
      ++checked;
    }
  }
  CHECK(checked == 5);
  // λ = 0: one-step TD errors; λ = 1, γ = 1: the return to go minus the value (Monte Carlo)
  generalized_advantages<double>(b, values, g, 0.0, A, R);
  const int c_first = b.layout.column(1, b.layout.rank(0)) - 2;
  CHECK(A(0, c_first) == Approx(d00));
  generalized_advantages<double>(b, values, 1.0, 1.0, A, R);
  CHECK(A(0, c_first) == Approx(1 + 2 + 3 - 0.5));
  CHECK_THROWS_WITH(generalized_advantages<double>(b, values, g, 1.5, A, R), Catch::Contains("gae_lambda = 1.5"));
}

TEST_CASE("gather_episodes packs a subset of a batch's episodes, column for column", "[ppo][batch]") {
  const EpisodeBatch<double> b = batch_of({4, 2, 3}, {true, false, true});
  EpisodeBatch<double> out;
  std::vector<int> from, lengths;
  const std::vector<int> ranks{2, 0};  // the shortest and the longest episode
  gather_episodes(b, ranks, out, from, lengths);
  REQUIRE(out.episodes() == 2);
  REQUIRE(out.transitions == b.layout.sorted_length(2) - 1 + b.layout.sorted_length(0) - 1);
  for (int r = 0; r < 2; ++r) {
    const int src = ranks[static_cast<std::size_t>(out.layout.original(r))];
    REQUIRE(out.layout.sorted_length(r) == b.layout.sorted_length(src));
    for (int k = 0; k < out.layout.sorted_length(r); ++k) {
      CHECK(out.observations.col(out.layout.column(k, r)) == b.observations.col(b.layout.column(k, src)));
      CHECK(out.previous_actions.col(out.layout.column(k, r)) == b.previous_actions.col(b.layout.column(k, src)));
    }
    for (int t = 0; t + 1 < out.layout.sorted_length(r); ++t) {
      const int c = out.layout.column(t + 1, r) - out.layout.batch_size(0);
      const int ci = b.layout.column(t + 1, src) - b.layout.batch_size(0);
      CHECK(from[static_cast<std::size_t>(c)] == ci);
      CHECK(out.rewards(0, c) == b.rewards(0, ci));
      CHECK(out.terminals(0, c) == b.terminals(0, ci));
      CHECK(out.action_index[static_cast<std::size_t>(c)] == b.action_index[static_cast<std::size_t>(ci)]);
      CHECK(out.now[static_cast<std::size_t>(c)] == out.layout.column(t, r));
    }
  }
  CHECK_THROWS_WITH(gather_episodes(b, {3}, out, from, lengths), Catch::Contains("episode rank = 3"));
}

TEST_CASE("PPO settings out of range are refused by name", "[ppo]") {
  const auto refuse = [](auto&& edit, const char* text) {
    LearnerConfig c = test::small_config();
    edit(c);
    CHECK_THROWS_WITH((Ppo<Discrete<2>, memory::Lstm<8>>(ObservationShape{2, {}}, c, 0)), Catch::Contains(text));
  };
  refuse([](LearnerConfig& c) { c.gae_lambda = 1.2; }, "gae_lambda = 1.2");
  refuse([](LearnerConfig& c) { c.ppo_epochs = 0; }, "ppo_epochs = 0");
  refuse([](LearnerConfig& c) { c.ppo_minibatches = 0; }, "ppo_minibatches = 0");
  refuse([](LearnerConfig& c) { c.ppo_clip = 0; }, "ppo_clip = 0");
  refuse([](LearnerConfig& c) { c.entropy_coef = -1; }, "entropy_coef = -1");
  refuse([](LearnerConfig& c) { c.max_grad_norm = -0.5; }, "max_grad_norm = -0.5");
  refuse([](LearnerConfig& c) { c.critic_input = CriticInput::history_and_state; }, "critic_input = history+state");
  refuse([](LearnerConfig& c) { c.divergence_form = DivergenceForm::reference; }, "divergence_form = reference");
}

namespace {
LearnerConfig ppo_config() {
  LearnerConfig c = test::small_config();
  c.actor_lr = c.critic_lr = 3e-3;
  c.ppo_minibatches = 2;
  c.entropy_coef = 0.01;
  return c;
}

/// PPO on environment E for `rollouts` rollouts of 16 episodes; its final evaluation.
template <class Agent, class E>
TrainResult train_ppo(std::uint64_t seed, int rollouts, const LearnerConfig& cfg = ppo_config()) {
  Agent agent = Agent::template for_observations<typename E::ObservationSpace>(cfg, seed);
  E env, eval_env;
  TrainConfig t = test::micro_train(0, seed, 16 * 20, 100);
  t.batch_episodes = 16;
  t.env_steps = static_cast<long>(rollouts) * 16 * env.episode_limit();
  Trainer trainer(agent, env, eval_env, t);
  return trainer.run();
}
}  // namespace

TEST_CASE("the on-policy schedule: one update per rollout of B whole episodes, no warm-up, no replay beyond it", "[ppo][train]") {
  using Agent = Ppo<Discrete<2>, memory::Lstm<8>>;
  Agent agent = Agent::for_observations<test::PlainCueEnv::ObservationSpace>(ppo_config(), 1);
  test::PlainCueEnv env, eval_env;
  TrainConfig t = test::micro_train(0, 1, 4, 10);
  t.warmup_episodes = 20;  // ignored by an on-policy method: it learns from its own policy only
  t.batch_episodes = 6;
  t.env_steps = 5 * 6 * 2 - 3;  // the 5th rollout passes the budget and is completed
  Trainer trainer(agent, env, eval_env, t);
  const TrainResult r = trainer.run();
  CHECK(r.updates == 5);
  CHECK(r.episodes == 30);
  CHECK(r.env_steps == 60);
  CHECK(agent.updates() == 5);
  CHECK(trainer.replay().episodes() == 0);  // each rollout is dropped after its update
  REQUIRE(!r.evaluations.empty());
  for (const auto& e : r.evaluations) CHECK(std::isfinite(e.statistics[0]));  // policy_loss measured at every row
  TrainConfig small = t;
  small.replay_capacity = 10;
  CHECK_THROWS_WITH(Trainer(agent, env, eval_env, small), Catch::Contains("replay_capacity = 10"));
}

TEST_CASE("PPO learns the cue task with memory and its fully observable twin without", "[ppo][learning]") {
  // chance is 0.5; bounded retries over fixed seeds
  bool memory_ok = false, markov_ok = false;
  for (std::uint64_t seed = 1; seed <= 3 && !memory_ok; ++seed) {
    const TrainResult r = train_ppo<Ppo<Discrete<2>, memory::Lstm<16>>, test::PlainCueEnv>(seed, 60);
    INFO("memory, seed " << seed << ": success " << r.final_eval.success_rate);
    memory_ok = r.final_eval.success_rate >= 0.95;
  }
  CHECK(memory_ok);
  for (std::uint64_t seed = 1; seed <= 3 && !markov_ok; ++seed) {
    const TrainResult r = train_ppo<Ppo<Discrete<2>, memory::None>, test::FullCueEnv>(seed, 60);
    markov_ok = r.final_eval.success_rate >= 0.95;
  }
  CHECK(markov_ok);
  // without memory the hidden cue stays at chance: the task needs it
  const TrainResult blind = train_ppo<Ppo<Discrete<2>, memory::None>, test::PlainCueEnv>(1, 60);
  CHECK(blind.final_eval.success_rate <= 0.75);
}

TEST_CASE("continuous PPO learns to reach the visible goal", "[ppo][learning]") {
  bool ok = false;
  for (std::uint64_t seed = 1; seed <= 3 && !ok; ++seed) {
    const TrainResult r = train_ppo<Ppo<Box<1>, memory::None>, test::VisibleGoalEnv>(seed, 60);
    INFO("seed " << seed << ": success " << r.final_eval.success_rate);
    ok = r.final_eval.success_rate >= 0.9;
  }
  CHECK(ok);
}

namespace {
inline std::array<float, 1> goal_expert(const std::array<float, 2>& s) { return {s[1]}; }

/// Agent on E for `rollouts` rollouts of 16 episodes (with E's state expert for ADV-On); the final success.
template <class Agent, class E, class... X>
double success_after(std::uint64_t seed, int rollouts, X... expert) {
  const LearnerConfig cfg = ppo_config();
  Agent agent = Agent::template for_observations<typename E::ObservationSpace>(cfg, seed);
  E env, eval_env;
  TrainConfig t = test::micro_train(0, seed, 100000, 100);
  t.batch_episodes = 16;
  t.env_steps = static_cast<long>(rollouts) * 16 * env.episode_limit();
  Trainer trainer(agent, env, eval_env, expert..., t);
  return trainer.run().final_eval.success_rate;
}
}  // namespace

// LookEnv: the expert knows the goal and commits at once, so pure imitation can only guess; ADVISOR's weight falls
// where the auxiliary head cannot follow it (before looking), leaving that step to PPO's term, and imitates after.
// HiddenGoalEnv: the goal side is shown at t = 0 only; the expert heads for it. Means over 8 seeds, at budgets where
// PPO is still learning (measured: LookEnv 12 rollouts ADV-On 1.0, PPO 0.65; HiddenGoalEnv 16 rollouts 1.0, 0.63).
TEST_CASE("ADV-On learns from the state expert faster than PPO from the reward, where memory is needed", "[ppo][adv-on][learning]") {
  const int seeds = 8;
  double adv_look = 0, ppo_look = 0, adv_goal = 0, ppo_goal = 0;
  for (std::uint64_t seed = 1; seed <= seeds; ++seed) {
    adv_look += success_after<AdvOn<CrossEntropy, Discrete<3>, memory::Lstm<16>>, test::LookEnv>(seed, 12, &test::look_expert) / seeds;
    ppo_look += success_after<Ppo<Discrete<3>, memory::Lstm<16>>, test::LookEnv>(seed, 12) / seeds;
    adv_goal += success_after<AdvOn<SquaredDistance, Box<1>, memory::Lstm<16>>, test::HiddenGoalEnv>(seed, 16, &goal_expert) / seeds;
    ppo_goal += success_after<Ppo<Box<1>, memory::Lstm<16>>, test::HiddenGoalEnv>(seed, 16) / seeds;
  }
  INFO("LookEnv: ADV-On " << adv_look << ", PPO " << ppo_look << "; HiddenGoalEnv: ADV-On " << adv_goal << ", PPO " << ppo_goal);
  CHECK(adv_look >= 0.9);
  CHECK(adv_look > ppo_look + 0.15);
  CHECK(adv_goal >= 0.9);
  CHECK(adv_goal > ppo_goal + 0.15);
}

TEST_CASE("several environments stepped together: the same learning, deterministic for a fixed count",
          "[ppo][envs]") {
  using Agent = Ppo<Discrete<2>, memory::Lstm<16>>;
  const auto run = [](int envs, std::uint64_t seed, const std::filesystem::path& out) {
    Agent agent = Agent::for_observations<test::PlainCueEnv::ObservationSpace>(ppo_config(), seed);
    test::PlainCueEnv env, eval_env;
    TrainConfig t = test::micro_train(0, seed, 16 * 20, 100);
    t.batch_episodes = 16;
    t.envs = envs;
    t.env_steps = 60L * 16 * env.episode_limit();
    t.out = out;
    Trainer trainer(agent, env, eval_env, t);
    return trainer.run();
  };
  const auto dir = std::filesystem::temp_directory_path() / "cosil_test_ppo_envs";
  std::filesystem::remove_all(dir);
  // the learning curve of --envs 1 and --envs 4: the same task solved (other draws, so other numbers)
  for (const int envs : {1, 4}) {
    bool ok = false;
    for (std::uint64_t seed = 1; seed <= 3 && !ok; ++seed) ok = run(envs, seed, "").final_eval.success_rate >= 0.95;
    INFO("envs " << envs);
    CHECK(ok);
  }
  // deterministic for a fixed count: the same files twice
  const TrainResult a = run(4, 2, dir / "a"), b = run(4, 2, dir / "b");
  CHECK(a.updates == 60);
  CHECK(a.episodes == 60 * 16);
  CHECK(io::read_all(dir / "a" / "policy.cosil") == io::read_all(dir / "b" / "policy.cosil"));
  CHECK(a.final_eval.mean_return == b.final_eval.mean_return);
  // more environments than the rollout has episodes: the extra ones idle
  CHECK(run(20, 2, "").episodes == 60 * 16);
  std::filesystem::remove_all(dir);
}
