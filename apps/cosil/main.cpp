// cosil — train COSIL and its baselines on the paper's domains, and evaluate saved runs.
//
//   cosil train --domain car-flag --method cosil --seed 0 --out runs/car-flag-cosil-0
//   cosil eval --run runs/car-flag-cosil-0
//   cosil methods | cosil domains
#include <cmath>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app.hpp"
#include "options.hpp"
#include "plot.hpp"
#include "runs.hpp"
#include "sweep.hpp"

namespace cosil::app {
DomainEntry car_flag_entry();
DomainEntry minigrid_memory_entry();
DomainEntry minigrid_crossing_entry();
#if COSIL_HAVE_BOX2D
DomainEntry lunarlander_p_entry();
DomainEntry lunarlander_v_entry();
#endif
#if COSIL_HAVE_BULLET
DomainEntry block_picking_entry();
DomainEntry block_picking_sim2real_entry();
#endif
#if COSIL_HAVE_MUJOCO
DomainEntry bumps_1d_entry();
DomainEntry bumps_2d_entry();
DomainEntry bumps_2d_penalty_entry();
#endif

namespace {

std::vector<DomainEntry> registry() {
  std::vector<DomainEntry> r{car_flag_entry(), minigrid_memory_entry(), minigrid_crossing_entry()};
#if COSIL_HAVE_MUJOCO
  r.push_back(bumps_1d_entry());
  r.push_back(bumps_2d_entry());
  r.push_back(bumps_2d_penalty_entry());
#endif
#if COSIL_HAVE_BULLET
  r.push_back(block_picking_entry());
  r.push_back(block_picking_sim2real_entry());
#endif
#if COSIL_HAVE_BOX2D
  r.push_back(lunarlander_p_entry());
  r.push_back(lunarlander_v_entry());
#endif
  return r;
}

// Domains of the paper that this build cannot run, and why: an adapter whose Debian package was not found when
// the program was configured (reconfigure after installing it), or a domain the library does not have yet.
const std::map<std::string, std::string>& unavailable() {
  static const std::map<std::string, std::string> m{
#if !COSIL_HAVE_MUJOCO
      {"bumps-1d", "needs the MuJoCo adapter, which is off in this build (install libmujoco-dev and libqhull-dev, then reconfigure)"},
      {"bumps-2d", "needs the MuJoCo adapter, which is off in this build (install libmujoco-dev and libqhull-dev, then reconfigure)"},
      {"bumps-2d-penalty", "needs the MuJoCo adapter, which is off in this build (install libmujoco-dev and libqhull-dev, then reconfigure)"},
#endif
#if !COSIL_HAVE_BOX2D
      {"lunarlander-p", "needs the Box2D adapter, which is off in this build (install libbox2d-dev, then reconfigure)"},
      {"lunarlander-v", "needs the Box2D adapter, which is off in this build (install libbox2d-dev, then reconfigure)"},
#endif
#if !COSIL_HAVE_BULLET
      {"block-picking", "needs the Bullet adapter, which is off in this build (install libbullet-dev, then reconfigure)"},
      {"block-picking-sim2real", "needs the Bullet adapter, which is off in this build (install libbullet-dev, then reconfigure)"},
#endif
  };
  return m;
}

std::string domain_names() {
  std::string s;
  for (const auto& e : registry()) s += (s.empty() ? "" : "|") + e.info.name;
  return s;
}

const DomainEntry& find_domain(const std::string& name) {
  static const auto entries = registry();
  for (const auto& e : entries)
    if (e.info.name == name) return e;
  auto it = unavailable().find(name);
  if (it != unavailable().end()) throw Error("--domain " + name + ": " + it->second);
  throw Error("--domain = '" + name + "': unknown domain (available: " + domain_names() + ")");
}

// `--flag` of a configuration field: its name with dashes.
std::string flag_of(const char* field) {
  std::string f = field;
  for (auto& c : f)
    if (c == '_') c = '-';
  return f;
}

/// Every option `cosil train` accepts: the program's fields, the learner's and the trainer's (generated from
/// visit_fields), three conveniences: --lr (actor and critic), --batch (batch-episodes), --alpha MODE, and the
/// flag --overwrite.
std::map<std::string, std::string> train_options(RunOptions& o) {
  std::map<std::string, std::string> allowed;
  auto add = [&](const char* name, const auto&, const char* help) { allowed[flag_of(name)] = help; };
  visit_fields(o, add);
  visit_fields(o.learner, add);
  visit_fields(o.train, add);
  allowed["lr"] = "learning rate of actor and critic (sets actor-lr and critic-lr)";
  allowed["batch"] = "the same as --batch-episodes";
  allowed["alpha"] = "adaptive | fixed:VALUE | linear | exponential (sets alpha-mode and alpha-fixed)";
  allowed["out"] = "run folder (default runs/DOMAIN-METHOD-SEED); refused if it holds a run or another run is writing it";
  allowed["overwrite"] = "(no value) replace the run already in --out";
  allowed["sim2real"] = "(no value) Block-Picking with its sim-to-real noise (the domain block-picking-sim2real)";
  allowed["resume"] = "DIR: continue the run in DIR from its last checkpoint, bit for bit (alone: DIR/run.cfg says the rest)";
  return allowed;
}

std::string train_help() {
  RunOptions o;
  std::string h =
      "usage: cosil train --domain NAME [--method " + method_names() + "] [--memory lstm|gru|none] [options]\n"
      "       cosil train --resume DIR\n"
      "Trains one agent with the domain's paper defaults (docs/algorithms.md section 4) and writes, in --out:\n"
      "progress.csv (one row per evaluation), summary.json, run.cfg, policy.cosil, checkpoint.cosil.\n"
      "Every option below is also a key of run.cfg (with underscores).\noptions:\n";
  for (const auto& [flag, help] : train_options(o)) {
    char line[256];
    std::snprintf(line, sizeof line, "  --%-24s %s\n", flag.c_str(), help.c_str());
    h += line;
  }
  return h;
}

/// Parses `--flag value` into `field` with the run record's strict parser, naming the flag on error.
template <class T>
void set_from(const Args& a, const std::string& flag, T& field) {
  if (!a.has(flag)) return;
  if (record::parse(a.str(flag), field)) return;
  std::string expected = "not a valid value";
  if constexpr (std::is_enum_v<T>) {
    expected = "must be one of ";
    for (const T v : all_values(T{})) expected += std::string(expected.back() == ' ' ? "" : ", ") + to_string(v);
  }
  throw Error("--" + flag + " = '" + a.str(flag) + "': " + expected);
}

/// cosil train --resume DIR: the run's own configuration (DIR/run.cfg) and its checkpoint; nothing else may be
/// changed, since the result must be the one the run would have had uninterrupted.
int resume(const Args& a) {
  for (const auto& k : a.given())
    if (k != "resume")
      throw Error("--" + k + " cannot be given with --resume: a resumed run keeps its configuration (" + a.str("resume") + "/run.cfg)");
  RunOptions o = read_run_config(a.str("resume"));
  o.train.resume = true;
  const DomainEntry& d = find_domain(o.domain);
  nn::set_num_threads(o.threads);
  use_precision(o.precision);
  const RunFolderLock lock(o.train.out);
  return d.train(o);
}

int train(int argc, char** argv) {
  RunOptions o;
  const Args a(argc, argv, 2, train_options(o), {"overwrite", "sim2real"});
  if (a.help()) {
    std::printf("%s", train_help().c_str());
    return 0;
  }
  if (a.has("resume")) return resume(a);
  if (!a.has("domain")) throw Error("--domain is required (available: " + domain_names() + ")");
  std::string domain = a.str("domain");
  if (a.has("sim2real")) {  // the domain with its sim-to-real noise: a domain of its own, so run.cfg records it
    if (domain != "block-picking" && domain != "block-picking-sim2real")
      throw Error("--sim2real: the sim-to-real noise is Block-Picking's (--domain block-picking), not " + domain + "'s");
    domain = "block-picking-sim2real";
  }
  const DomainEntry& d = find_domain(domain);
  // the domain's defaults first, then every flag given
  auto& l = o.learner;
  auto& t = o.train;
  d.info.defaults.apply(l, t);
  if (const MethodLoopDefaults m = apply_method_defaults(a.str("method", o.method), l); m.batch_episodes > 0)
    t.batch_episodes = m.batch_episodes;
  if (a.has("lr")) {
    set_from(a, "lr", l.actor_lr);
    l.critic_lr = l.actor_lr;
  }
  set_from(a, "batch", t.batch_episodes);
  if (a.has("alpha")) {
    const std::string alpha = a.str("alpha");
    if (alpha.rfind("fixed:", 0) == 0) {
      l.alpha_mode = AlphaMode::fixed;
      if (!record::parse(alpha.substr(6), l.alpha_fixed) || l.alpha_fixed < 0)
        throw Error("--alpha = '" + alpha + "': fixed:VALUE needs a number >= 0");
    } else if (!record::parse(alpha, l.alpha_mode) || l.alpha_mode == AlphaMode::fixed) {
      throw Error("--alpha = '" + alpha + "': must be adaptive, fixed:VALUE, linear or exponential");
    }
  }
  auto set = [&](const char* name, auto& field, const char*) { set_from(a, flag_of(name), field); };
  visit_fields(o, set);
  visit_fields(o.learner, set);
  visit_fields(o.train, set);
  o.domain = d.info.name;
  find_method(o.method);
  require_memory(o.memory);
  require_memory_width(o.memory, l.memory_hidden);
  if (o.threads < 1 || o.threads > 256) throw Error("--threads = " + std::to_string(o.threads) + ": must be in [1, 256]");
  t.out = a.str("out", "runs/" + o.domain + "-" + o.method + "-" + std::to_string(t.seed));
  // a rejected value is reported under its flag: "bc_weight = 2: ..." reads "--bc-weight = 2: ..."
  auto as_flags = [&](auto&& validate) {
    try {
      validate();
    } catch (const Error& e) {
      const std::string what = e.what();
      const auto eq = what.find(" = ");
      if (eq == std::string::npos || !a.has(flag_of(what.substr(0, eq).c_str()))) throw;
      throw Error("--" + flag_of(what.substr(0, eq).c_str()) + what.substr(eq));
    }
  };
  as_flags([&] { l.validate(); });
  as_flags([&] { t.validate(); });
  as_flags([&] { use_precision(o.precision); });
  nn::set_num_threads(o.threads);
  // one run per folder: the lock first (a second run on it is refused), then the check for an old run's files
  const RunFolderLock lock(t.out);
  require_fresh_run_folder(t.out, a.has("overwrite"));
  int rc = 0;
  as_flags([&] { rc = d.train(o); });  // the learner's own checks (--divergence-form for its method, ...)
  return rc;
}

int eval(int argc, char** argv) {
  const Args a(argc, argv, 2, {{"run", ""}, {"episodes", ""}, {"seed", ""}, {"threads", ""}, {"envs", ""}, {"sampled", ""}}, {"sampled"});
  if (a.help()) {
    std::printf(
        "usage: cosil eval --run DIR [--episodes K] [--seed S] [--envs N] [--threads T] [--sampled]\n"
        "Plays K deterministic episodes (default: the run's evaluation count) of the run's saved policy (policy.cosil,\n"
        "through cosil::Policy) on fresh environments seeded with S (default: the run's seed + 1); prints one JSON line.\n"
        "--envs N: at most N episodes side by side, one batched forward per step (default 32; 1: one at a time);\n"
        "episode i is the same episode whatever N, up to the rounding of the batched products.\n"
        "--sampled: act with samples of the policy (as the training rollouts do) instead of its deterministic action\n"
        "(argmax, tanh of the mean), each episode from its own stream of S; refused for TD3, whose policy has none.\n");
    return 0;
  }
  if (!a.has("run")) throw Error("--run DIR is required");
  const std::filesystem::path dir = a.str("run");
  RunOptions o = read_run_config(dir);
  const DomainEntry& d = find_domain(o.domain);
  const int episodes = static_cast<int>(a.integer("episodes", o.train.eval_episodes, 1, 10000000));
  o.train.eval_envs = static_cast<int>(a.integer("envs", TrainConfig{}.eval_envs, 1, 4096));
  const auto seed = static_cast<std::uint64_t>(a.integer("seed", static_cast<long>(o.train.seed) + 1, 0, 1L << 40));
  nn::set_num_threads(static_cast<int>(a.integer("threads", 1, 1, 256)));
  use_precision(o.precision);  // the run's: its policy is played as it was trained
  return d.eval(o, dir, episodes, seed, a.has("sampled") ? Acting::sampled : Acting::deterministic);
}

int list_methods() {
  for (const auto& m : methods)
    std::printf("%-8s %s\n%-8s actions: %s%s%s; expert: %s; docs/algorithms.md section %s\n", std::string(m.name).c_str(),
                std::string(m.summary).c_str(), "", m.discrete ? "discrete" : "", m.discrete && m.continuous ? ", " : "",
                m.continuous ? "continuous" : "", m.needs_expert ? "needed (PrivilegedEnv)" : "not used",
                std::string(m.section).c_str());
  std::printf("memories: --memory lstm (LSTM(128), default) | gru (GRU(128)) | none (Markovian: current observation only, "
              "transition replay; docs/algorithms.md section 2.12)\n");
  return 0;
}

int summarize(int argc, char** argv) {
  std::vector<std::filesystem::path> paths;
  std::string curve;
  bool markdown = false;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil summarize RUN_OR_FOLDER... [--markdown] [--curve FILE.csv]\n"
          "Prints each run's final evaluation and the mean and sample standard deviation over the runs (e.g. the\n"
          "four seeds of one configuration); a folder is searched for run folders. --markdown prints instead one\n"
          "table row per configuration (domain, label, seeds): final and best success and return, mean +- std over\n"
          "its seeds. --curve writes the learning curve of all the runs given: per evaluation index, the mean env\n"
          "step and the mean and standard deviation of the return and the success rate; its last row is every\n"
          "run's final evaluation (the curves of cosil plot are built the same way).\n");
      return 0;
    }
    if (a == "--curve") {
      if (i + 1 >= argc) throw Error("option --curve needs a file name");
      curve = argv[++i];
    } else if (a == "--markdown") {
      markdown = true;
    } else if (a.rfind("--", 0) == 0) {
      throw Error("unknown option " + a);
    } else {
      paths.emplace_back(a);
    }
  }
  if (paths.empty()) throw Error("summarize needs at least one run folder");
  const std::vector<Run> runs = find_runs(paths);
  const auto column = [](const Run& r, const char* name) { return static_cast<std::size_t>(r.progress.column(name, r.dir.string())); };
  if (markdown) {
    const auto pm = [](const std::vector<double>& v) {
      const auto [m, s] = mean_std(v);
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.2f ± %.2f", m, s);
      return std::string(buf);
    };
    std::printf("| domain | configuration | seeds | env steps | final success | best success | final return | best return |\n"
                "|---|---|---|---|---|---|---|---|\n");
    for (const auto& g : group_runs(runs)) {
      std::vector<double> fs, bs, fr, br, steps;
      std::string seeds;
      for (const Run* r : g.runs) {
        const auto s = column(*r, "eval_success"), v = column(*r, "eval_return");
        fs.push_back(r->progress.rows.back()[s]);
        fr.push_back(r->progress.rows.back()[v]);
        double best_s = -1e300, best_r = -1e300;
        for (const auto& row : r->progress.rows) best_s = std::max(best_s, row[s]), best_r = std::max(best_r, row[v]);
        bs.push_back(best_s);
        br.push_back(best_r);
        steps.push_back(r->progress.rows.back()[column(*r, "env_step")]);
        seeds += (seeds.empty() ? "" : ",") + std::to_string(r->options.train.seed);
      }
      std::printf("| %s | %s | %s | %.0f | %s | %s | %s | %s |\n", g.domain.c_str(), g.label.c_str(), seeds.c_str(), mean_std(steps).first,
                  pm(fs).c_str(), pm(bs).c_str(), pm(fr).c_str(), pm(br).c_str());
    }
    return 0;
  }
  std::vector<double> success, ret;
  std::size_t shortest = SIZE_MAX;
  for (const auto& r : runs) {
    const auto& last = r.progress.rows.back();
    success.push_back(last[column(r, "eval_success")]);
    ret.push_back(last[column(r, "eval_return")]);
    shortest = std::min(shortest, r.progress.rows.size());
    std::printf("%-40s env steps %8.0f  success %.3f  return %8.3f\n", r.dir.string().c_str(), last[column(r, "env_step")], success.back(),
                ret.back());
  }
  const auto [sm, ss] = mean_std(success);
  const auto [rm, rs] = mean_std(ret);
  std::printf("%zu runs: final success %.3f +- %.3f, final return %.3f +- %.3f (mean +- sample std)\n", runs.size(), sm, ss, rm, rs);
  if (!curve.empty()) {
    Group all{"", "", {}, ""};
    for (const auto& r : runs) all.runs.push_back(&r);
    const Curve c = curve_of(all, "eval_return"), s = curve_of(all, "eval_success");
    std::ostringstream out;
    out << "eval_index,env_step,return_mean,return_std,success_mean,success_std,runs\n";
    for (std::size_t k = 0; k < c.steps.size(); ++k)
      out << k << ',' << c.steps[k] << ',' << c.mean[k] << ',' << c.std[k] << ',' << s.mean[k] << ',' << s.std[k] << ',' << runs.size() << '\n';
    const std::string text = out.str();
    io::write_atomically(curve, std::vector<unsigned char>(text.begin(), text.end()));
    std::printf("learning curve: %s (%zu evaluations)\n", curve.c_str(), shortest);
  }
  return 0;
}

