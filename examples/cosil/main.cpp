// cosil — train COSIL and its baselines on the paper's domains, and evaluate saved runs.
//
//   cosil train --domain car-flag --method cosil --seed 0 --out runs/car-flag-cosil-0
//   cosil eval --run runs/car-flag-cosil-0
//   cosil domains
#include <cmath>
#include <csignal>
#include <cstdint>
#include <fstream>
#include <sstream>
#include <cstdio>
#include <exception>
#include <string>
#include <vector>

#include "app.hpp"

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

const char* train_help =
    "usage: cosil train --domain NAME [options]\n"
    "Trains one agent with the paper's per-domain defaults (algorithms.md section 4) and writes, in --out:\n"
    "progress.csv (one row per evaluation), summary.json, run.cfg, policy.cosil, checkpoint.cosil.\n"
    "options:\n"
    "  --domain NAME             the domain (see `cosil domains`)\n"
    "  --method cosil|sac        COSIL (divergence to the state expert) or recurrent SAC (default cosil)\n"
    "  --memory lstm|gru         the recurrent memory, 128 units (default lstm)\n"
    "  --seed S                  seed of initialisation, rollouts and updates (default 0; evaluation uses S+1)\n"
    "  --env-steps N             environment-step budget (default: episode limit x (5 + iterations))\n"
    "  --target-divergence D     COSIL's target divergence D-bar >= 0 (default: the domain's)\n"
    "  --target-entropy H        SAC's target entropy (default: -|A|, or 0.7 ln|A| for discrete actions)\n"
    "  --alpha MODE              adaptive (default), fixed:VALUE, linear, exponential (decay 1 -> 0 / 1e-6)\n"
    "  --updates-per-step R      updates per collected environment step (default: the domain's)\n"
    "  --lr X, --alpha-lr X      learning rates (actor and critic; temperature)\n"
    "  --gamma G                 discount\n"
    "  --batch B                 episodes per batch (default 32)\n"
    "  --eval-interval I         evaluate every I iterations (default: the domain's)\n"
    "  --eval-episodes K         deterministic evaluation episodes (default: the domain's)\n"
    "  --threads N               threads of the engine (default 1)\n"
    "  --out DIR                 run folder (default runs/DOMAIN-METHOD-SEED)\n";

int train(int argc, char** argv) {
  const Args a(argc, argv, 2,
               {{"domain", ""}, {"method", ""}, {"memory", ""}, {"seed", ""}, {"env-steps", ""}, {"target-divergence", ""},
                {"target-entropy", ""}, {"alpha", ""}, {"updates-per-step", ""}, {"lr", ""}, {"alpha-lr", ""}, {"gamma", ""},
                {"batch", ""}, {"eval-interval", ""}, {"eval-episodes", ""}, {"threads", ""}, {"out", ""}});
  if (a.help()) {
    std::printf("%s", train_help);
    return 0;
  }
  if (!a.has("domain")) throw Error("--domain is required (available: " + domain_names() + ")");
  const DomainEntry& d = find_domain(a.str("domain"));
  RunOptions o;
  o.domain = d.info.name;
  o.method = a.choice("method", {"cosil", "sac"}, "cosil");
  o.memory = a.choice("memory", {"lstm", "gru"}, "lstm");
  o.seed = static_cast<std::uint64_t>(a.integer("seed", 0, 0, 1L << 40));
  o.threads = static_cast<int>(a.integer("threads", 1, 1, 256));
  auto& l = o.learner;
  l.gamma = a.real("gamma", d.info.gamma, 0, 1);
  l.actor_lr = l.critic_lr = a.real("lr", d.info.lr, 0, 1, true);
  l.alpha_lr = a.real("alpha-lr", d.info.alpha_lr, 0, 1, true);
  l.target_divergence = a.real("target-divergence", d.info.target_divergence, 0, 1e9);
  l.target_entropy_ratio = d.info.sac_target_ratio;
  l.observation_embedding = d.info.observation_embedding;
  if (a.has("target-entropy")) l.target_entropy = a.real("target-entropy", 0, -1e9, 1e9);
  const std::string alpha = a.str("alpha", "adaptive");
  if (alpha == "adaptive") l.alpha_mode = AlphaMode::adaptive;
  else if (alpha == "linear") l.alpha_mode = AlphaMode::linear_decay;
  else if (alpha == "exponential") l.alpha_mode = AlphaMode::exponential_decay;
  else if (alpha.rfind("fixed:", 0) == 0) {
    l.alpha_mode = AlphaMode::fixed;
    char* end = nullptr;
    l.alpha_fixed = std::strtod(alpha.c_str() + 6, &end);
    if (*end != '\0' || alpha.size() == 6 || !(l.alpha_fixed >= 0)) throw Error("--alpha = '" + alpha + "': fixed:VALUE needs a number >= 0");
  } else {
    throw Error("--alpha = '" + alpha + "': must be adaptive, fixed:VALUE, linear or exponential");
  }
  auto& t = o.train;
  t.iterations = d.info.iterations;
  t.env_steps = a.integer("env-steps", 0, 1, 1L << 40);
  t.updates_per_step = a.real("updates-per-step", d.info.updates_per_step, 0, 1e6, true);
  t.batch_episodes = static_cast<int>(a.integer("batch", 32, 1, 4096));
  t.eval_interval = static_cast<int>(a.integer("eval-interval", d.info.eval_interval, 1, 1000000));
  t.eval_episodes = static_cast<int>(a.integer("eval-episodes", d.info.eval_episodes, 1, 1000000));
  t.seed = o.seed;
  t.out = a.str("out", "runs/" + o.domain + "-" + o.method + "-" + std::to_string(o.seed));
  l.validate();
  t.validate();
  nn::set_num_threads(o.threads);
  return d.train(o);
}

