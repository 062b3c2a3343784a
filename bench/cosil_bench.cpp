// cosil-bench: timings of cosil's engine, updates and environments; one JSON line per run.
//   cosil-bench sequence [--memory lstm|gru] [--lengths full|mix] [--threads N] ...
//   cosil-bench gemm [--kernel eigen|cosil|both] [--shape car-flag|MxNxK[ta][tb]]
//   cosil-bench env --domain NAME [--steps N]
//   cosil-bench rollout --domain car-flag|minigrid-memory [--method ppo|cosil] --envs N [--episodes B] [--rollouts R]
//   cosil-bench train --domain NAME --method M --env-steps N [--updates-per-step R] [--threads T]
// See docs/performance.md for the figures and the commands that produced them.
#include <cstdio>
#include <cstring>
#include <exception>
#include <string>

#include "cosil/core/error.hpp"

namespace cosil::bench {
int sequence_main(int argc, char** argv);
int peak_main(int argc, char** argv);
int update_main(int argc, char** argv);
int env_main(int argc, char** argv);
int rollout_main(int argc, char** argv);
int train_main(int argc, char** argv);
int gemm_main(int argc, char** argv);
}

int main(int argc, char** argv) {
  const char* usage =
      "usage: cosil-bench <command> [options]   (cosil-bench <command> --help for its options)\n"
      "commands:\n"
      "  sequence   forward + backward of the recurrent memory model (vs torch_sequence_model.py)\n"
      "  update     one full COSIL / recurrent-SAC update (vs torch_cosil_update.py)\n"
      "  peak       the machine's measured float FMA throughput\n"
      "  gemm       the update's matrix products on Eigen's kernel and on cosil's, side by side\n"
      "  env        environment steps per second with the state expert acting\n"
      "  rollout    collection steps per second with N environments stepped together (PPO or COSIL)\n"
      "  train      a short run of `cosil train`: env steps/s, updates/s and where the time went\n";
  if (argc < 2 || !std::strcmp(argv[1], "--help") || !std::strcmp(argv[1], "-h")) {
    std::printf("%s", usage);
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string command = argv[1];
    if (command == "sequence") return cosil::bench::sequence_main(argc, argv);
    if (command == "peak") return cosil::bench::peak_main(argc, argv);
    if (command == "gemm") return cosil::bench::gemm_main(argc, argv);
    if (command == "update") return cosil::bench::update_main(argc, argv);
    if (command == "env") return cosil::bench::env_main(argc, argv);
    if (command == "rollout") return cosil::bench::rollout_main(argc, argv);
    if (command == "train") return cosil::bench::train_main(argc, argv);
    std::fprintf(stderr, "cosil-bench: unknown command '%s'\n%s", argv[1], usage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cosil-bench: %s\n", e.what());
    return 2;
  }
}