/// cosil plot RUN_OR_FOLDER... --out FIGURE.png|FIGURE.svg [--metric success|return|alpha|divergence|entropy[,...]]
int plot(int argc, char** argv) {
  std::vector<std::filesystem::path> paths;
  std::string out, metrics_arg = "success", title;
  int episodes = 200;
  bool references = true;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw Error("option " + a + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil plot RUN_OR_FOLDER... --out FIGURE.png|FIGURE.svg [--metric success|return|alpha|divergence|entropy[,...]]\n"
          "                  [--title TEXT] [--reference-episodes K] [--no-reference]\n"
          "Learning curves against environment steps: mean +- sample std over the seeds of each configuration (the\n"
          "evaluations matched by index, the last point each seed's final evaluation), one line per configuration\n"
          "(labelled by what differs between them, e.g. the method), one panel per domain and metric; for success\n"
          "and return the state expert's and a uniform-random policy's level (K episodes, default 200) as dashed\n"
          "lines. An alpha panel whose curves span more than two decades gets a logarithmic axis (the bands'\n"
          "lower edge kept a decade below the mean at most). A folder is searched for run folders. Needs gnuplot\n"
          "(gnuplot-nox); the\n"
          "figure's data (FIGURE.dat) and gnuplot script (FIGURE.gp) are written beside it, e.g. curves.png.dat.\n");
      return 0;
    }
    if (a == "--out") out = value();
    else if (a == "--metric") metrics_arg = value();
    else if (a == "--title") title = value();
    else if (a == "--reference-episodes") {
      const std::string v = value();
      char* end = nullptr;
      const long k = std::strtol(v.c_str(), &end, 10);
      if (v.empty() || *end != '\0' || k < 1 || k > 100000) throw Error("--reference-episodes = '" + v + "': must be an integer in [1, 100000]");
      episodes = static_cast<int>(k);
    } else if (a == "--no-reference") references = false;
    else if (a.rfind("--", 0) == 0) throw Error("unknown option " + a + " (see --help)");
    else paths.emplace_back(a);
  }
  if (paths.empty()) throw Error("plot needs at least one run folder");
  if (out.empty()) throw Error("--out FIGURE.png|FIGURE.svg is required");
  std::vector<Metric> metrics;
  std::stringstream list(metrics_arg);
  for (std::string m; std::getline(list, m, ',');) metrics.push_back(metric_named(m));
  if (metrics.empty()) throw Error("--metric is empty");
  const std::vector<Run> runs = find_runs(paths);
  std::map<std::string, Reference> cache;
  const auto reference = [&](const std::string& domain) -> std::optional<Reference> {
    if (!references) return std::nullopt;
    if (!cache.count(domain)) cache[domain] = find_domain(domain).reference(episodes, 12345);
    return cache[domain];
  };
  const int curves = write_figure(group_runs(runs), metrics, reference, out, title);
  std::printf("%s: %d curves from %zu runs (data %s.dat, script %s.gp)\n", out.c_str(), curves, runs.size(), out.c_str(), out.c_str());
  return 0;
}

