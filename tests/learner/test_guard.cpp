// The training loop's guard (cosil/train/trainer.hpp): a non-finite observation or reward from the environment,
// or an update that diverges, stops the run naming what, where and which method; the rows so far and the last
// good checkpoint stay, and summary.json records why. And one run per folder (cosil/train/run_folder.hpp).
#include <catch2/catch.hpp>

#include <cmath>
#include <filesystem>
#include <limits>
#include <string>

#include "core/toy_envs.hpp"
#include "learner/micro.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/run_folder.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;

namespace {
/// The cue task, whose reward turns NaN (or its observation +inf, or its observation a finite 1e38 that overflows
/// the networks' products) from the `from`-th episode on.
struct BrokenCueEnv : test::CueEnv {
  enum Fault { nan_reward, inf_observation, huge_observation };
  int from = 30, episodes = 0;
  Fault fault = nan_reward;
  ObservationSpace::Observation reset(Rng& rng) {
    ++episodes;
    return test::CueEnv::reset(rng);
  }
  Step<ObservationSpace::Observation> step(const int& action) {
    auto st = test::CueEnv::step(action);
    if (episodes >= from) {
      if (fault == inf_observation) st.observation[1] = std::numeric_limits<float>::infinity();
      else if (fault == huge_observation) st.observation[1] = 1e38f;
      else st.reward = std::nan("");
    }
    return st;
  }
};

std::filesystem::path fresh_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("cosil_test_guard_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}
std::string text_of(const std::filesystem::path& p) {
  const auto bytes = io::read_all(p);
  return {bytes.begin(), bytes.end()};
}
using Cosil = Learner<CrossEntropy, Discrete<2>, memory::Lstm<8>>;
}  // namespace

TEST_CASE("a non-finite reward or observation stops the run naming the environment step", "[train][guard]") {
  for (const bool observation : {false, true}) {
    const auto dir = fresh_dir(observation ? "observation" : "reward");
    Cosil agent = Cosil::for_env<test::CueEnv>(test::small_config(), 0);
    BrokenCueEnv env, eval_env;
    env.fault = observation ? BrokenCueEnv::inf_observation : BrokenCueEnv::nan_reward;
    TrainConfig t = test::micro_train(100, 0, 5, 5);
    t.out = dir;
    t.checkpoint_every = 1;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
    const TrainResult r = trainer.run();
    INFO(r.stopped);
    CHECK_THAT(r.stopped, Catch::Contains(observation ? "non-finite observation[1] = inf" : "non-finite reward = nan"));
    CHECK_THAT(r.stopped, Catch::Contains("(episode 30, t = 1)"));
    CHECK(r.env_steps == 29 * 2);  // the broken episode is not kept
    CHECK_THAT(text_of(dir / "summary.json"), Catch::Contains("\"stopped\": \"non-finite"));
    CHECK(std::filesystem::exists(dir / "progress.csv"));
    CHECK(!std::filesystem::exists(dir / ".lock"));
    std::filesystem::remove_all(dir);
  }
}

TEST_CASE("with several environments, a non-finite observation stops the run naming the environment and its rollout",
          "[train][guard][envs]") {
  // three environments, each a copy of the loop's (its own episode count): the loop's environment has played the
  // 20 warm-up episodes, so it breaks first, in its 10th iteration — the rollout that began after 40 + 9 × 3 × 2 = 94
  // steps (episode 48 on), at the first step of its episode; that rollout is dropped whole
  Cosil agent = Cosil::for_env<test::CueEnv>(test::small_config(), 0);
  BrokenCueEnv env, eval_env;
  env.fault = BrokenCueEnv::inf_observation;
  TrainConfig t = test::micro_train(100, 0, 5, 5);
  t.envs = 3;
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
  const TrainResult r = trainer.run();
  INFO(r.stopped);
  CHECK_THAT(r.stopped, Catch::Contains("non-finite observation[1] = inf in environment 0 at t = 1 of the rollout that began "
                                        "after environment step 94 (episode 48 on)"));
  CHECK(r.env_steps == 94);
  CHECK(r.episodes == 47);
}

namespace {
/// The cue task cut to one step until the `from`-th episode; from then on two steps, the second with an +inf
/// observation. Beside copies of it that have played fewer episodes, the one that breaks does so after the
/// others' episodes of the same rollout have ended.
struct LateBreakingCueEnv : test::CueEnv {
  int from = 45, episodes = 0, t = 0;
  ObservationSpace::Observation reset(Rng& rng) {
    ++episodes;
    t = 0;
    return test::CueEnv::reset(rng);
  }
  Step<ObservationSpace::Observation> step(const int& action) {
    auto st = test::CueEnv::step(action);
    ++t;
    if (episodes < from && t == 1) st.terminated = true;
    if (episodes >= from && t == 2) st.observation[1] = std::numeric_limits<float>::infinity();
    return st;
  }
};
}  // namespace

TEST_CASE("with several environments, a rollout dropped after some of its episodes ended gives their counts back",
          "[train][guard][envs]") {
  // one-step episodes: the warm-up's 20 x 2 steps are 40 episodes, then 4 iterations x 3 = 52 episodes and steps;
  // in the 5th iteration environments 1 and 2 end their one-step episodes, then environment 0 (episode 45 of its
  // own) breaks at t = 2: the rollout is dropped whole, so the counts are those of the 52 episodes the replay
  // holds, not 54
  Cosil agent = Cosil::for_env<LateBreakingCueEnv>(test::small_config(), 0);
  LateBreakingCueEnv env, eval_env;
  TrainConfig t = test::micro_train(100, 0, 5, 5);
  t.envs = 3;
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
  const TrainResult r = trainer.run();
  INFO(r.stopped);
  CHECK_THAT(r.stopped, Catch::Contains("non-finite observation[1] = inf in environment 0 at t = 2 of the rollout that began "
                                        "after environment step 52 (episode 53 on)"));
  CHECK(r.env_steps == 52);
  CHECK(r.episodes == 52);
  CHECK(trainer.replay().transitions() == 52);
  CHECK(trainer.replay().episodes() == 52);
}

TEST_CASE("an update that diverges stops the run naming the quantity, the update and the method; the last good "
          "checkpoint stays", "[train][guard]") {
  const auto dir = fresh_dir("diverge");
  LearnerConfig c = test::small_config();
  c.actor_lr = c.critic_lr = 1e25;  // the first Adam steps move every weight by ≈ 1e25: the values overflow
  Cosil agent = Cosil::for_env<test::CueEnv>(c, 0);
  test::CueEnv env, eval_env;
  TrainConfig t = test::micro_train(50, 0, 1, 5);
  t.out = dir;
  t.warmup_episodes = 2;
  t.checkpoint_every = 1;
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
  const TrainResult r = trainer.run();
  INFO(r.stopped);
  CHECK_THAT(r.stopped, Catch::Contains("non-finite"));
  CHECK_THAT(r.stopped, Catch::Contains("update "));
  CHECK_THAT(r.stopped, Catch::Contains("(method cosil)"));
  CHECK(r.updates < 50);
  CHECK_THAT(text_of(dir / "summary.json"), Catch::Contains("\"stopped\": \"non-finite"));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a divergence in the middle of a run keeps the policy and checkpoint of before it", "[train][guard]") {
  const auto dir = fresh_dir("overflow");
  Cosil agent = Cosil::for_env<test::CueEnv>(test::small_config(), 0);
  BrokenCueEnv env, eval_env;
  env.fault = BrokenCueEnv::huge_observation;  // finite, so the environment check lets it through
  TrainConfig t = test::micro_train(100, 0, 5, 5);
  t.out = dir;
  t.checkpoint_every = 1;  // a checkpoint after every iteration before the fault
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t);
  const TrainResult r = trainer.run();
  INFO(r.stopped);
  CHECK_THAT(r.stopped, Catch::Contains("non-finite "));
  CHECK_THAT(r.stopped, Catch::Contains(" update "));
  CHECK_THAT(r.stopped, Catch::Contains("(method cosil)"));
  CHECK(agent.non_finite_parameter() != "");  // the update ran: the networks in memory are corrupt...
  Cosil saved = Cosil::for_env<test::CueEnv>(test::small_config(), 1);
  nn::load_parameters(dir / "policy.cosil", saved.actor_parameters());
  load_checkpoint(saved, dir / "checkpoint.cosil");
  CHECK(saved.non_finite_parameter().empty());  // ...the files hold the last good ones
  std::filesystem::remove_all(dir);
}

