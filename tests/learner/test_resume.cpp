// Exact resume (docs/reliability.md §1): a run interrupted at any point — in the middle of an episode, between an
// episode and its updates, in the middle of an iteration's updates, during an evaluation — and resumed from its
// checkpoint ends with the files of the run never interrupted: policy.cosil byte for byte, progress.csv and
// summary.json identical except their wall-clock fields. For every method (PPO and ADV-On too), at 1 and 2 threads. And the checkpoint
// file's refusals: another method or configuration, another thread count, a torn or corrupted file (the previous
// checkpoint is then used). And the loop's wall time by part (TrainResult::time, summary.json).
#include <catch2/catch.hpp>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "core/toy_envs.hpp"
#include "learner/micro.hpp"
#include "cosil/core/checkpoint.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/train/trainer.hpp"

using namespace cosil;
namespace fs = std::filesystem;

namespace {

/// An agent that raises the interrupt flag (what Ctrl-C does) at its `interrupt_at`-th event, an event being an
/// action (in a training or an evaluation episode) or an update: so a run can be stopped at every kind of point
/// of the schedule, deterministically.
template <class A>
struct Interrupting : A {
  using A::A;
  long interrupt_at = -1, events = 0;
  void tick() {
    if (++events == interrupt_at) detail::interrupt_flag().store(true);
  }
  template <class Observation>
  typename A::Action act(typename A::ActingState& state, const Observation& o, bool deterministic, Rng& rng) {
    tick();
    return A::act(state, o, deterministic, rng);
  }
  template <class Observation>
    requires requires(A& a, const std::vector<typename A::ActingState*>& s, const std::vector<const Observation*>& o,
                      const std::vector<Rng*>& r, std::vector<typename A::Action>& out) { a.act_batch(s, o, true, r, out); }
  void act_batch(const std::vector<typename A::ActingState*>& s, const std::vector<const Observation*>& o, bool deterministic,
                 const std::vector<Rng*>& r, std::vector<typename A::Action>& out) {
    tick();  // one event per batched step of several environments (a rollout, or the evaluation's episodes)
    A::act_batch(s, o, deterministic, r, out);
  }
  Statistics update(const EpisodeBatch<typename A::Scalar>& b) {
    tick();
    return A::update(b);
  }
};

inline std::array<float, 1> goal_expert(const std::array<float, 2>& s) { return {s[1]}; }

std::string text_of(const fs::path& p) {
  const auto bytes = io::read_all(p);
  return {bytes.begin(), bytes.end()};
}
/// progress.csv without its wall-clock column (wall_s, the 4th).
std::string progress_without_clock(const fs::path& dir) {
  std::istringstream in(text_of(dir / "progress.csv"));
  std::string out, line;
  while (std::getline(in, line)) {
    std::vector<std::string> fields;
    std::stringstream f(line);
    for (std::string x; std::getline(f, x, ',');) fields.push_back(x);
    REQUIRE(fields.size() > 4);
    REQUIRE((fields[3] == "wall_s" || out.size() > 0));
    fields.erase(fields.begin() + 3);
    for (const auto& x : fields) out += x + ",";
    out += "\n";
  }
  return out;
}
/// summary.json without its wall-clock lines.
std::string summary_without_clock(const fs::path& dir) {
  std::istringstream in(text_of(dir / "summary.json"));
  std::string out, line;
  while (std::getline(in, line))
    if (line.find("wall_seconds") == std::string::npos && line.find("_per_second") == std::string::npos &&
        line.find("cpu_seconds") == std::string::npos)
      out += line + "\n";
  return out;
}
void require_same_results(const fs::path& a, const fs::path& b) {
  CHECK(io::read_all(a / "policy.cosil") == io::read_all(b / "policy.cosil"));
  CHECK(progress_without_clock(a) == progress_without_clock(b));
  CHECK(summary_without_clock(a) == summary_without_clock(b));
}

fs::path fresh_dir(const std::string& name) {
  const auto dir = fs::temp_directory_path() / ("cosil_test_resume_" + name);
  fs::remove_all(dir);
  return dir;
}

TrainConfig resume_train(const fs::path& out, int envs = 1) {
  TrainConfig t = test::micro_train(24, 7, 5, 4);
  t.envs = envs;
  t.warmup_episodes = 6;
  t.batch_episodes = 8;
  t.updates_per_step = 0.75;
  t.checkpoint_every = 4;
  t.out = out;
  return t;
}

LearnerConfig resume_config() {
  LearnerConfig c = test::small_config();
  c.mlp_hidden = 16;
  c.observation_embedding = 8;
  c.bc_fraction = 0.3;  // BC2SAC switches in the middle of the run
  return c;
}

/// Trains agent A on environment E (with `expert`, or none) once uninterrupted, then, for each list of interrupt
/// points, from scratch with an interrupt at each and a resume after it; every resumed run must end with the
/// uninterrupted run's files.
template <class A, class E, class... X>
void check_resume_with(const std::string& name, const LearnerConfig& cfg, int envs, X... expert) {
  const auto train = [&](const fs::path& dir, bool resume, long interrupt_at) {
    Interrupting<A> agent(shape_for<E>(cfg), cfg, 7);
    agent.interrupt_at = interrupt_at;
    E env, eval_env;
    TrainConfig t = resume_train(dir, envs);
    t.resume = resume;
    Trainer trainer(agent, env, eval_env, expert..., t, "\"case\": \"" + name + "\"");
    const TrainResult r = trainer.run();
    REQUIRE(r.stopped.empty());
    return std::pair{r.interrupted, agent.events};
  };
  const auto reference = fresh_dir(name + "_reference");
  const auto [interrupted, events] = train(reference, false, -1);
  REQUIRE(!interrupted);
  REQUIRE(events > (envs > 1 ? 40 : 100));  // a batched step of several environments is one event
  // interrupt points spread over the run (warm-up, updates, episodes, evaluations), once, twice and three times
  const std::vector<std::vector<long>> plans = {
      {3}, {events / 7}, {events / 3}, {events / 2 + 1}, {events * 9 / 10}, {events / 5, events / 5 + 1, events / 3}};
  for (std::size_t p = 0; p < plans.size(); ++p) {
    const auto dir = fresh_dir(name + "_resumed");
    bool first = true;
    for (const long at : plans[p]) {
      INFO(name << ": plan " << p << ", interrupted at event " << at);
      const auto [stopped, n] = train(dir, !first, at);  // a resumed process counts its events afresh
      (void)n;
      REQUIRE(stopped);
      REQUIRE(fs::exists(dir / "checkpoint.cosil"));
      first = false;
    }
    INFO(name << ": plan " << p);
    const auto [again, n] = train(dir, true, -1);
    (void)n;
    REQUIRE(!again);
    require_same_results(reference, dir);
    fs::remove_all(dir);
  }
  fs::remove_all(reference);
}
template <class A, class E, class... X>
void check_resume(const std::string& name, const LearnerConfig& cfg, X... expert) {
  check_resume_with<A, E>(name, cfg, 1, expert...);
}

}  // namespace