/// cosil inspect FILE...: checks each file as its reader would (a parameter file, a checkpoint, a run.cfg) and
/// says what it holds; exit status 1 when any is unreadable, naming why.
int inspect(int argc, char** argv) {
  std::vector<std::filesystem::path> files;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil inspect FILE...\n"
          "Checks each file as cosil reads it -- a parameter file (policy.cosil), a checkpoint (checkpoint.cosil,\n"
          "checkpoint.prev.cosil) or a run.cfg -- and prints what it holds: tensors and shapes, sections and sizes,\n"
          "or the run's domain and method. Exit status 1 if any file is unreadable (the reason is printed).\n");
      return 0;
    }
    if (a.rfind("--", 0) == 0) throw Error("unknown option " + a);
    files.emplace_back(a);
  }
  if (files.empty()) throw Error("inspect needs at least one file");
  int bad = 0;
  for (const auto& f : files) {
    try {
      if (f.filename() == "run.cfg") {
        const RunOptions o = read_run_config(f.has_parent_path() ? f.parent_path() : std::filesystem::path("."));
        std::printf("%s: run configuration: %s, %s, memory %s, seed %llu, %d thread(s), %s products\n", f.string().c_str(),
                    o.domain.c_str(), o.method.c_str(), o.memory.c_str(), static_cast<unsigned long long>(o.train.seed), o.threads,
                    o.precision.c_str());
        continue;
      }
      const auto bytes = io::read_all(f);
      if (bytes.size() >= 8 && std::memcmp(bytes.data(), checkpoint_file_magic, 8) == 0) {
        const CheckpointReader r(bytes, f.string());
        std::printf("%s: checkpoint, %zu bytes, sections:", f.string().c_str(), bytes.size());
        for (const auto& name : r.names()) std::printf(" %s (%zu bytes)", name.c_str(), r.section(name).data.size());
        std::printf("\n");
      } else {
        const auto info = nn::inspect_parameters(bytes, f.string());
        std::printf("%s: parameter file, %s, %zu tensors:", f.string().c_str(), info.scalar_size == 4 ? "float32" : "float64",
                    info.tensors.size());
        for (const auto& t : info.tensors) std::printf(" %s %ldx%ld", t.name.c_str(), static_cast<long>(t.rows), static_cast<long>(t.cols));
        std::printf("\n");
      }
    } catch (const std::exception& e) {  // IoError (unreadable) or Error (a run.cfg's bad value)
      std::fprintf(stderr, "cosil inspect: %s\n", e.what());
      ++bad;
    }
  }
  return bad ? 1 : 0;
}

