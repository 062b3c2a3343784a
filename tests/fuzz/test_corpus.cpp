// The fuzz targets' regression corpus, replayed in the default tests (docs/reliability.md §3): every file of
// tests/fuzz/corpus/NAME/ — the seeds and the inputs libFuzzer kept for new coverage (scripts/fuzz.sh) — goes
// through its reader, which may refuse it but must not crash (ASan and UBSan watch in CI's second stage). Then a
// deterministic mutation sweep of the seeds: every truncation and single-byte changes spread over each file.
// This binary is built with COSIL_FUZZING, as the fuzzers are: checksums do not stop the mutations.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include "fuzz/targets.hpp"

using namespace cosil;
namespace fs = std::filesystem;

#ifndef COSIL_FUZZ_CORPUS_DIR
#error "COSIL_FUZZ_CORPUS_DIR: the folder of tests/fuzz/corpus"
#endif

namespace {
std::vector<fs::path> corpus(const std::string& target) {
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(fs::path(COSIL_FUZZ_CORPUS_DIR) / target))
    if (e.is_regular_file()) files.push_back(e.path());
  std::sort(files.begin(), files.end());
  return files;
}
void feed(const std::string& target, const std::vector<unsigned char>& bytes) {
  fuzz::run_target(target, bytes.data(), bytes.size());
}
}  // namespace

static_assert(!io::verify_checksums, "the corpus replay is built with COSIL_FUZZING, as the fuzzers are");

TEST_CASE("the fuzz targets' regression corpus replays without a crash", "[fuzz]") {
  nn::set_num_threads(1);
  for (const char* target : fuzz::target_names) {
    const auto files = corpus(target);
    INFO(target);
    CHECK(files.size() >= 1);
    for (const auto& f : files) {
      INFO(f.string());
      feed(target, io::read_all(f));
    }
  }
}

TEST_CASE("the seeds are valid inputs: each reader accepts them", "[fuzz]") {
  nn::set_num_threads(1);
  const auto dir = fs::path(COSIL_FUZZ_CORPUS_DIR);
  // a seed that its reader refuses would make the fuzzer explore only refusals
  CHECK_NOTHROW(fuzz::RecurrentPolicy::load<fuzz::Env::ObservationSpace>(dir / "parameters" / "recurrent.cosil"));
  CHECK_NOTHROW(fuzz::MarkovianPolicy::load<ObservationSpace<float, 2>>(dir / "parameters" / "markovian.cosil"));
  for (const char* name : {"middle.cosil", "end.cosil"}) {
    const auto run = fuzz::scratch() / "seed_check";
    fs::create_directories(run);
    fs::copy_file(dir / "checkpoint" / name, run / "checkpoint.cosil", fs::copy_options::overwrite_existing);
    fuzz::Agent agent = fuzz::Agent::for_env<fuzz::Env>(fuzz::agent_config(), 0);
    fuzz::Env env, eval_env;
    TrainConfig t = fuzz::train_config(run);
    t.resume = true;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, t, fuzz::run_description);
    INFO(name);
    CHECK_THAT(trainer.restore(), Catch::Contains("from checkpoint.cosil"));
    fs::remove_all(run);
  }
  CHECK_NOTHROW(app::read_run_config(dir / "run_config"));
#if COSIL_HAVE_TOMLPLUSPLUS
  CHECK(app::Sweep::read(dir / "sweep_file" / "main-car-flag.toml", fuzz::sweep_context(), 1.0).cells.size() == 32);
#endif
}

TEST_CASE("a mutation sweep of the seeds: every truncation, and byte changes across each file", "[fuzz]") {
  nn::set_num_threads(1);
  long inputs = 0;
  for (const char* target : fuzz::target_names) {
    for (const auto& f : corpus(target)) {
      if (!f.has_extension()) continue;  // libFuzzer's files (hash names, no extension): replayed above; the seeds have one
      const auto seed = io::read_all(f);
      INFO(f.string());
      const std::size_t step = std::max<std::size_t>(1, seed.size() / 600);
      for (std::size_t n = 0; n < seed.size(); n += step, ++inputs) feed(target, {seed.begin(), seed.begin() + static_cast<long>(n)});
      for (std::size_t i = 0; i < seed.size(); i += step) {
        for (const unsigned char value : {0x00, 0xff, 0x80}) {
          auto m = seed;
          m[i] = value == m[i] ? static_cast<unsigned char>(value ^ 0x01) : value;
          feed(target, m);
          ++inputs;
        }
      }
    }
  }
  CHECK(inputs > 3000);
  fs::remove_all(fuzz::scratch());
}