int eval(int argc, char** argv) {
  const Args a(argc, argv, 2, {{"run", ""}, {"episodes", ""}, {"seed", ""}, {"threads", ""}});
  if (a.help()) {
    std::printf(
        "usage: cosil eval --run DIR [--episodes K] [--seed S]\n"
        "Plays K deterministic episodes (default: the run's evaluation count) of the run's saved policy on a fresh\n"
        "environment seeded with S (default: the run's seed + 1) and prints one JSON line.\n");
    return 0;
  }
  if (!a.has("run")) throw Error("--run DIR is required");
  const std::filesystem::path dir = a.str("run");
  const auto kv = read_run_config(dir);
  const DomainEntry& d = find_domain(kv.at("domain"));
  const int fallback = kv.count("eval_episodes") ? std::stoi(kv.at("eval_episodes")) : d.info.eval_episodes;
  const int episodes = static_cast<int>(a.integer("episodes", fallback, 1, 10000000));
  const auto seed = static_cast<std::uint64_t>(a.integer("seed", std::stol(kv.at("seed")) + 1, 0, 1L << 40));
  nn::set_num_threads(static_cast<int>(a.integer("threads", 1, 1, 256)));
  return d.eval(kv, dir, episodes, seed);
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
    nn::io::write_atomically(curve, std::vector<unsigned char>(text.begin(), text.end()));
    std::printf("learning curve: %s (%zu evaluations)\n", curve.c_str(), shortest);
  }
  return 0;
}

int domains() {
  for (const auto& e : registry())
    std::printf("%-18s %s\n%-18s defaults: %d iterations, %.2g updates/step, gamma %.2g, lr %.2g, alpha lr %.2g, D-bar %.2g, %d eval episodes every %d iterations\n",
                e.info.name.c_str(), e.info.description.c_str(), "", e.info.iterations, e.info.updates_per_step, e.info.gamma,
                e.info.lr, e.info.alpha_lr, e.info.target_divergence, e.info.eval_episodes, e.info.eval_interval);
  for (const auto& [name, why] : unavailable()) std::printf("%-18s (not available: %s)\n", name.c_str(), why.c_str());
  return 0;
}

}  // namespace
}  // namespace cosil::app

int main(int argc, char** argv) {
  const char* usage =
      "usage: cosil <command> [options]    (cosil <command> --help)\n"
      "commands:\n"
      "  train     train an agent on a domain (COSIL or recurrent SAC)\n"
      "  eval      evaluate a saved run's policy\n"
      "  summarize final results (mean +- std over runs) and learning curves\n"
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
    if (command == "summarize") return cosil::app::summarize(argc, argv);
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