int sweep(int argc, char** argv) {
#if COSIL_HAVE_TOMLPLUSPLUS
  RunOptions o;
  SweepContext context{train_options(o), [](const std::string& d) { find_domain(d); }, [](const std::string& m) { find_method(m); },
                       [](const std::string& d, const std::string& m) {
                         require_action_space(find_method(m.empty() ? RunOptions{}.method : m), find_domain(d).info.discrete, d);
                       },
                       std::filesystem::canonical("/proc/self/exe")};
  return sweep_command(argc, argv, context);
#else
  (void)argc;
  (void)argv;
  throw Error("this build of cosil has no sweep: install libtomlplusplus-dev (scripts/setup-debian.sh), then reconfigure");
#endif
}

int domains() {
  int width = 18;  // the names' column
  for (const auto& e : registry()) width = std::max(width, static_cast<int>(e.info.name.size()));
  for (const auto& [name, why] : unavailable()) width = std::max(width, static_cast<int>(name.size()));
  for (const auto& e : registry())
    std::printf("%-*s %s\n%-*s %s actions; defaults: %d iterations, %.2g updates/step, gamma %.2g, lr %.2g, alpha lr %.2g, D-bar %.2g, %d eval episodes every %d iterations\n",
                width, e.info.name.c_str(), e.info.description.c_str(), width, "", e.info.discrete ? "discrete" : "continuous",
                e.info.defaults.iterations, e.info.defaults.updates_per_step, e.info.defaults.gamma,
                e.info.defaults.lr, e.info.defaults.alpha_lr, e.info.defaults.target_divergence, e.info.defaults.eval_episodes, e.info.defaults.eval_interval);
  for (const auto& [name, why] : unavailable()) std::printf("%-*s (not available: %s)\n", width, name.c_str(), why.c_str());
  return 0;
}

}  // namespace
}  // namespace cosil::app

