// The cosil program's composition: for a domain (environment + state expert + the paper's defaults), a method and
// a memory, the method table (cosil/learner/methods.hpp) gives the composed agent type at compile time; this file
// trains it, or evaluates a saved run through cosil::Policy.
#pragma once

#include <algorithm>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "cosil/cosil.hpp"
#include "cosil/learner/methods.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/train/defaults.hpp"
#include "cosil/train/run_record.hpp"
#include "cosil/train/trainer.hpp"

namespace cosil::app {

/// A domain of the program: its name, what it is, and the paper defaults its environment declares.
struct DomainInfo {
  std::string name;
  std::string description;
  PaperDefaults defaults;
  bool discrete = false;  ///< its actions (the methods that support them: cosil methods)
};

/// Everything `cosil train` was asked for, resolved against the domain's defaults.
struct RunOptions {
  std::string domain, method = "cosil", memory = "lstm";
  int threads = 1;
  std::string precision = "fp32";  ///< of the float products: fp32 | bf16 (nn::set_bf16_products)
  LearnerConfig learner;
  TrainConfig train;
};

/// The program's own fields of a run, beside the learner's and the trainer's (visit_fields).
template <class C, class V>
  requires std::is_same_v<std::remove_const_t<C>, RunOptions>
void visit_fields(C& o, V&& v) {
  v("domain", o.domain, "the domain (cosil domains)");
  v("method", o.method, "the method (cosil methods)");
  v("memory", o.memory, "lstm | gru | none");
  v("threads", o.threads, "threads of the engine");
  v("precision", o.precision, "fp32 | bf16: the float products' operands rounded to bfloat16, sums in fp32 (AVX512-BF16 CPUs only)");
}

/// A value of `precision` other than fp32 or bf16 is refused, naming it (after `where`, e.g. a run.cfg's path).
inline void require_precision(const std::string& precision, const std::string& where = "") {
  if (precision != "fp32" && precision != "bf16") throw Error(where + "precision = '" + precision + "': must be fp32 or bf16");
}

/// Sets the engine's product precision for the run (before any weight is packed); a value other than fp32 or bf16,
/// or bf16 on a CPU without AVX512-BF16, is refused naming it.
inline void use_precision(const std::string& precision) {
  require_precision(precision);
  if (precision == "bf16" && !nn::bf16::available())
    throw Error("precision = 'bf16': this CPU has no AVX512-BF16 (or this build is not GCC on x86-64); use fp32");
  nn::set_bf16_products(precision == "bf16");
}

/// summary.json's description of the run: every field of the three configurations.
inline std::string describe_json(const RunOptions& o) {
  return record::json_members(o) + ",\n  \"learner\": {" + record::json_members(o.learner) + "},\n  \"train\": {" +
         record::json_members(o.train) + "}";
}

/// run.cfg: every field, from which `cosil eval` (and a resumed run) rebuilds the run.
inline void write_run_config(const RunOptions& o) {
  std::string text = "# cosil run configuration (cosil train); every key is required\n";
  record::append_lines(o, text);
  record::append_lines(o.learner, text);
  record::append_lines(o.train, text);
  io::write_atomically(o.train.out / "run.cfg", std::vector<unsigned char>(text.begin(), text.end()));
}

/// Reads run.cfg strictly: an unknown, missing, repeated or malformed key is refused, naming it.
inline RunOptions read_run_config(const std::filesystem::path& dir) {
  const auto file = dir / "run.cfg";
  if (!std::filesystem::exists(file)) throw IoError("no run.cfg in " + dir.string() + " (is it a folder written by `cosil train`?)");
  auto kv = record::KeyValues::read(file);
  // run folders of cosil 0.1.0 written before some keys existed: checkpoint_every had another name, and the keys of
  // the hybrids and the asymmetric critic were absent, which meant what their defaults mean
  kv.rename("checkpoint_interval", "checkpoint_every");
  const LearnerConfig defaults;
  kv.absent_means("critic_input", record::format(defaults.critic_input));
  kv.absent_means("divergence_form", record::format(defaults.divergence_form));
  kv.absent_means("bc_weight", record::format(defaults.bc_weight));
  kv.absent_means("bc_fraction", record::format(defaults.bc_fraction));
  kv.absent_means("advisor_alpha", record::format(defaults.advisor_alpha));
  for (const auto& [key, value] : {std::pair<const char*, std::string>{"gae_lambda", record::format(defaults.gae_lambda)},
                                   {"ppo_epochs", record::format(defaults.ppo_epochs)},
                                   {"ppo_minibatches", record::format(defaults.ppo_minibatches)},
                                   {"ppo_clip", record::format(defaults.ppo_clip)},
                                   {"value_loss_coef", record::format(defaults.value_loss_coef)},
                                   {"entropy_coef", record::format(defaults.entropy_coef)},
                                   {"max_grad_norm", record::format(defaults.max_grad_norm)},
                                   {"ppo_decay", record::format(defaults.ppo_decay)}})
    kv.absent_means(key, value);  // the on-policy keys (cosil 0.1.0 before PPO)
  kv.absent_means("envs", record::format(TrainConfig{}.envs));
  kv.absent_means("precision", "fp32");  // before bf16 products
  kv.absent_means("eval_envs", "1");  // runs of cosil 0.1.0 before batched evaluation played one episode at a time
  RunOptions o;
  kv.fill(o);
  kv.fill(o.learner);
  kv.fill(o.train);
  kv.refuse_unknown();
  o.train.out = dir;
  o.learner.validate();
  o.train.validate();
  require_precision(o.precision, file.string() + ": ");
  return o;
}

template <class Env, class ExpertT, class AgentT>
int train_with(const RunOptions& o) {
  AgentT agent = AgentT::template for_env<Env>(o.learner, o.train.seed);
  Env env, eval_env;
  auto go = [&](auto& trainer) {
    // after the agent and the trainer accepted the settings, so that a refused run leaves no run.cfg; the folder
    // exists and is locked (main.cpp); a resumed run keeps its own
    if (!o.train.resume) write_run_config(o);
    if (o.train.resume) std::printf("cosil train: %s\n", trainer.restore().c_str());
    std::printf("cosil train: %s, %s, memory %s, seed %llu, %ld env steps, %d thread(s) -> %s\n", o.domain.c_str(),
                o.method.c_str(), o.memory.c_str(), static_cast<unsigned long long>(o.train.seed), trainer.total_env_steps(),
                o.threads, o.train.out.string().c_str());
    const TrainResult r = trainer.run();
    std::printf("%s after %ld env steps, %ld updates, %.0f s (%.1f updates/s): eval return %.3f, success %.2f (best %.2f at %ld steps)\n",
                r.interrupted ? "interrupted" : "done", r.env_steps, r.updates, r.wall_seconds,
                r.wall_seconds > 0 ? r.updates / r.wall_seconds : 0.0, r.final_eval.mean_return, r.final_eval.success_rate,
                r.best_eval.success_rate, r.best_eval.env_steps);
    std::printf("results: %s/progress.csv, summary.json, policy.cosil\n", o.train.out.string().c_str());
    if (!r.stopped.empty()) {
      std::fprintf(stderr, "cosil train: stopped: %s; the results so far and the last good policy.cosil and checkpoint.cosil "
                           "are kept in %s\n", r.stopped.c_str(), o.train.out.string().c_str());
      return 3;
    }
    return r.interrupted ? 130 : 0;
  };
  if constexpr (AgentT::needs_expert) {
    Trainer trainer(agent, env, eval_env, ExpertT{}, o.train, describe_json(o));
    return go(trainer);
  } else {
    Trainer trainer(agent, env, eval_env, o.train, describe_json(o));  // the expert is never queried
    return go(trainer);
  }
}

template <class Env, class Memory>
int eval_with(const RunOptions& o, const std::filesystem::path& dir, int episodes, std::uint64_t seed, Acting acting) {
  auto policy = Policy<typename Env::ActionSpace, Memory>::template load<typename Env::ObservationSpace>(dir / "policy.cosil");
  if (acting == Acting::sampled && policy.head() == PolicyHead::deterministic_tanh)
    throw Error("--sampled: the policy of " + dir.string() + " (method " + o.method +
                ") is deterministic, it has no distribution to sample; evaluate it without --sampled");
  Env env;
  std::deque<Env> more;  // the episodes played beside env's (--envs)
  const int slots = std::min(o.train.eval_envs, episodes);
  require(detail::add_environments_like(env, slots - 1, more), "envs", o.train.eval_envs,
          "needs an environment type that can be copied or default-constructed");
  std::vector<Env*> envs{&env};
  for (Env& e : more) envs.push_back(&e);
  Rng rng(seed);
  const Evaluation ev = evaluate(policy, std::span<Env* const>(envs), episodes, rng, acting);
  std::printf("{\"run\": \"%s\", \"domain\": \"%s\", \"method\": \"%s\", \"episodes\": %d, \"seed\": %llu, \"acting\": \"%s\", "
              "\"return\": %.6g, \"success\": %.6g, \"length\": %.6g}\n",
              dir.string().c_str(), o.domain.c_str(), o.method.c_str(), episodes, static_cast<unsigned long long>(seed),
              acting == Acting::sampled ? "sampled" : "deterministic", ev.mean_return, ev.success_rate, ev.mean_length);
  return 0;
}

/// The reference levels of a domain's plots: the state expert's and a uniform-random policy's mean return and
/// success over K episodes.
struct Reference {
  double expert_return = 0, expert_success = 0, random_return = 0, random_success = 0;
};

template <class Env, class ExpertT>
Reference reference_of(int episodes, std::uint64_t seed) {
  Reference ref;
  for (const bool expert : {true, false}) {
    Env env;
    Rng rng(seed);
    double ret = 0, success = 0;
    for (int i = 0; i < episodes; ++i) {
      env.reset(rng);
      Step<observation_t<Env>> st{};
      int steps = 0;
      do {
        st = env.step(expert ? ExpertT{}(env.state()) : Env::ActionSpace::sample(rng));
        ret += st.reward / episodes;
        ++steps;
      } while (!st.done() && steps < env.episode_limit());
      success += (st.success ? 1.0 : 0.0) / episodes;
    }
    (expert ? ref.expert_return : ref.random_return) = ret;
    (expert ? ref.expert_success : ref.random_success) = success;
  }
  return ref;
}

/// One domain's entry points: method × memory dispatched through the method table.
template <class Env, class ExpertT>
struct Domain {
  using Space = typename Env::ActionSpace;
  static int train(const RunOptions& o) {
    return with_memory(o.memory, [&]<class M>() {
      return with_method<Space, M>(o.method, [&]<class AgentT>() { return train_with<Env, ExpertT, AgentT>(o); });
    });
  }
  static int eval(const RunOptions& o, const std::filesystem::path& dir, int episodes, std::uint64_t seed, Acting acting) {
    find_method(o.method);
    return with_memory(o.memory, [&]<class M>() { return eval_with<Env, M>(o, dir, episodes, seed, acting); });
  }
  static Reference reference(int episodes, std::uint64_t seed) { return reference_of<Env, ExpertT>(episodes, seed); }
};

/// The registry entry of one domain, implemented in its own translation unit (domain_*.cpp).
struct DomainEntry {
  DomainInfo info;
  int (*train)(const RunOptions&);
  int (*eval)(const RunOptions&, const std::filesystem::path&, int, std::uint64_t, Acting);
  Reference (*reference)(int episodes, std::uint64_t seed);
};

template <class Env, class ExpertT>
DomainEntry make_entry(std::string name, std::string description) {
  return {{std::move(name), std::move(description), Env::paper_defaults, Env::ActionSpace::is_discrete}, &Domain<Env, ExpertT>::train,
          &Domain<Env, ExpertT>::eval,
          &Domain<Env, ExpertT>::reference};
}

}  // namespace cosil::app
