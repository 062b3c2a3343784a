// `cosil sweep FILE`: an experiment as one command. A sweep file (TOML, read with Debian's toml++) names a grid of
// `cosil train` options; the sweep expands it into cells with stable ids, runs them on a local pool (one process
// per cell, pinned to its own cores) and can be stopped and run again: a finished cell is skipped, an unfinished one
// continues with `cosil train --resume` (bit for bit), one that never checkpointed starts again. Its results are
// one run folder per cell in the sweep's folder, which `cosil summarize` and `cosil plot` read. On a cluster,
// `--slurm` submits the unfinished cells as one Slurm job array whose tasks run their cells with this same code
// (`cosil sweep COPY --cells LIST`), packed several per task when the array would exceed MaxArraySize.
//
//   name = "car-flag-short"        # the sweep's folder: runs/sweeps/NAME (default: the file's name)
//   [budget]
//   env_steps = 8000               # every cell's budget; --budget-scale S multiplies it
//   [fixed]                        # options of every cell: any `cosil train` option, with underscores
//   updates_per_step = 0.25
//   [grid]                         # one list per swept option; the cells are the product of the lists
//   domain = ["car-flag"]
//   method = ["cosil", "sac"]
//   seed = [0, 1, 2, 3]
//
// Several products, joined, are written [[grid]] (an ablation's arms: adaptive α, and fixed α at four values).
// The order of the cells: domain, method, then the other grid keys by name, seed last; the id of a cell is made of
// its grid values ("car-flag_cosil_seed-0"), so it is the same on every machine and in every run of the sweep.
// Why TOML: typed values (a number is not a string), lists, comments and line numbers in errors, read by a
// well-kept header library instead of a parser of our own.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

namespace cosil::app {

/// What the sweep needs from the program: the options `cosil train` takes, checks of a domain and a method name
/// (each throws naming the bad name), and the program itself (each cell is `cosil train ...`).
struct SweepContext {
  std::map<std::string, std::string> train_options;  // flag (with dashes) → help
  std::function<void(const std::string&)> check_domain, check_method;
  std::function<void(const std::string& domain, const std::string& method)> check_cell;  // the method fits the domain
  std::filesystem::path program;
};

/// One cell: its index, id and `cosil train` options (flag → value, without --out and --threads).
struct SweepCell {
  int index = 0;
  std::string id;
  std::vector<std::pair<std::string, std::string>> options;
};

/// A sweep file, read and expanded; every error names the file, the line and the key.
struct Sweep {
  std::string name;
  std::vector<SweepCell> cells;
  static Sweep read(const std::filesystem::path& file, const SweepContext& context, double budget_scale);
};

/// cosil sweep FILE [--out DIR] [--jobs N] [--threads-per-run T] [--budget-scale S] [--cells LIST] [--list] [--status]
///                  [--no-pin] [--slurm [--partition P --time T --cpus-per-task C --max-parallel K ...] [--dry-run]]
int sweep_command(int argc, char** argv, const SweepContext& context);

}  // namespace cosil::app
