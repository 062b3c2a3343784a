// cosil-bench train: the whole training job as one number (issue #15) — a fixed, deterministic short run of the
// cosil program (`cosil train` on a fresh folder, the domain's defaults and the given flags, seed 0) that reports
// environment steps/s, updates/s and where the wall time went: the training loop's own breakdown
// (summary.json "wall_seconds_by_part": acting, environment, expert, replay, update, evaluation, saving, other).
// Every change to the engine is then measured end to end, not only per kernel.
#include <fcntl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "bench_common.hpp"


namespace cosil::bench {
#ifdef COSIL_PROGRAM
namespace {
/// The value of the top-level `"key": VALUE` of summary.json, verbatim (the program writes each top-level key on a
/// line of its own, indented by two spaces; the nested configurations' keys are on other lines).
std::string summary_value(const std::string& summary, const std::string& key) {
  std::istringstream in(summary);
  std::string line;
  const std::string head = "  \"" + key + "\": ";
  while (std::getline(in, line)) {
    if (line.rfind(head, 0) != 0) continue;
    std::string v = line.substr(head.size());
    if (!v.empty() && v.back() == ',') v.pop_back();
    return v;
  }
  throw Error("summary.json has no " + key + " (a program of another version?)");
}

double child_cpu_seconds() {
  rusage u{};
  getrusage(RUSAGE_CHILDREN, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) + 1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}
}  // namespace
#endif

int train_main(int argc, char** argv) {
#ifndef COSIL_PROGRAM
  (void)argc;
  (void)argv;
  throw Error("cosil-bench train runs the cosil program, which this build does not have (COSIL_BUILD_PROGRAMS=OFF)");
#else
  const Options opt(argc, argv, 2,
                    {{"domain", "car-flag"}, {"method", "cosil"}, {"env-steps", "2000"}, {"updates-per-step", "domain"},
                     {"threads", "1"}, {"seed", "0"}, {"batch", "domain"}, {"precision", "fp32"}, {"keep", "no"}});
  if (opt.help()) {
    std::printf("cosil-bench train: a short `cosil train` run (%s) — env steps/s, updates/s and the loop's time by part\n"
                "  --updates-per-step / --batch: 'domain' keeps the domain's default; --keep yes keeps the run folder\n%s",
                COSIL_PROGRAM, opt.usage().c_str());
    return 0;
  }
  const int steps = opt.integer("env-steps", 1, 100000000), threads = opt.integer("threads", 1, 256);
  const std::string precision = opt.choice("precision", {"fp32", "bf16"});
  const auto out = std::filesystem::temp_directory_path() / ("cosil-bench-train-" + std::to_string(::getpid()));
  std::vector<std::string> args = {COSIL_PROGRAM, "train", "--domain", opt.str("domain"), "--method", opt.str("method"),
                                   "--env-steps", std::to_string(steps), "--threads", std::to_string(threads),
                                   "--seed", opt.str("seed"), "--precision", precision, "--out", out.string(), "--overwrite"};
  if (opt.str("updates-per-step") != "domain") args.insert(args.end(), {"--updates-per-step", opt.str("updates-per-step")});
  if (opt.str("batch") != "domain") args.insert(args.end(), {"--batch", opt.str("batch")});
  std::vector<char*> cargv;
  for (auto& a : args) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  std::fflush(stdout);
  const CpuSample before = CpuSample::take();
  const double child_before = child_cpu_seconds(), t0 = now_seconds();
  const pid_t pid = ::fork();
  if (pid < 0) throw Error("cosil-bench train: fork failed");
  if (pid == 0) {
    const int devnull = ::open("/dev/null", O_WRONLY);  // the program's report is not the bench's output (its
    if (devnull >= 0) ::dup2(devnull, STDOUT_FILENO);    // errors, on stderr, are shown)
    ::execv(cargv[0], cargv.data());
    std::_Exit(127);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  const double wall = now_seconds() - t0;
  const CpuSample after = CpuSample::take();
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::error_code ec;
    std::filesystem::remove_all(out, ec);
    throw Error("cosil-bench train: `cosil train` failed (status " + std::to_string(status) + "); run it by hand: " + COSIL_PROGRAM +
                " train --domain " + opt.str("domain") + " --method " + opt.str("method"));
  }
  std::ifstream in(out / "summary.json");
  const std::string summary((std::istreambuf_iterator<char>(in)), {});
  // other processes' load: the machine's busy time less this process's and the run's
  const double hz = static_cast<double>(sysconf(_SC_CLK_TCK)), cpus = static_cast<double>(sysconf(_SC_NPROCESSORS_ONLN));
  const double mine = static_cast<double>(after.self - before.self) / hz + (child_cpu_seconds() - child_before);
  const double load = std::max(0.0, (static_cast<double>(after.machine_busy - before.machine_busy) / hz - mine) / (cpus * wall));
  JsonLine j;
  j.field("bench", "train").field("domain", opt.str("domain")).field("method", opt.str("method")).field("threads", threads)
      .field("precision", precision)
      .raw("env_steps", summary_value(summary, "env_steps")).raw("updates", summary_value(summary, "updates"))
      .raw("episodes", summary_value(summary, "episodes")).raw("wall_seconds", summary_value(summary, "wall_seconds"))
      .raw("env_steps_per_second", summary_value(summary, "env_steps_per_second"))
      .raw("updates_per_second", summary_value(summary, "updates_per_second"))
      .raw("wall_seconds_by_part", summary_value(summary, "wall_seconds_by_part"))
      .field("process_seconds", wall).field("other_load", load).raw("build_flags", summary_value(summary, "build_flags"));
  std::printf("%s\n", j.str().c_str());
  if (opt.str("keep") == "yes") std::fprintf(stderr, "run folder kept: %s\n", out.c_str());
  else std::filesystem::remove_all(out);
  return 0;
#endif
}

}  // namespace cosil::bench
