// The fuzz targets (docs/reliability.md §3): cosil's readers of untrusted files, each fed arbitrary bytes. A
// reader may refuse its input — with cosil::IoError or cosil::Error naming why — but must never crash, hang,
// read out of bounds or allocate without bound. Built three ways: as libFuzzer harnesses with clang-14
// (scripts/fuzz.sh, tests/fuzz/fuzz_main.cpp), as the replay of the regression corpus in the default tests
// (tests/fuzz/test_corpus.cpp), and as the program that writes the valid seed files (tests/fuzz/make_seeds.cpp).
// With COSIL_FUZZING the readers compute checksums but do not refuse a mismatch, so that mutations reach the
// decoders behind them.
#pragma once

#include <cstddef>
#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <new>
#include <string>
#include <string_view>
#include <unistd.h>
#include <vector>

#include "app.hpp"    // the program's run.cfg reader (apps/cosil/app.hpp)
#include "sweep.hpp"  // the sweep-file reader (apps/cosil/sweep.cpp, linked with toml++ where it is found)
#include "core/toy_envs.hpp"
#include "cosil/core/io.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/trainer.hpp"

namespace cosil::fuzz {

/// The compositions the targets read into: a recurrent discrete policy and checkpoint (COSIL on the cue task),
/// and a Markovian continuous policy.
using Agent = Learner<CrossEntropy, Discrete<2>, memory::Lstm<8>>;
using Env = test::CueEnv;
using RecurrentPolicy = Policy<Discrete<2>, memory::Lstm<8>>;
using MarkovianPolicy = Policy<Box<1>, memory::None>;

inline LearnerConfig agent_config() {
  LearnerConfig c;
  c.mlp_hidden = 8;
  c.observation_embedding = 4;
  c.action_embedding = 4;
  return c;
}
inline TrainConfig train_config(const std::filesystem::path& out) {
  TrainConfig t;
  t.warmup_episodes = 3;
  t.iterations = 6;
  t.batch_episodes = 4;
  t.eval_interval = 2;
  t.eval_episodes = 2;
  t.checkpoint_every = 2;
  t.replay_capacity = 1000;
  t.progress_line = false;
  t.out = out;
  return t;
}
inline constexpr const char* run_description = "\"fuzz\": true";

/// A scratch folder of this process, for the readers that take a folder.
inline const std::filesystem::path& scratch() {
  static const std::filesystem::path dir = [] {
    const auto base = std::filesystem::exists("/dev/shm") ? std::filesystem::path("/dev/shm") : std::filesystem::temp_directory_path();
    const auto d = base / ("cosil_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}
inline void put_file(const std::filesystem::path& path, const std::uint8_t* data, std::size_t size) {
  io::write_atomically(path, std::vector<unsigned char>(data, data + size));
}

/// Runs `read`; the refusals a reader may answer with are caught, anything else escapes (and the fuzzer
/// reports it). bad_alloc escapes too: an allocation that fails is an allocation without bound.
template <class F>
void refusals_allowed(F&& read) {
  try {
    read();
  } catch (const IoError&) {
  } catch (const Error&) {
  }
}

/// A parameter file (policy.cosil), loaded by cosil::Policy: the reader that builds a network from the file's shapes.
inline void parameters(const std::uint8_t* data, std::size_t size) {
  const std::span<const unsigned char> bytes(data, size);
  refusals_allowed([&] { RecurrentPolicy::load<Env::ObservationSpace>(bytes, "policy.cosil"); });
  refusals_allowed([&] { MarkovianPolicy::load<ObservationSpace<float, 2>>(bytes, "policy.cosil"); });
}

/// A checkpoint, resumed by the training loop (every section: the agent's, the schedule, the rows, the replay).
inline void checkpoint(const std::uint8_t* data, std::size_t size) {
  const auto dir = scratch() / "run";
  std::filesystem::create_directories(dir);
  std::filesystem::remove(dir / "checkpoint.prev.cosil");
  put_file(dir / "checkpoint.cosil", data, size);
  refusals_allowed([&] {
    Agent agent = Agent::for_env<Env>(agent_config(), 0);
    Env env, eval_env;
    TrainConfig t = train_config(dir);
    t.resume = true;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, t, run_description);
    trainer.restore();
  });
}

/// A run.cfg, read by the program (cosil eval, cosil train --resume).
inline void run_config(const std::uint8_t* data, std::size_t size) {
  const auto dir = scratch() / "cfg";
  std::filesystem::create_directories(dir);
  put_file(dir / "run.cfg", data, size);
  refusals_allowed([&] { app::read_run_config(dir); });
}

#if COSIL_HAVE_TOMLPLUSPLUS
/// The program's context for a sweep file: the options of cosil train (every configuration field), the domains
/// and methods of the tables.
inline const app::SweepContext& sweep_context() {
  static const app::SweepContext context = [] {
    app::SweepContext c;
    app::RunOptions o;
    const auto add = [&](const char* name, const auto&, const char* help) {
      std::string flag = name;
      std::replace(flag.begin(), flag.end(), '_', '-');
      c.train_options[flag] = help;
    };
    visit_fields(o, add);
    visit_fields(o.learner, add);
    visit_fields(o.train, add);
    c.check_domain = [](const std::string& d) {
      for (const char* known : {"car-flag", "minigrid-memory", "minigrid-crossing", "bumps-1d", "bumps-2d", "lunarlander-p", "lunarlander-v"})
        if (d == known) return;
      throw Error("--domain = '" + d + "': unknown domain");
    };
    c.check_method = [](const std::string& m) { find_method(m); };
    c.program = "/bin/false";
    return c;
  }();
  return context;
}

/// A sweep file, expanded into its cells by `cosil sweep` (--list: nothing runs).
inline void sweep_file(const std::uint8_t* data, std::size_t size) {
  const auto file = scratch() / "sweep.toml";
  put_file(file, data, size);
  refusals_allowed([&] { app::Sweep::read(file, sweep_context(), 1.0); });
}
#endif

/// The targets by name, as scripts/fuzz.sh and the corpus folders (tests/fuzz/corpus/NAME) call them.
inline void run_target(std::string_view name, const std::uint8_t* data, std::size_t size) {
  if (name == "parameters") parameters(data, size);
  else if (name == "checkpoint") checkpoint(data, size);
  else if (name == "run_config") run_config(data, size);
#if COSIL_HAVE_TOMLPLUSPLUS
  else if (name == "sweep_file") sweep_file(data, size);
#endif
  else throw Error("no fuzz target '" + std::string(name) + "' in this build");
}
#if COSIL_HAVE_TOMLPLUSPLUS
inline constexpr const char* target_names[] = {"parameters", "checkpoint", "run_config", "sweep_file"};
#else
inline constexpr const char* target_names[] = {"parameters", "checkpoint", "run_config"};
#endif

}  // namespace cosil::fuzz