TEST_CASE("an interrupted run resumes to the uninterrupted run's results: every method", "[train][resume]") {
  const int threads = GENERATE(1, 2);
  nn::set_num_threads(threads);
  INFO("threads " << threads);
  const LearnerConfig cfg = resume_config();
  using L8 = memory::Lstm<8>;
  check_resume<Learner<CrossEntropy, Discrete<2>, L8>, test::CueEnv>("cosil_discrete", cfg, &test::cue_expert);
  check_resume<Learner<SquaredDistance, Box<1>, L8>, test::HiddenGoalEnv>("cosil_continuous", cfg, &goal_expert);
  check_resume<Learner<Entropy, Discrete<2>, L8>, test::PlainCueEnv>("sac_discrete", cfg);
  check_resume<Learner<Entropy, Box<1>, L8>, test::HiddenGoalEnv>("sac_continuous", cfg);
  if (threads == 1) {  // the other methods share the code above; one thread count each keeps the test short
    check_resume<Td3<Box<1>, L8>, test::HiddenGoalEnv>("td3", cfg);
    check_resume<Dagger<CrossEntropy, Discrete<2>, L8>, test::CueEnv>("dagger", cfg, &test::cue_expert);
    check_resume<Learner<BcPlusSac<CrossEntropy>, Discrete<2>, L8>, test::CueEnv>("bc_sac", cfg, &test::cue_expert);
    check_resume<Learner<BcThenSac<SquaredDistance>, Box<1>, L8>, test::HiddenGoalEnv>("bc2sac", cfg, &goal_expert);
    check_resume<Learner<Advisor<SquaredDistance>, Box<1>, L8>, test::HiddenGoalEnv>("adv_off", cfg, &goal_expert);
    check_resume<Learner<CrossEntropy, Discrete<2>, memory::None>, test::CueEnv>("cosil_markovian", cfg, &test::cue_expert);
    // on-policy: interrupted mid-rollout, the rollout so far is in the checkpoint and is completed on resume
    check_resume<Ppo<Discrete<3>, L8>, test::LookEnv>("ppo_discrete", cfg);
    check_resume<Ppo<Box<1>, L8>, test::HiddenGoalEnv>("ppo_continuous", cfg);
    check_resume<AdvOn<CrossEntropy, Discrete<3>, L8>, test::LookEnv>("adv_on", cfg, &test::look_expert);
    // several environments stepped together (on- and off-policy): an interrupted rollout is collected again whole
    check_resume_with<Ppo<Box<1>, L8>, test::HiddenGoalEnv>("ppo_envs", cfg, 3);
    check_resume_with<AdvOn<CrossEntropy, Discrete<3>, L8>, test::LookEnv>("adv_on_envs", cfg, 4, &test::look_expert);
    check_resume_with<Learner<CrossEntropy, Discrete<2>, L8>, test::CueEnv>("cosil_envs", cfg, 3, &test::cue_expert);
    check_resume_with<Td3<Box<1>, L8>, test::HiddenGoalEnv>("td3_envs", cfg, 2);
    LearnerConfig asymmetric = cfg;
    asymmetric.critic_input = CriticInput::history_and_state;
    check_resume<Learner<SquaredDistance, Box<1>, L8>, test::HiddenGoalEnv>("cosil_asymmetric", asymmetric, &goal_expert);
    check_resume_with<Learner<SquaredDistance, Box<1>, L8>, test::HiddenGoalEnv>("cosil_asymmetric_envs", asymmetric, 3, &goal_expert);
  }
  nn::set_num_threads(1);
}