TEST_CASE("one run per folder: a held lock refuses a second run, a stale one is taken over", "[train][folder]") {
  const auto dir = fresh_dir("lock");
  {
    RunFolderLock first(dir);
    CHECK(std::filesystem::exists(dir / ".lock"));
    CHECK(RunFolderLock::holder(dir) == "process " + std::to_string(::getpid()));
    RunFolderLock again(dir);  // the same process: shared
    // a lock held by another live process (pid 1 is always alive)
    std::filesystem::remove(dir / ".lock");
    io::write_atomically(dir / ".lock", std::vector<unsigned char>{'1'});
    CHECK_THROWS_WITH(RunFolderLock(dir), Catch::Contains("is in use by process 1"));
  }
  // a lock whose process is gone (a pid above the kernel's maximum) is stale
  io::write_atomically(dir / ".lock", std::vector<unsigned char>{'9', '9', '9', '9', '9', '9', '9', '9'});
  char host[256] = {};
  REQUIRE(::gethostname(host, sizeof host - 1) == 0);
  {
    RunFolderLock taken(dir);
    CHECK(text_of(dir / ".lock") == std::to_string(::getpid()) + "@" + host);
  }
  CHECK(!std::filesystem::exists(dir / ".lock"));
  // the same host named: checked as before (a stale pid is taken over)
  const auto text = [](const std::string& s) { return std::vector<unsigned char>(s.begin(), s.end()); };
  io::write_atomically(dir / ".lock", text(std::string("99999999@") + host));
  CHECK(RunFolderLock::holder(dir).empty());  // stale
  { RunFolderLock taken(dir); }
  // a lock held from another host (a cluster's shared file system) cannot be checked here: refused, naming both
  io::write_atomically(dir / ".lock", text("99999999@some-other-node"));
  CHECK(RunFolderLock::holder(dir) == "process 99999999 on host some-other-node");
  CHECK_THROWS_WITH(RunFolderLock(dir), Catch::Contains("locked by process 99999999 on host some-other-node") &&
                                            Catch::Contains("remove the lock file"));
  std::filesystem::remove(dir / ".lock");
  // a lock whose text is not PID[@HOST] is unreadable, hence stale
  io::write_atomically(dir / ".lock", text("12ab"));
  { RunFolderLock taken(dir); }
  CHECK(!std::filesystem::exists(dir / ".lock"));
  // a folder that cannot be created is named
  io::write_atomically(dir / "file", std::vector<unsigned char>{'x'});
  CHECK_THROWS_WITH(RunFolderLock(dir / "file" / "run"), Catch::Contains("cannot create the run folder " + (dir / "file" / "run").string()));
  // an old run's files are kept unless overwrite
  io::write_atomically(dir / "summary.json", std::vector<unsigned char>{'{', '}'});
  CHECK_THROWS_WITH(require_fresh_run_folder(dir, false), Catch::Contains("already holds a run (summary.json)"));
  require_fresh_run_folder(dir, true);
  CHECK(!std::filesystem::exists(dir / "summary.json"));
  std::filesystem::remove_all(dir);
}
