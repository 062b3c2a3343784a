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

namespace cosil::app {
DomainEntry car_flag_entry();
DomainEntry minigrid_memory_entry();
DomainEntry minigrid_crossing_entry();
#if COSIL_HAVE_BOX2D
DomainEntry lunarlander_p_entry();
DomainEntry lunarlander_v_entry();
#endif
#if COSIL_HAVE_MUJOCO
DomainEntry bumps_1d_entry();
DomainEntry bumps_2d_entry();
#endif

namespace {

std::vector<DomainEntry> registry() {
  std::vector<DomainEntry> r{car_flag_entry(), minigrid_memory_entry(), minigrid_crossing_entry()};
#if COSIL_HAVE_MUJOCO
  r.push_back(bumps_1d_entry());
  r.push_back(bumps_2d_entry());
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
#endif
#if !COSIL_HAVE_BOX2D
      {"lunarlander-p", "needs the Box2D adapter, which is off in this build (install libbox2d-dev, then reconfigure)"},
      {"lunarlander-v", "needs the Box2D adapter, which is off in this build (install libbox2d-dev, then reconfigure)"},
#endif
      {"block-picking", "needs a Bullet adapter, which the library does not have yet"}};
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
  const RunFolderLock lock(o.train.out);
  return d.train(o);
}

int train(int argc, char** argv) {
  RunOptions o;
  const Args a(argc, argv, 2, train_options(o), {"overwrite"});
  if (a.help()) {
    std::printf("%s", train_help().c_str());
    return 0;
  }
  if (a.has("resume")) return resume(a);
  if (!a.has("domain")) throw Error("--domain is required (available: " + domain_names() + ")");
  const DomainEntry& d = find_domain(a.str("domain"));
  // the domain's defaults first, then every flag given
  auto& l = o.learner;
  auto& t = o.train;
  d.info.defaults.apply(l, t);
  apply_method_defaults(a.str("method", o.method), l);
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
  nn::set_num_threads(o.threads);
  // one run per folder: the lock first (a second run on it is refused), then the check for an old run's files
  const RunFolderLock lock(t.out);
  require_fresh_run_folder(t.out, a.has("overwrite"));
  int rc = 0;
  as_flags([&] { rc = d.train(o); });  // the learner's own checks (--divergence-form for its method, ...)
  return rc;
}

int eval(int argc, char** argv) {
  const Args a(argc, argv, 2, {{"run", ""}, {"episodes", ""}, {"seed", ""}, {"threads", ""}});
  if (a.help()) {
    std::printf(
        "usage: cosil eval --run DIR [--episodes K] [--seed S]\n"
        "Plays K deterministic episodes (default: the run's evaluation count) of the run's saved policy (policy.cosil,\n"
        "through cosil::Policy) on a fresh environment seeded with S (default: the run's seed + 1); prints one JSON line.\n");
    return 0;
  }
  if (!a.has("run")) throw Error("--run DIR is required");
  const std::filesystem::path dir = a.str("run");
  const RunOptions o = read_run_config(dir);
  const DomainEntry& d = find_domain(o.domain);
  const int episodes = static_cast<int>(a.integer("episodes", o.train.eval_episodes, 1, 10000000));
  const auto seed = static_cast<std::uint64_t>(a.integer("seed", static_cast<long>(o.train.seed) + 1, 0, 1L << 40));
  nn::set_num_threads(static_cast<int>(a.integer("threads", 1, 1, 256)));
  return d.eval(o, dir, episodes, seed);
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

// progress.csv of one run: the header and the rows as numbers
struct Progress {
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
  int column(const std::string& name, const std::string& file) const {
    for (std::size_t i = 0; i < columns.size(); ++i)
      if (columns[i] == name) return static_cast<int>(i);
    throw IoError(file + ": no column '" + name + "'");
  }
};

Progress read_progress(const std::filesystem::path& dir) {
  const auto file = (dir / "progress.csv").string();
  std::ifstream in(file);
  if (!in) throw IoError("cannot read " + file + " (is " + dir.string() + " a run folder?)");
  Progress p;
  std::string line;
  if (!std::getline(in, line)) throw IoError(file + ": empty");
  std::stringstream header(line);
  for (std::string c; std::getline(header, c, ',');) p.columns.push_back(c);
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream fields(line);
    for (std::string f; std::getline(fields, f, ',');) row.push_back(std::strtod(f.c_str(), nullptr));
    if (row.size() != p.columns.size()) throw IoError(file + ": a row has " + std::to_string(row.size()) + " fields, the header " + std::to_string(p.columns.size()));
    p.rows.push_back(row);
  }
  if (p.rows.empty()) throw IoError(file + ": no evaluation rows");
  return p;
}

std::pair<double, double> mean_std(const std::vector<double>& v) {
  double m = 0, s = 0;
  for (double x : v) m += x / static_cast<double>(v.size());
  for (double x : v) s += (x - m) * (x - m);
  return {m, v.size() > 1 ? std::sqrt(s / static_cast<double>(v.size() - 1)) : 0.0};
}

int summarize(int argc, char** argv) {
  std::vector<std::filesystem::path> runs;
  std::string curve;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--help" || a == "-h") {
      std::printf(
          "usage: cosil summarize RUN_DIR... [--curve FILE.csv]\n"
          "Prints each run's final evaluation and the mean and sample standard deviation over the runs (e.g. the\n"
          "four seeds of one configuration). --curve writes the learning curve: per evaluation index, the mean\n"
          "env step and the mean and standard deviation of the return and the success rate over the runs.\n");
      return 0;
    }
    if (a == "--curve") {
      if (i + 1 >= argc) throw Error("option --curve needs a file name");
      curve = argv[++i];
    } else if (a.rfind("--", 0) == 0) {
      throw Error("unknown option " + a);
    } else {
      runs.emplace_back(a);
    }
  }
  if (runs.empty()) throw Error("summarize needs at least one run folder");
  std::vector<Progress> all;
  std::vector<double> success, ret;
  std::size_t shortest = SIZE_MAX;
  for (const auto& r : runs) {
    all.push_back(read_progress(r));
    const auto& p = all.back();
    const auto& last = p.rows.back();
    const int s = p.column("eval_success", r.string()), v = p.column("eval_return", r.string()), e = p.column("env_step", r.string());
    success.push_back(last[static_cast<std::size_t>(s)]);
    ret.push_back(last[static_cast<std::size_t>(v)]);
    shortest = std::min(shortest, p.rows.size());
    std::printf("%-40s env steps %8.0f  success %.3f  return %8.3f\n", r.string().c_str(), last[static_cast<std::size_t>(e)],
                success.back(), ret.back());
  }
  const auto [sm, ss] = mean_std(success);
  const auto [rm, rs] = mean_std(ret);
  std::printf("%zu runs: final success %.3f +- %.3f, final return %.3f +- %.3f (mean +- sample std)\n", runs.size(), sm, ss, rm, rs);
  if (!curve.empty()) {
    std::ostringstream out;
    out << "eval_index,env_step,return_mean,return_std,success_mean,success_std,runs\n";
    for (std::size_t k = 0; k < shortest; ++k) {
      std::vector<double> steps, rets, succ;
      for (std::size_t i = 0; i < all.size(); ++i) {
        const auto& row = all[i].rows[k];
        steps.push_back(row[static_cast<std::size_t>(all[i].column("env_step", ""))]);
        rets.push_back(row[static_cast<std::size_t>(all[i].column("eval_return", ""))]);
        succ.push_back(row[static_cast<std::size_t>(all[i].column("eval_success", ""))]);
      }
      const auto [st, ignored] = mean_std(steps);
      (void)ignored;
      const auto [a, b] = mean_std(rets);
      const auto [c, d] = mean_std(succ);
      out << k << ',' << st << ',' << a << ',' << b << ',' << c << ',' << d << ',' << all.size() << '\n';
    }
    const std::string text = out.str();
    io::write_atomically(curve, std::vector<unsigned char>(text.begin(), text.end()));
    std::printf("learning curve: %s (%zu evaluations)\n", curve.c_str(), shortest);
  }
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
        std::printf("%s: run configuration: %s, %s, memory %s, seed %llu, %d thread(s)\n", f.string().c_str(), o.domain.c_str(),
                    o.method.c_str(), o.memory.c_str(), static_cast<unsigned long long>(o.train.seed), o.threads);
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

int domains() {
  for (const auto& e : registry())
    std::printf("%-18s %s\n%-18s defaults: %d iterations, %.2g updates/step, gamma %.2g, lr %.2g, alpha lr %.2g, D-bar %.2g, %d eval episodes every %d iterations\n",
                e.info.name.c_str(), e.info.description.c_str(), "", e.info.defaults.iterations, e.info.defaults.updates_per_step, e.info.defaults.gamma,
                e.info.defaults.lr, e.info.defaults.alpha_lr, e.info.defaults.target_divergence, e.info.defaults.eval_episodes, e.info.defaults.eval_interval);
  for (const auto& [name, why] : unavailable()) std::printf("%-18s (not available: %s)\n", name.c_str(), why.c_str());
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
      "  summarize final results (mean +- std over runs) and learning curves\n"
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