namespace {
using Cosil = Interrupting<Learner<CrossEntropy, Discrete<2>, memory::Lstm<8>>>;

/// A run of Cosil on the cue task into `dir`, interrupted at event `interrupt_at` (−1: never); `events` gets the
/// number of events it saw.
TrainResult cosil_run(const fs::path& dir, bool resume, long interrupt_at, std::string describe = "\"case\": \"refusals\"",
                      long* events = nullptr) {
  const LearnerConfig cfg = resume_config();
  Cosil agent(shape_for<test::CueEnv>(cfg), cfg, 7);
  agent.interrupt_at = interrupt_at;
  test::CueEnv env, eval_env;
  TrainConfig t = resume_train(dir);
  t.resume = resume;
  Trainer trainer(agent, env, eval_env, &test::cue_expert, t, describe);
  const TrainResult r = trainer.run();
  if (events != nullptr) *events = agent.events;
  return r;
}
/// The number of events of the whole cue-task run.
long cosil_events() {
  const auto dir = fresh_dir("count");
  long events = 0;
  cosil_run(dir, false, -1, "\"case\": \"refusals\"", &events);
  fs::remove_all(dir);
  return events;
}
}  // namespace

TEST_CASE("resume refuses a checkpoint of another configuration, method or thread count, naming it", "[train][resume]") {
  const auto dir = fresh_dir("refusals");
  REQUIRE(cosil_run(dir, false, cosil_events() / 2).interrupted);
  // another run description (the program's run.cfg)
  CHECK_THROWS_WITH(cosil_run(dir, true, -1, "\"case\": \"other\""),
                    Catch::Contains("written by another run configuration") && Catch::Contains("\"case\": \"refusals\""));
  // another thread count
  nn::set_num_threads(2);
  CHECK_THROWS_WITH(cosil_run(dir, true, -1), Catch::Contains("written with threads = 1, this process has threads = 2"));
  nn::set_num_threads(1);
  // another method on the same folder: the agent's identity
  {
    using Sac = Learner<Entropy, Discrete<2>, memory::Lstm<8>>;
    const LearnerConfig cfg = resume_config();
    Sac agent(shape_for<test::CueEnv>(cfg), cfg, 7);
    CheckpointReader r = CheckpointReader::read(dir / "checkpoint.cosil");
    CHECK_THROWS_WITH(agent.read_checkpoint(r), Catch::Contains("a checkpoint of method cosil (cross-entropy)") &&
                                                    Catch::Contains("this agent is method sac (entropy)"));
    using Wide = Learner<CrossEntropy, Discrete<2>, memory::Lstm<16>>;
    Wide wide(shape_for<test::CueEnv>(cfg), cfg, 7);
    CHECK_THROWS_WITH(wide.read_checkpoint(r), Catch::Contains("the network's is"));
    using Double = Learner<CrossEntropy, Discrete<2>, memory::Lstm<8>, double>;
    Double d(shape_for<test::CueEnv>(cfg), cfg, 7);
    CHECK_THROWS_WITH(d.read_checkpoint(r), Catch::Contains("float32") && Catch::Contains("float64"));
  }
  // and the run goes on once asked properly
  CHECK(!cosil_run(dir, true, -1).interrupted);
  fs::remove_all(dir);
}

