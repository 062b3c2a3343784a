// The cosil program's composition: for a domain (environment + state expert + the paper's defaults), a method
// and a memory, build Learner<Divergence, ActionSpace, Memory> at compile time, train it, or evaluate a saved run.
#pragma once

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>

#include "cosil/cosil.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"
#include "options.hpp"

namespace cosil::app {

/// A domain's defaults (algorithms.md §4.2, §4.3).
struct DomainInfo {
  std::string name;
  std::string description;
  int iterations = 1000;
  double updates_per_step = 1.0;
  double gamma = 0.9;
  double lr = 3e-4;
  double alpha_lr = 3e-4;
  int eval_interval = 5;
  int eval_episodes = 20;
  double target_divergence = 1.0;  ///< COSIL D̄
  double sac_target_ratio = 0.7;   ///< discrete SAC: H̄ = ratio·ln|A| (continuous: −|A|)
  int observation_embedding = 32;
};

/// Everything `cosil train` was asked for, resolved against the domain's defaults.
struct RunOptions {
  std::string domain, method, memory;
  std::uint64_t seed = 0;
  int threads = 1;
  LearnerConfig learner;
  TrainConfig train;
};

inline std::string describe_json(const RunOptions& o) {
  std::ostringstream j;
  const auto& l = o.learner;
  j << "\"domain\": \"" << o.domain << "\", \"method\": \"" << o.method << "\", \"memory\": \"" << o.memory << "\",\n"
    << "  \"learner\": {\"gamma\": " << l.gamma << ", \"tau\": " << l.tau << ", \"actor_lr\": " << l.actor_lr
    << ", \"critic_lr\": " << l.critic_lr << ", \"alpha_lr\": " << l.alpha_lr << ", \"target_divergence\": " << l.target_divergence
    << ", \"target_entropy_ratio\": " << l.target_entropy_ratio << ", \"alpha_mode\": \"" << to_string(l.alpha_mode)
    << "\", \"alpha_fixed\": " << l.alpha_fixed << ", \"memory_hidden\": " << l.memory_hidden << "},\n"
    << "  \"train\": {\"warmup_episodes\": " << o.train.warmup_episodes << ", \"iterations\": " << o.train.iterations
    << ", \"env_steps\": " << o.train.env_steps << ", \"updates_per_step\": " << o.train.updates_per_step
    << ", \"batch_episodes\": " << o.train.batch_episodes << ", \"eval_interval\": " << o.train.eval_interval
    << ", \"eval_episodes\": " << o.train.eval_episodes << "}";
  return j.str();
}

/// run.cfg: the key=value record from which `cosil eval` rebuilds the learner.
inline void write_run_config(const RunOptions& o) {
  std::ostringstream s;
  s.precision(17);
  const auto& l = o.learner;
  s << "domain=" << o.domain << "\nmethod=" << o.method << "\nmemory=" << o.memory << "\nseed=" << o.seed
    << "\ngamma=" << l.gamma << "\ntau=" << l.tau << "\nactor_lr=" << l.actor_lr << "\ncritic_lr=" << l.critic_lr
    << "\nalpha_lr=" << l.alpha_lr << "\ntarget_divergence=" << l.target_divergence
    << "\ntarget_entropy_ratio=" << l.target_entropy_ratio << "\nobservation_embedding=" << l.observation_embedding
    << "\neval_episodes=" << o.train.eval_episodes << "\n";
  const std::string text = s.str();
  nn::io::write_atomically(o.train.out / "run.cfg", std::vector<unsigned char>(text.begin(), text.end()));
}

inline std::map<std::string, std::string> read_run_config(const std::filesystem::path& dir) {
  std::ifstream in(dir / "run.cfg");
  if (!in) throw IoError("no run.cfg in " + dir.string() + " (is it a folder written by `cosil train`?)");
  std::map<std::string, std::string> kv;
  std::string line;
  while (std::getline(in, line)) {
    const auto eq = line.find('=');
    if (eq != std::string::npos) kv[line.substr(0, eq)] = line.substr(eq + 1);
  }
  for (const char* k : {"domain", "method", "memory", "seed", "gamma", "actor_lr", "critic_lr", "alpha_lr", "target_divergence"})
    if (!kv.count(k)) throw IoError((dir / "run.cfg").string() + ": missing key '" + k + "' (corrupt run folder)");
  return kv;
}

template <class Env, class ExpertT, class Divergence, class Memory>
int train_with(const RunOptions& o) {
  using Agent = Learner<Divergence, typename Env::ActionSpace, Memory>;
  Agent agent = Agent::template for_observations<typename Env::ObservationSpace>(o.learner, o.seed);
  Env env, eval_env;
  Trainer trainer(agent, env, eval_env, ExpertT{}, o.train, describe_json(o));
  std::filesystem::create_directories(o.train.out);
  write_run_config(o);
  std::printf("cosil train: %s, %s, %s(%d), seed %llu, %ld env steps, %d thread(s) -> %s\n", o.domain.c_str(),
              o.method.c_str(), o.memory.c_str(), Memory::hidden, static_cast<unsigned long long>(o.seed),
              trainer.total_env_steps(), o.threads, o.train.out.string().c_str());
  const TrainResult r = trainer.run();
  std::printf("%s after %ld env steps, %ld updates, %.0f s (%.1f updates/s): eval return %.3f, success %.2f (best %.2f at %ld steps)\n",
              r.interrupted ? "interrupted" : "done", r.env_steps, r.updates, r.wall_seconds,
              r.wall_seconds > 0 ? r.updates / r.wall_seconds : 0.0, r.final_eval.mean_return, r.final_eval.success_rate,
              r.best_eval.success_rate, r.best_eval.env_steps);
  std::printf("results: %s/progress.csv, summary.json, policy.cosil\n", o.train.out.string().c_str());
  return r.interrupted ? 130 : 0;
}

template <class Env, class ExpertT, class Divergence, class Memory>
int eval_with(const std::map<std::string, std::string>& kv, const std::filesystem::path& dir, int episodes, std::uint64_t seed) {
  using Agent = Learner<Divergence, typename Env::ActionSpace, Memory>;
  LearnerConfig cfg;
  cfg.gamma = std::stod(kv.at("gamma"));
  cfg.actor_lr = std::stod(kv.at("actor_lr"));
  cfg.critic_lr = std::stod(kv.at("critic_lr"));
  cfg.alpha_lr = std::stod(kv.at("alpha_lr"));
  cfg.target_divergence = std::stod(kv.at("target_divergence"));
  if (kv.count("observation_embedding")) cfg.observation_embedding = std::stoi(kv.at("observation_embedding"));
  Agent agent = Agent::template for_observations<typename Env::ObservationSpace>(cfg, 0);
  agent.load_policy(dir / "policy.cosil");
  Env env;
  Rng rng(seed);
  const Evaluation ev = evaluate(agent, env, episodes, rng);
  std::printf("{\"run\": \"%s\", \"domain\": \"%s\", \"method\": \"%s\", \"episodes\": %d, \"seed\": %llu, \"return\": %.6g, "
              "\"success\": %.6g, \"length\": %.6g}\n",
              dir.string().c_str(), kv.at("domain").c_str(), kv.at("method").c_str(), episodes,
              static_cast<unsigned long long>(seed), ev.mean_return, ev.success_rate, ev.mean_length);
  return 0;
}

/// Dispatches method (cosil | sac) × memory (lstm | gru) for one domain; `CosilDivergence` is the domain's COSIL
/// divergence (cross-entropy for discrete actions, squared distance for continuous ones).
template <class Env, class ExpertT, class CosilDivergence>
struct Domain {
  template <class F>
  static int with_types(const std::string& method, const std::string& memory, F&& f) {
    if (method == "cosil" && memory == "lstm") return f.template operator()<Env, ExpertT, CosilDivergence, memory::Lstm<128>>();
    if (method == "cosil" && memory == "gru") return f.template operator()<Env, ExpertT, CosilDivergence, memory::Gru<128>>();
    if (method == "sac" && memory == "lstm") return f.template operator()<Env, ExpertT, Entropy, memory::Lstm<128>>();
    if (method == "sac" && memory == "gru") return f.template operator()<Env, ExpertT, Entropy, memory::Gru<128>>();
    throw Error("method '" + method + "' with memory '" + memory + "' is not available");
  }
  static int train(const RunOptions& o) {
    return with_types(o.method, o.memory, [&]<class E, class X, class D, class M>() { return train_with<E, X, D, M>(o); });
  }
  static int eval(const std::map<std::string, std::string>& kv, const std::filesystem::path& dir, int episodes, std::uint64_t seed) {
    return with_types(kv.at("method"), kv.at("memory"),
                      [&]<class E, class X, class D, class M>() { return eval_with<E, X, D, M>(kv, dir, episodes, seed); });
  }
};

/// The registry entry of one domain, implemented in its own translation unit (domain_*.cpp).
struct DomainEntry {
  DomainInfo info;
  int (*train)(const RunOptions&);
  int (*eval)(const std::map<std::string, std::string>&, const std::filesystem::path&, int, std::uint64_t);
};

}  // namespace cosil::app
