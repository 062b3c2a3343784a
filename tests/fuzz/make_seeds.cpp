// Writes the valid seed files of the fuzz targets (tests/fuzz/targets.hpp) into DIR/NAME/: a policy of each
// composition the parameter target reads, checkpoints of a short run of the checkpoint target's composition
// (in the middle of the run and at its end), and a run.cfg of the program. scripts/fuzz.sh starts from them;
// they are also the first files of the committed regression corpus.   cosil-fuzz-seeds DIR
#include <cstdio>
#include <filesystem>
#include <string>

#include "fuzz/targets.hpp"

int main(int argc, char** argv) {
  using namespace cosil;
  if (argc != 2) {
    std::fprintf(stderr, "usage: cosil-fuzz-seeds DIR\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  for (const char* t : fuzz::target_names) std::filesystem::create_directories(dir / t);
  try {
    nn::set_num_threads(1);
    // a checkpoint in the middle of the run (interrupted after its 4th iteration's checkpoint) and at its end
    const auto run = fuzz::scratch() / "seed_run";
    std::filesystem::remove_all(run);
    fuzz::Agent agent = fuzz::Agent::for_env<fuzz::Env>(fuzz::agent_config(), 0);
    fuzz::Env env, eval_env;
    Trainer trainer(agent, env, eval_env, &test::cue_expert, fuzz::train_config(run), fuzz::run_description);
    trainer.run();
    std::filesystem::copy_file(run / "checkpoint.cosil", dir / "checkpoint" / "end.cosil", std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(run / "checkpoint.prev.cosil", dir / "checkpoint" / "middle.cosil",
                               std::filesystem::copy_options::overwrite_existing);
    std::filesystem::copy_file(run / "policy.cosil", dir / "parameters" / "recurrent.cosil", std::filesystem::copy_options::overwrite_existing);
    Learner<SquaredDistance, Box<1>, memory::None> markovian(ObservationShape::of<ObservationSpace<float, 2>>(), fuzz::agent_config(), 0);
    markovian.save_policy(dir / "parameters" / "markovian.cosil");
    // a run.cfg as the program writes it
    app::RunOptions o;
    o.domain = "car-flag";
    o.train.out = fuzz::scratch() / "seed_cfg";
    std::filesystem::create_directories(o.train.out);
    app::write_run_config(o);
    std::filesystem::copy_file(o.train.out / "run.cfg", dir / "run_config" / "run.cfg", std::filesystem::copy_options::overwrite_existing);
    std::filesystem::remove_all(fuzz::scratch());
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cosil-fuzz-seeds: %s\n", e.what());
    return 1;
  }
  std::printf("seeds written to %s\n", dir.string().c_str());
  return 0;
}