TEST_CASE("a torn or corrupted checkpoint is refused naming why, and the previous one is used", "[train][resume]") {
  const auto reference = fresh_dir("torn_reference");
  long events = 0;
  REQUIRE(!cosil_run(reference, false, -1, "\"case\": \"refusals\"", &events).interrupted);
  const auto dir = fresh_dir("torn");
  REQUIRE(cosil_run(dir, false, events * 4 / 5).interrupted);  // late enough that a periodic checkpoint came before
  REQUIRE(fs::exists(dir / "checkpoint.prev.cosil"));
  const auto good = io::read_all(dir / "checkpoint.cosil");
  // each damage alone is refused by the reader, naming it
  const auto damaged = [&](auto&& damage) {
    auto b = good;
    damage(b);
    return b;
  };
  const std::vector<std::pair<std::vector<unsigned char>, std::string>> cases = {
      {damaged([](auto& b) { b.resize(b.size() / 2); }), "truncated"},
      {damaged([](auto& b) { b.resize(b.size() - 1); }), "truncated"},
      {damaged([](auto& b) { b[b.size() / 2] ^= 0x04; }), "is corrupt (checksum mismatch)"},
      {damaged([](auto& b) { b[b.size() - 2] ^= 0x01; }), "checksum mismatch"},
      {damaged([](auto& b) { b[0] = 'X'; }), "not a cosil checkpoint"},
      {damaged([](auto& b) { b.push_back(0); }), "unexpected bytes"},
      {damaged([](auto& b) { b.clear(); }), "truncated"},
  };
  for (const auto& [bytes, why] : cases) CHECK_THROWS_WITH(CheckpointReader(bytes, "ckpt"), Catch::Contains(why));
  // a torn checkpoint.cosil: resume says so and continues from checkpoint.prev.cosil, to the same results
  io::write_atomically(dir / "checkpoint.cosil", cases[0].first);
  {
    const LearnerConfig cfg = resume_config();
    Cosil agent(shape_for<test::CueEnv>(cfg), cfg, 7);
    test::CueEnv env, eval_env;
    TrainConfig t = resume_train(dir);
    t.resume = true;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, t, "\"case\": \"refusals\"");
    const std::string note = trainer.restore();
    CHECK_THAT(note, Catch::Contains("from checkpoint.prev.cosil") && Catch::Contains("truncated"));
    CHECK(!trainer.run().interrupted);
  }
  require_same_results(reference, dir);
  // both unusable: refused, naming both
  fs::remove(dir / "checkpoint.prev.cosil");
  io::write_atomically(dir / "checkpoint.cosil", cases[2].first);
  CHECK_THROWS_WITH(cosil_run(dir, true, -1), Catch::Contains("cannot resume") && Catch::Contains("checksum mismatch") &&
                                                  Catch::Contains("no checkpoint"));
  fs::remove_all(dir);
  fs::remove_all(reference);
}