int main(int argc, char** argv) {
  const char* usage =
      "usage: cosil <command> [options]    (cosil <command> --help)\n"
      "commands:\n"
      "  train     train an agent on a domain (any method of `cosil methods`)\n"
      "  eval      evaluate a saved run's policy\n"
      "  summarize final results (mean +- std over runs), a Markdown table, learning curves as CSV\n"
      "  plot      learning curves (mean +- std over seeds) as PNG or SVG, through gnuplot\n"
      "  sweep     run an experiment's grid of runs from a sweep file (TOML), resumable\n"
      "  inspect   check a policy, checkpoint or run.cfg file and say what it holds\n"
      "  methods   list the methods and what each needs\n"
      "  domains   list the domains and their defaults\n";
  if (argc < 2 || std::string(argv[1]) == "--help" || std::string(argv[1]) == "-h") {
    std::printf("%s", usage);
    return argc < 2 ? 2 : 0;
  }
  try {
    const std::string command = argv[1];
    if (command == "train") return cosil::app::train(argc, argv);
    if (command == "eval") return cosil::app::eval(argc, argv);
    if (command == "domains") return cosil::app::domains();
    if (command == "methods") return cosil::app::list_methods();
    if (command == "summarize") return cosil::app::summarize(argc, argv);
    if (command == "inspect") return cosil::app::inspect(argc, argv);
    if (command == "plot") return cosil::app::plot(argc, argv);
    if (command == "sweep") return cosil::app::sweep(argc, argv);
    std::fprintf(stderr, "cosil: unknown command '%s'\n%s", argv[1], usage);
    return 2;
  } catch (const cosil::Error& e) {
    std::fprintf(stderr, "cosil: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "cosil: %s\n", e.what());
    return 1;
  }
}