TEST_CASE("resuming a finished run changes nothing", "[train][resume]") {
  const auto dir = fresh_dir("finished");
  const TrainResult first = cosil_run(dir, false, -1);
  const auto policy = io::read_all(dir / "policy.cosil"), summary = io::read_all(dir / "summary.json");
  const TrainResult again = cosil_run(dir, true, -1);
  CHECK(again.env_steps == first.env_steps);
  CHECK(again.updates == first.updates);
  CHECK(again.evaluations.size() == first.evaluations.size());
  CHECK(io::read_all(dir / "policy.cosil") == policy);
  CHECK(io::read_all(dir / "summary.json") == summary);
  fs::remove_all(dir);
}

TEST_CASE("the checkpoint file refuses malformed sections", "[train][resume][checkpoint]") {
  CheckpointWriter w;
  w.section("a").put_le<std::uint32_t>(7);
  w.section("b").put_text("hello");
  CHECK_THROWS_WITH(w.section("a"), Catch::Contains("is written twice"));
  const auto bytes = w.encode();
  const CheckpointReader r(bytes, "test");
  CHECK(r.names() == std::vector<std::string>{"a", "b"});
  auto a = r.section("a");
  CHECK(a.get_le<std::uint32_t>() == 7);
  a.expect_end();
  auto b = r.section("b");
  CHECK_THROWS_WITH(b.get_le<std::uint64_t>() + b.get_le<std::uint64_t>(), Catch::Contains("truncated"));
  CHECK_THROWS_WITH(r.section("c"), Catch::Contains("no section 'c'"));
  auto c = r.section("b");
  CHECK_THROWS_WITH(c.get_text(3), Catch::Contains("a string of 5 bytes"));
  auto d = r.section("a");
  CHECK_THROWS_WITH(d.get_count(1, "items"), Catch::Contains("truncated"));
  // a policy file is not a checkpoint, and says what it is
  const std::vector<unsigned char> par = {'C', 'O', 'S', 'I', 'L', 'P', 'A', 'R', 1, 0, 0, 0};
  CHECK_THROWS_WITH(CheckpointReader(par, "p"), Catch::Contains("a parameter file"));
}

namespace {
void busy_wait(double seconds) {
  const auto until = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < until) {
  }
}
/// An agent whose update, and an environment whose step, take a known extra time: the loop's breakdown must put it
/// in their parts.
template <class A>
struct SlowUpdate : A {
  using A::A;
  Statistics update(const EpisodeBatch<typename A::Scalar>& b) {
    busy_wait(0.002);
    return A::update(b);
  }
};
struct SlowStepEnv : test::HiddenGoalEnv {
  Step<ObservationSpace::Observation> step(const ActionSpace::Action& a) {
    busy_wait(0.0002);
    return test::HiddenGoalEnv::step(a);
  }
};
}  // namespace

TEST_CASE("the loop's wall time by part: what each part times lands in it, and the parts divide the process's time", "[train]") {
  const LearnerConfig cfg = resume_config();
  SlowUpdate<Learner<SquaredDistance, Box<1>, memory::Lstm<8>>> agent(shape_for<SlowStepEnv>(cfg), cfg, 7);
  SlowStepEnv env, eval_env;
  const auto dir = fresh_dir("time_by_part");
  TrainConfig t = resume_train(dir);
  Trainer trainer(agent, env, eval_env, &goal_expert, t, "\"case\": \"time\"");
  const TrainResult r = trainer.run();
  REQUIRE(r.stopped.empty());
  const TimeBreakdown& p = r.time;
  for (const double part : {p.acting, p.environment, p.expert, p.replay, p.update, p.evaluation, p.saving}) CHECK(part >= 0);
  CHECK(p.update >= 0.002 * static_cast<double>(r.updates));
  CHECK(p.environment >= 0.0002 * static_cast<double>(r.env_steps));  // the evaluation's steps are in `evaluation`
  CHECK(p.evaluation >= 0.0002 * static_cast<double>(r.evaluations.size()));
  CHECK(p.acting > 0);
  CHECK(p.saving > 0);  // progress.csv and the checkpoints
  CHECK(p.sum() <= p.process);
  CHECK(p.process <= r.wall_seconds + 1e-9);
  CHECK(r.collection_seconds >= p.environment);
  // the processor clock: the busy waits spin, so at least their time is CPU time; one thread cannot use more than
  // the wall time (std::clock ticks in microseconds)
  CHECK(r.cpu_seconds >= 0.9 * (0.002 * static_cast<double>(r.updates)));
  CHECK(r.cpu_seconds <= r.wall_seconds * nn::num_threads() + 0.01);
  // summary.json holds them on one line (the resume comparisons drop it with the other clock lines)
  const std::string summary = text_of(dir / "summary.json");
  const auto line_start = summary.find("\"wall_seconds_by_part\": {\"acting\": ");
  REQUIRE(line_start != std::string::npos);
  const std::string line = summary.substr(line_start, summary.find('\n', line_start) - line_start);
  for (const char* key : {"environment", "expert", "replay", "update", "evaluation", "saving", "other"})
    CHECK(line.find(std::string("\"") + key + "\": ") != std::string::npos);
  fs::remove_all(dir);
}

TEST_CASE("the CPU time continues across a resume, and is unknown (null) after a checkpoint that did not record it", "[train][resume]") {
  const long events = cosil_events();
  const auto dir = fresh_dir("cpu_clock");
  const TrainResult first = cosil_run(dir, false, events / 2);
  REQUIRE(first.interrupted);
  REQUIRE(first.cpu_seconds > 0);
  // the interrupted run's checkpoint holds its CPU time so far; the resumed run adds its own
  const CheckpointReader r = CheckpointReader::read(dir / "checkpoint.cosil");
  REQUIRE(r.has("train.cpu"));
  io::Reader cpu = r.section("train.cpu");
  const double stored = cpu.get_f64();
  CHECK(stored > 0);
  CHECK(stored <= first.cpu_seconds + 1e-9);
  const auto copy = fresh_dir("cpu_clock_old");
  fs::copy(dir, copy, fs::copy_options::recursive);
  const TrainResult finished = cosil_run(dir, true, -1);
  REQUIRE(!finished.interrupted);
  CHECK(finished.cpu_seconds > stored);
  CHECK(text_of(dir / "summary.json").find("\"cpu_seconds\": null") == std::string::npos);
  // the same checkpoint without its train.cpu section, as a build before it wrote: resumes, the CPU time is unknown
  CheckpointWriter w;
  for (const std::string& name : r.names()) {
    if (name == "train.cpu") continue;
    const io::Reader section = r.section(name);
    w.section(name).put(section.data.data(), section.data.size());
  }
  for (const char* name : {"checkpoint.cosil", "checkpoint.prev.cosil"}) fs::remove(copy / name);
  io::write_atomically(copy / "checkpoint.cosil", w.encode());
  const TrainResult old = cosil_run(copy, true, -1);
  REQUIRE(!old.interrupted);
  CHECK(std::isnan(old.cpu_seconds));
  CHECK(text_of(copy / "summary.json").find("\"cpu_seconds\": null") != std::string::npos);
  fs::remove_all(dir);
  fs::remove_all(copy);
}
