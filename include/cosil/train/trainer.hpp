// cosil/train/trainer.hpp — the training loop of the reference schedule (docs/algorithms.md §3.5–§3.8), for
// any Agent (cosil/learner/agent.hpp): it never asks which method it runs.
//
//   warm-up: uniform-random episodes while env_steps < n_init·L_max, then floor(ρ·env_steps) updates;
//   then, until env_steps ≥ N_total: one episode with the agent's training policy (cosil/train/rollout.hpp);
//   refresh the step-dependent schedules (set_progress); ceil(ρ·T_e) updates, each on a fresh batch (B whole
//   episodes, or B transitions for the Markovian methods); evaluate when due; checkpoint when due.
// For a method with needs_expert the expert is queried at every observation of every episode, the last one
// included [D1], also in the warm-up; the trainer then requires a PrivilegedEnv and an Expert. Other methods
// (SAC, TD3) train on a plain Env. Evaluation plays K deterministic episodes on separate environments, seeded
// with seed + 1, side by side with one batched forward per step (TrainConfig::eval_envs).
//
// Outputs in the run folder, each written atomically (temporary file, then rename):
//   progress.csv  one row per evaluation: env_step, episodes, updates, wall_s, eval_return, eval_success,
//                 eval_length, then the agent's statistic_names (means over the updates since the previous
//                 evaluation)
//   summary.json  configuration, seed, final and best evaluation, wall time (and the part spent collecting episodes),
//                 CPU time (cpu_seconds, every thread's, summed over the processes that ran it: the cost of a run
//                 that shared its cores or was paused, which its wall time overstates), where this process's time
//                 went (wall_seconds_by_part: acting, environment, expert, replay, update, evaluation, saving,
//                 other; TrainResult::time), updates/s, version, flags
//   policy.cosil  the actor's parameters (deployable)
//   checkpoint.cosil  everything the rest of the run depends on, every checkpoint_every iterations and at the end:
//                 the agent's sections (networks, targets, optimiser moments, α, counters, random streams) and
//                 the loop's (schedule position, random streams, rows so far, the replay buffer); the one before
//                 is kept as checkpoint.prev.cosil. TrainConfig::resume continues from it bit for bit
//                 (docs/reliability.md §1).
// A progress line goes to the terminal when stderr is one. SIGINT (Ctrl-C) or SIGTERM (what `kill`, Slurm's time
// limit and scancel send before SIGKILL) ends the run cleanly: the current episode is dropped, the results so far
// and a checkpoint are written, and resume continues it.
// The guard: a non-finite statistic (loss, α, ...) or parameter after an update, or a non-finite observation or
// reward from the environment, stops the run at once with TrainResult::stopped naming the quantity, the update
// (or environment step) and the method; the last good policy.cosil / checkpoint.cosil and the rows so far stay,
// and summary.json records the reason ("stopped"). Nothing is written from the corrupt networks.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <ctime>
#include <deque>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <numeric>
#include <optional>
#include <span>
#include <sstream>
#include <string>
#include <type_traits>
#include <unistd.h>
#include <vector>

#include "cosil/core/check_env.hpp"
#include "cosil/core/checkpoint.hpp"
#include "cosil/core/concepts.hpp"
#include "cosil/core/io.hpp"
#include "cosil/core/state_features.hpp"
#include "cosil/core/version.hpp"
#include "cosil/learner/agent.hpp"
#include "cosil/nn/gemm_bf16.hpp"
#include "cosil/nn/parallel.hpp"
#include "cosil/replay/episode_replay.hpp"
#include "cosil/train/config.hpp"
#include "cosil/train/rollout.hpp"
#include "cosil/train/run_folder.hpp"
#include "cosil/train/run_record.hpp"

#ifndef COSIL_BUILD_FLAGS
#define COSIL_BUILD_FLAGS "unknown"
#endif

namespace cosil {

struct Evaluation {
  long env_steps = 0;
  long episodes = 0;
  long updates = 0;
  double wall_seconds = 0;
  double mean_return = 0, success_rate = 0, mean_length = 0;
  std::vector<double> statistics;  ///< the agent's statistic_names, means since the previous evaluation
};

/// Where a run's wall time went, in seconds (this process's share: a resumed run's parts are its own, timings are
/// not restored). `cosil-bench train` reports them; summary.json holds them as "wall_seconds_by_part".
struct TimeBreakdown {
  double acting = 0;       ///< the training policy's forward passes while collecting (the warm-up's random draws)
  double environment = 0;  ///< reset and step of the training environments
  double expert = 0;       ///< the state expert's labels, queried at every observation
  double replay = 0;       ///< recording the episodes, storing them, sampling or packing the batches
  double update = 0;       ///< the agent's updates
  double evaluation = 0;   ///< the evaluation episodes
  double saving = 0;       ///< progress.csv, policy.cosil and checkpoint.cosil
  double process = 0;      ///< this process's wall time in the loop, which the parts above divide
  double sum() const { return acting + environment + expert + replay + update + evaluation + saving; }
};

struct TrainResult {
  std::vector<Evaluation> evaluations;
  Evaluation final_eval, best_eval;
  long env_steps = 0, episodes = 0, updates = 0;
  double wall_seconds = 0;
  double collection_seconds = 0;  ///< of wall_seconds, this process's time collecting training episodes (acting, env steps)
  /// CPU seconds of every thread of the processes that ran it (std::clock), summed across resumes up to the last
  /// checkpoint each one wrote, like wall_seconds; NaN when not known (resumed from a checkpoint written before
  /// cosil recorded it, or no processor clock).
  double cpu_seconds = 0;
  TimeBreakdown time;             ///< of wall_seconds, this process's time by part
  bool interrupted = false;
  std::string stopped;  ///< why the guard stopped the run (empty: it was not stopped)
};

namespace detail {
inline std::atomic<bool>& interrupt_flag() {
  static std::atomic<bool> flag{false};
  return flag;
}
extern "C" inline void cosil_on_sigint(int) { interrupt_flag().store(true); }

inline std::string format_double(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.10g", v);
  return buf;
}
}  // namespace detail

/// One evaluation episode: its return, its length and whether it succeeded.
struct EpisodeOutcome {
  double episode_return = 0;
  int length = 0;
  bool success = false;
};

namespace detail {
/// `n` more environments like `first`, for slots played beside it: copies of it where E can be copied (so that a
/// configured environment's settings carry), default-constructed ones where it can only be default-constructed.
/// False (nothing added) where E can be neither.
template <Env E>
bool add_environments_like(const E& first, int n, std::deque<E>& out) {
  if constexpr (std::copy_constructible<E>) {
    for (int i = 0; i < n; ++i) out.emplace_back(first);
    return true;
  } else if constexpr (std::default_initializable<E>) {
    for (int i = 0; i < n; ++i) out.emplace_back();
    return true;
  } else {
    return n == 0;
  }
}
}  // namespace detail

/// How an evaluation acts: the deterministic policy (argmax of the logits, tanh(m); §3.7), the default and what the
/// training loop's evaluations use, or a sample of the policy (softmax(logits), tanh(m + σ·ε)), the policy of the
/// training rollouts — to tell a policy that knows the task but loops when it acts greedily from one that does not
/// know it. TD3's policy has no distribution: sampled, it acts as deterministic.
enum class Acting { deterministic, sampled };

/// K episodes of `agent`'s policy (§3.7) played on the environments `envs` side by side, in episode order: each
/// environment plays one episode after another while episodes remain to be started, and with more than one
/// environment all those playing act with one batched forward per step where the agent has act_batch (every
/// learner and cosil::Policy; otherwise one act per environment). Episode i is reset by the i-th reset drawing from
/// `rng`, however many environments there are: deterministic acting draws nothing and an environment draws only
/// when it is reset (docs/domains.md §0), so episode i is the same episode with one environment or with K — up to
/// the rounding of a K-wide product instead of a 1-wide one, which can move a return in its last digits or, rarely,
/// flip an action between two equally good ones. Sampled acting gives every episode its own action stream, seeded
/// from `rng`'s state without advancing it and from the episode's index, so that it plays the same episodes as the
/// deterministic evaluation (the resets draw alike) and episode i alike with one environment or K, up to the same
/// rounding. With one environment the agent's act is called step by step.
template <class AgentT, Env E>
std::vector<EpisodeOutcome> play_evaluation_episodes(AgentT& agent, std::span<E* const> envs, int episodes, Rng& rng,
                                                     Acting acting = Acting::deterministic) {
  require(!envs.empty(), "evaluation environments", envs.size(), "must be at least one");
  using Action = action_t<E>;
  using Observation = observation_t<E>;
  using State = decltype(agent.initial_state());
  const bool sampled = acting == Acting::sampled;
  // a learner acts through act(…, deterministic, rng); a cosil::Policy through act (deterministic) or sample
  constexpr bool learner = requires(State& st, const Observation& o) { agent.act(st, o, true, rng); };
  constexpr bool learner_batch = requires(std::vector<State*> s, std::vector<const Observation*> o, std::vector<Rng*> r,
                                          std::vector<Action> a) { agent.act_batch(s, o, true, r, a); };
  constexpr bool policy_batch = requires(std::vector<State*> s, std::vector<const Observation*> o, std::vector<Action> a) {
    agent.act_batch(s, o, a);
  };
  constexpr bool policy_sample = requires(State& st, const Observation& o) { agent.sample(st, o, rng); };
  constexpr bool policy_sample_batch = requires(std::vector<State*> s, std::vector<const Observation*> o, std::vector<Rng*> r,
                                                std::vector<Action> a) { agent.sample_batch(s, o, r, a); };
  if (sampled && !(learner || policy_sample))
    require(false, "acting", "sampled", "needs an agent that can sample its policy (a learner, or one with sample())");
  const auto act_one = [&](State& state, const Observation& obs, Rng& actions_rng) {
    if constexpr (learner) return agent.act(state, obs, !sampled, sampled ? actions_rng : rng);
    else if constexpr (policy_sample) return sampled ? agent.sample(state, obs, actions_rng) : agent.act(state, obs);
    else return agent.act(state, obs);
  };
  // one batched forward per step for the environments playing, where the agent has one for this way of acting
  const bool batched = envs.size() > 1 && episodes > 1 && (learner_batch || (sampled ? policy_sample_batch : policy_batch));
  struct Slot {
    bool playing = false;
    int episode = 0, steps = 0;
    double episode_return = 0;
    State state;
    Observation obs{};
    Rng action_stream;  // sampled acting: this episode's own
  };
  // sampled: the action streams' seed is read from a copy of `rng`, which the resets alone advance, so that both
  // ways of acting play the same episodes (the tag keeps the streams apart from the resets' draws)
  const std::uint64_t actions_seed = sampled ? Rng(rng)() ^ 0x5A3D1E0C7B9F2486ULL : 0;
  std::vector<EpisodeOutcome> outcomes(static_cast<std::size_t>(std::max(episodes, 0)));
  std::vector<Slot> slots(std::min(envs.size(), outcomes.size()));
  int started = 0;
  const auto begin = [&](std::size_t i) {
    Slot& sl = slots[i];
    sl.playing = started < episodes;
    if (!sl.playing) return;
    sl.episode = started++;
    sl.state = agent.initial_state();
    sl.obs = envs[i]->reset(rng);
    sl.steps = 0;
    sl.episode_return = 0;
    if (sampled) sl.action_stream.reseed(actions_seed ^ (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(sl.episode + 1)));
  };
  for (std::size_t i = 0; i < slots.size(); ++i) begin(i);
  std::vector<State*> states;
  std::vector<const Observation*> observations;
  std::vector<Rng*> rngs;
  std::vector<std::size_t> playing;
  std::vector<Action> actions;
  for (;;) {
    states.clear();
    observations.clear();
    playing.clear();
    rngs.clear();
    for (std::size_t i = 0; i < slots.size(); ++i)
      if (slots[i].playing) {
        playing.push_back(i);
        states.push_back(&slots[i].state);
        observations.push_back(&slots[i].obs);
        rngs.push_back(sampled ? &slots[i].action_stream : &rng);
      }
    if (playing.empty()) break;
    if (batched) {
      if constexpr (learner_batch) agent.act_batch(states, observations, !sampled, rngs, actions);
      else if (sampled) {
        if constexpr (policy_sample_batch) agent.sample_batch(states, observations, rngs, actions);
      } else if constexpr (policy_batch) {
        agent.act_batch(states, observations, actions);
      }
    } else {
      actions.clear();
      for (std::size_t k = 0; k < playing.size(); ++k) actions.push_back(act_one(*states[k], *observations[k], *rngs[k]));
    }
    for (std::size_t k = 0; k < playing.size(); ++k) {
      const std::size_t i = playing[k];
      Slot& sl = slots[i];
      const Step<Observation> st = envs[i]->step(actions[k]);
      sl.episode_return += st.reward;
      sl.obs = st.observation;
      ++sl.steps;
      if (st.done() || sl.steps >= envs[i]->episode_limit()) {
        outcomes[static_cast<std::size_t>(sl.episode)] = {sl.episode_return, sl.steps, st.success};
        begin(i);
      }
    }
  }
  return outcomes;
}

/// The means of K evaluation episodes, summed in episode order.
inline Evaluation summarize_evaluation(const std::vector<EpisodeOutcome>& outcomes) {
  Evaluation ev;
  const double k = static_cast<double>(outcomes.size());
  for (const auto& o : outcomes) {
    ev.mean_return += o.episode_return / k;
    ev.success_rate += (o.success ? 1.0 : 0.0) / k;
    ev.mean_length += static_cast<double>(o.length) / k;
  }
  return ev;
}

/// Evaluation: K episodes of `agent`'s deterministic policy (§3.7; or sampled, Acting) on `env`, one after another.
/// `agent` is any Agent, or a deployable cosil::Policy.
template <class AgentT, Env E>
Evaluation evaluate(AgentT& agent, E& env, int episodes, Rng& rng, Acting acting = Acting::deterministic) {
  E* const one[] = {&env};
  return summarize_evaluation(play_evaluation_episodes(agent, std::span<E* const>(one), episodes, rng, acting));
}

/// The same K episodes on several environments side by side, one batched forward per step
/// (play_evaluation_episodes).
template <class AgentT, Env E>
Evaluation evaluate(AgentT& agent, std::span<E* const> envs, int episodes, Rng& rng, Acting acting = Acting::deterministic) {
  return summarize_evaluation(play_evaluation_episodes(agent, envs, episodes, rng, acting));
}

/// The training loop. `Labels` is rollout::ExpertLabels<X> (the expert is queried) or rollout::NoLabels; the
/// constructors choose it, so `Trainer(agent, env, eval_env, expert, config)` and
/// `Trainer(agent, env, eval_env, config)` both deduce.
template <Agent AgentT, Env E, class Labels>
class Trainer {
 public:
  using ReplayT = EpisodeReplay<observation_space_t<E>, action_space_t<E>>;
  using EpisodeT = typename ReplayT::EpisodeT;
  static_assert(std::is_same_v<typename AgentT::Space, action_space_t<E>>,
                "cosil::Trainer: the agent's ActionSpace is not the environment's");

  /// With a state expert: for every method, required by those with needs_expert. `describe_json` writes the
  /// run's configuration into summary.json (a JSON object's members).
  template <class X>
    requires Expert<X, E> && std::is_same_v<Labels, rollout::ExpertLabels<X>>
  Trainer(AgentT& agent, E& env, E& eval_env, X expert, TrainConfig config, std::string describe_json = "")
      : Trainer(agent, env, eval_env, Labels{std::move(expert)}, std::move(config), std::move(describe_json), 0) {}

  /// Without an expert: only for methods that do not need one (SAC, TD3, their Markovian forms).
  Trainer(AgentT& agent, E& env, E& eval_env, TrainConfig config, std::string describe_json = "")
    requires std::is_same_v<Labels, rollout::NoLabels>
      : Trainer(agent, env, eval_env, Labels{}, std::move(config), std::move(describe_json), 0) {
    static_assert(!AgentT::needs_expert,
                  "cosil::Trainer: this method learns from a state expert (needs_expert): train it on a PrivilegedEnv "
                  "and pass an Expert of that environment");
  }

  long total_env_steps() const { return total_; }
  const ReplayT& replay() const { return replay_; }

  /// Trains to the budget, or, with config.resume, continues the run in config.out from its checkpoint (the
  /// last complete one: checkpoint.cosil, else checkpoint.prev.cosil) to exactly the results the run would have
  /// had uninterrupted (docs/reliability.md §1). Resuming a finished run changes nothing and returns its result.
  TrainResult run() {
    std::optional<RunFolderLock> lock;  // one run per folder (cosil/train/run_folder.hpp)
    if (!config_.out.empty()) lock.emplace(config_.out);
    if (config_.resume) restore();
    if (phase_ == Phase::finished) return result_;
    auto& stop = detail::interrupt_flag();
    stop.store(false);
    auto previous = std::signal(SIGINT, detail::cosil_on_sigint);
    auto previous_term = std::signal(SIGTERM, detail::cosil_on_sigint);
    process_start_ = now();
    start_ = process_start_ - elapsed_;
    cpu_start_ = cpu_now() - cpu_elapsed_;  // NaN stays NaN: not known
    terminal_ = config_.progress_line && ::isatty(STDERR_FILENO);

    // The schedule (docs/algorithms.md §3.6) as resumable steps: every point at which the loop can stop —
    // Ctrl-C, a checkpoint followed by a kill — is a position (phase_, iteration_open_, pending_updates_) from
    // which it continues exactly. An episode interrupted mid-way is dropped and its random draws given back.
    const auto halted = [&] { return stop.load() || !result_.stopped.empty(); };
    if constexpr (on_policy) {
      run_on_policy(halted);
    } else {
      if (phase_ == Phase::warmup) {  // uniform-random episodes, then one burst of updates
        while (env_steps_ < static_cast<long>(config_.warmup_episodes) * limit_ && env_steps_ < total_ && !halted()) collect(true);
        if (!halted()) {
          pending_updates_ = static_cast<long>(std::floor(static_cast<double>(env_steps_) * config_.updates_per_step));
          phase_ = Phase::warmup_updates;
        }
      }
      if (phase_ == Phase::warmup_updates) {
        run_updates();
        if (!halted()) {
          maybe_evaluate();
          phase_ = Phase::iterating;
        }
      }
      while (phase_ == Phase::iterating && !halted()) {
        if (!iteration_open_) {  // one episode of the training policy (or one per environment: envs) opens an iteration
          if (env_steps_ >= total_) break;
          const long length = config_.envs > 1 ? collect_rollout(off_policy_rollout_episodes()) : collect(false);
          if (length == 0) break;  // dropped (interrupted, or a non-finite observation stopped the run)
          learner_.set_progress(env_steps_, total_);
          pending_updates_ = std::max(1L, static_cast<long>(std::ceil(config_.updates_per_step * length)));
          iteration_open_ = true;
        }
        run_updates();
        if (halted()) break;
        ++iteration_;
        iteration_open_ = false;
        maybe_evaluate();
        if (iteration_ % config_.checkpoint_every == 0) checkpoint();
      }
    }
    result_.interrupted = stop.load();
    // a stopped run's networks are neither evaluated nor saved; an interrupted one is saved where it is, and
    // --resume continues it; a finished one has its last evaluation at the end of the budget
    if (result_.stopped.empty()) {
      if (!result_.interrupted) {
        if (result_.evaluations.empty() || result_.evaluations.back().env_steps != env_steps_) evaluate_now();
        phase_ = Phase::finished;
      }
      checkpoint();
    }
    fill_totals(now() - start_, cpu_now() - cpu_start_);
    write_summary();
    if (terminal_) std::fprintf(stderr, "\n");
    std::signal(SIGINT, previous);
    std::signal(SIGTERM, previous_term);
    return result_;
  }

 private:
  Trainer(AgentT& agent, E& env, E& eval_env, Labels labels, TrainConfig config, std::string describe_json, int)
      : learner_(agent), env_(env), eval_env_(eval_env), labels_(std::move(labels)), config_(std::move(config)),
        describe_(std::move(describe_json)), replay_(config_.replay_capacity), rng_(config_.seed),
        eval_rng_(config_.seed + 1) {
    config_.validate();
    limit_ = env_.episode_limit();
    require(limit_ >= 1, "episode_limit", limit_, "must be >= 1");
    total_ = config_.env_steps > 0 ? config_.env_steps
                                   : static_cast<long>(limit_) * (config_.warmup_episodes + config_.iterations);
    learner_.reserve(config_.batch_episodes * (limit_ + 1));
    if (config_.envs > 1) {
      require(detail::add_environments_like(env_, config_.envs - 1, slot_envs_), "envs", config_.envs,
              "needs an environment type that can be copied or default-constructed (one per slot)");
      for (int i = 1; i < config_.envs; ++i) slot_rngs_.emplace_back(config_.seed ^ (0x9E3779B97F4A7C15ULL * static_cast<std::uint64_t>(i)));
    }
    // the evaluation's environments side by side (play_evaluation_episodes): min(eval_envs, K) where E can be copied
    // or default-constructed, else one at a time
    const int eval_slots = std::min(config_.eval_envs, config_.eval_episodes);
    eval_envs_.push_back(&eval_env_);
    if (detail::add_environments_like(eval_env_, eval_slots - 1, eval_slot_envs_)) {
      for (E& e : eval_slot_envs_) eval_envs_.push_back(&e);
    } else {
      require(config_.eval_envs <= 1, "eval_envs", config_.eval_envs,
              "needs an environment type that can be copied or default-constructed (one per evaluation slot)");
    }
    if constexpr (on_policy)  // the rollout lives in replay_: an eviction would drop part of it
      require(config_.replay_capacity >= static_cast<long>(config_.batch_episodes) * limit_, "replay_capacity", config_.replay_capacity,
              detail::concat("is below one rollout of an on-policy method (batch_episodes x episode limit = ", config_.batch_episodes,
                             " x ", limit_, ")"));
    // an asymmetric critic reads the true state: every observation's is recorded with it (§3.2)
    if constexpr (requires { agent.critic_state_size(); }) {
      if (agent.critic_state_size() > 0) {
        if constexpr (FeaturedEnv<E>) {
          require(agent.critic_state_size() == state_feature_size_v<E>, "critic state features", agent.critic_state_size(),
                  "differ from this environment's state features (build the agent with for_env<Env>())");
          record_states_ = true;
        } else {
          require(false, "critic_input", "history+state",
                  "this environment exposes no state with features (cosil/core/state_features.hpp)");
        }
      }
    }
  }

  static constexpr bool on_policy = AgentT::sampling == Sampling::on_policy;
  /// The on-policy methods with continuous actions keep each action's pre-squash sample u (ActingState::sample)
  /// with the episode: their likelihood ratio is a density of u (docs/algorithms.md §2.13).
  static constexpr bool records_behaviour = on_policy && !AgentT::Space::is_discrete;

  /// The on-policy schedule (docs/algorithms.md §2.13): no warm-up and no replay; each iteration collects B whole
  /// episodes with the training policy into replay_ (which then holds only that rollout, and is checkpointed with
  /// it, so a run interrupted mid-rollout resumes it exactly), refreshes the schedules, runs one update on them and
  /// drops them. The last rollout is completed even where it passes the step budget.
  template <class Halted>
  void run_on_policy(const Halted& halted) {
    if (phase_ == Phase::warmup || phase_ == Phase::warmup_updates) phase_ = Phase::iterating;
    while (phase_ == Phase::iterating && !halted()) {
      if (!iteration_open_) {
        if (replay_.episodes() == 0 && env_steps_ >= total_) break;
        if (config_.envs > 1) {
          if (collect_rollout(config_.batch_episodes) == 0) return;  // dropped whole (interrupted), or stopped by a non-finite observation
        } else {
          while (static_cast<int>(replay_.episodes()) < config_.batch_episodes)
            if (collect(false) == 0) return;  // dropped (interrupted, or a non-finite observation stopped the run)
        }
        learner_.set_progress(env_steps_, total_);
        pending_updates_ = 1;
        iteration_open_ = true;
      }
      run_updates();
      if (halted()) break;
      ++iteration_;
      iteration_open_ = false;
      replay_.clear();
      maybe_evaluate();
      if (iteration_ % config_.checkpoint_every == 0) checkpoint();
    }
  }

  /// The random stream of environment slot i of a rollout with envs > 1: slot 0 is the loop's own (rng_), slot i
  /// its own stream, seeded from the run's seed and i.
  Rng& slot_rng(int i) { return i == 0 ? rng_ : slot_rngs_[static_cast<std::size_t>(i - 1)]; }
  E& slot_env(int i) { return i == 0 ? env_ : slot_envs_[static_cast<std::size_t>(i - 1)]; }

  /// An off-policy iteration with envs = N plays one episode per environment, but no more than the budget can
  /// still take: min(N, ⌈remaining steps / episode limit⌉), so the budget is passed by less than one episode, as
  /// with one environment.
  int off_policy_rollout_episodes() const {
    const long remaining = total_ - env_steps_;
    return static_cast<int>(std::clamp((remaining + limit_ - 1) / limit_, 1L, static_cast<long>(config_.envs)));
  }

  /// `count` whole episodes from `envs` environments stepped together, one batched forward of the training
  /// policy per step (the rollout policy's batch, Agent::act_batch): each slot plays episodes with its own
  /// environment and random stream while episodes remain to be started; episodes enter the replay in the order
  /// they end (deterministic for a fixed `envs`), all of them once the last has ended. A rollout that is
  /// interrupted, or stopped by a non-finite observation or reward (named by environment and t), is dropped whole —
  /// every stream, the step and episode counts put back — so a resumed run collects it again exactly. Returns the
  /// steps collected; 0 when dropped.
  long collect_rollout(int count) {
    if constexpr (requires(std::vector<typename AgentT::ActingState*> st, std::vector<const observation_t<E>*> o,
                           std::vector<Rng*> r, std::vector<action_t<E>> a) { learner_.act_batch(st, o, false, r, a); }) {
      const Stopwatch timer{collect_seconds_};
      const int N = config_.envs;
      const Rng rng_before = rng_;
      const std::vector<Rng> slots_before = slot_rngs_;
      const long steps_before = env_steps_, episodes_before = episodes_;
      const auto policy = rollout::training_policy(learner_);
      struct Slot {
        bool active = false;
        int steps = 0;
        observation_t<E> obs{};
        typename AgentT::ActingState state;
        EpisodeT episode;
      };
      std::vector<Slot> slots(static_cast<std::size_t>(N));
      std::vector<EpisodeT> ended;  // in the order they end; into the replay when the rollout is complete
      ended.reserve(static_cast<std::size_t>(count));
      int started = 0;
      // dropped (interrupted, or a non-finite observation): the streams and counts as before the rollout
      const auto give_back = [&] {
        rng_ = rng_before;
        slot_rngs_ = slots_before;
        env_steps_ = steps_before;
        episodes_ = episodes_before;
        return 0L;
      };
      const auto sound = [&](const auto& o, double reward, int t, int i) {  // named from the rollout's start
        return environment_sound(o, reward, [&] {
          return detail::concat(" in environment ", i, " at t = ", t, " of the rollout that began after environment step ",
                                steps_before, " (episode ", episodes_before + 1, " on)");
        });
      };
      const auto begin = [&](int i) {
        Slot& sl = slots[static_cast<std::size_t>(i)];
        sl.obs = timed(time_.environment, [&] { return slot_env(i).reset(slot_rng(i)); });
        if (!sound(sl.obs, 0.0, 0, i)) return false;
        const auto expert = timed(time_.expert, [&] { return labels_(slot_env(i)); });
        timed(time_.replay, [&] {
          sl.episode.begin(sl.obs, expert);
          record_state(sl.episode, slot_env(i));
        });
        sl.state = learner_.initial_state();
        sl.steps = 0;
        sl.active = true;
        ++started;
        return true;
      };
      for (int i = 0; i < std::min(N, count); ++i)
        if (!begin(i)) return give_back();
      std::vector<typename AgentT::ActingState*> states;
      std::vector<const observation_t<E>*> observations;
      std::vector<Rng*> rngs;
      std::vector<int> active;
      std::vector<action_t<E>> actions;
      while (static_cast<int>(ended.size()) < count) {
        if (detail::interrupt_flag().load()) return give_back();  // the rollout is collected again on resume
        states.clear();
        observations.clear();
        rngs.clear();
        active.clear();
        for (int i = 0; i < N; ++i) {
          Slot& sl = slots[static_cast<std::size_t>(i)];
          if (!sl.active) continue;
          active.push_back(i);
          states.push_back(&sl.state);
          observations.push_back(&sl.obs);
          rngs.push_back(&slot_rng(i));
        }
        timed(time_.acting, [&] { policy.batch(learner_, states, observations, rngs, actions); });
        for (std::size_t k = 0; k < active.size(); ++k) {
          const int i = active[k];
          Slot& sl = slots[static_cast<std::size_t>(i)];
          const auto st = timed(time_.environment, [&] { return slot_env(i).step(actions[k]); });
          ++sl.steps;
          if (!sound(st.observation, st.reward, sl.steps, i)) return give_back();
          const auto expert = timed(time_.expert, [&] { return labels_(slot_env(i)); });
          {
            const Stopwatch watch{time_.replay};
            sl.episode.record(actions[k], st.reward, st.terminated, st.observation, expert);
            if constexpr (records_behaviour) sl.episode.record_behaviour(sl.state.sample);
            record_state(sl.episode, slot_env(i));
          }
          sl.obs = st.observation;
          if (st.done() || sl.steps >= limit_) {
            sl.episode.success = st.success;
            ended.push_back(std::move(sl.episode));
            env_steps_ += sl.steps;
            ++episodes_;
            sl.active = false;
            if (started < count && !begin(i)) return give_back();
          }
        }
      }
      timed(time_.replay, [&] {
        for (EpisodeT& e : ended) replay_.add(std::move(e));
      });
      return env_steps_ - steps_before;
    } else {
      require(false, "envs", config_.envs, "this method acts in one environment at a time (no act_batch)");
      return 0;
    }
  }

  /// The true state's features of `env` after reset() or step(), into `episode`, for an asymmetric critic.
  void record_state(EpisodeT& episode, const E& env) {
    if constexpr (FeaturedEnv<E>)
      if (record_states_) episode.record_state(state_features(env.state()));
  }

  static double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }
  /// This process's processor time, every thread's (std::clock: CLOCK_PROCESS_CPUTIME_ID on Linux); NaN without one.
  static double cpu_now() {
    const std::clock_t c = std::clock();
    return c == static_cast<std::clock_t>(-1) ? std::nan("") : static_cast<double>(c) / CLOCKS_PER_SEC;
  }

  /// One episode (uniform-random or the agent's training policy), stored whole; returns its length, or 0 when it
  /// was dropped: interrupted (its random draws are given back, so that a resumed run collects it again exactly)
  /// or stopped by a non-finite observation or reward.
  /// Adds the wall time of its scope to `total` (collect_seconds_, a part of time_).
  struct Stopwatch {
    double& total;
    double start = now();
    ~Stopwatch() { total += now() - start; }
  };
  /// f() with its wall time added to `total`; returns what f returns.
  template <class F>
  static decltype(auto) timed(double& total, F&& f) {
    const Stopwatch watch{total};
    return f();
  }

  int collect(bool random) {
    const Stopwatch timer{collect_seconds_};
    const Rng before = rng_;
    auto obs = timed(time_.environment, [&] { return env_.reset(rng_); });
    if (!environment_sound(obs, 0.0, 0)) return 0;
    {
      const auto expert = timed(time_.expert, [&] { return labels_(env_); });
      const Stopwatch watch{time_.replay};
      episode_.begin(obs, expert);
      record_state(episode_, env_);
    }
    auto state = learner_.initial_state();
    const auto policy = rollout::training_policy(learner_);
    int steps = 0;
    Step<observation_t<E>> st{};
    do {
      const auto a = timed(time_.acting, [&] {
        return random ? rollout::UniformRandom{}(learner_, state, obs, rng_) : policy(learner_, state, obs, rng_);
      });
      timed(time_.environment, [&] { st = env_.step(a); });
      ++steps;
      if (!environment_sound(st.observation, st.reward, steps)) return 0;
      const auto expert = timed(time_.expert, [&] { return labels_(env_); });
      {
        const Stopwatch watch{time_.replay};
        episode_.record(a, st.reward, st.terminated, st.observation, expert);
        if constexpr (records_behaviour) episode_.record_behaviour(state.sample);
        record_state(episode_, env_);
      }
      obs = st.observation;
    } while (!st.done() && steps < limit_ && !detail::interrupt_flag().load());
    if (detail::interrupt_flag().load() && !st.done() && steps < limit_) {
      rng_ = before;
      return 0;
    }
    episode_.success = st.success;
    timed(time_.replay, [&] { replay_.add(episode_); });
    env_steps_ += steps;
    ++episodes_;
    return steps;
  }

  /// The pending updates of the current step, each on a fresh batch; stops early (with the rest still pending)
  /// when interrupted or when the guard stops the run.
  void run_updates() {
    constexpr std::size_t K = AgentT::statistic_names.size();
    while (pending_updates_ > 0 && !detail::interrupt_flag().load()) {
      timed(time_.replay, [&] {
        if constexpr (on_policy) {
          all_episodes_.resize(replay_.episodes());
          std::iota(all_episodes_.begin(), all_episodes_.end(), std::size_t{0});
          replay_.pack_episodes(all_episodes_, batch_);
        } else if constexpr (AgentT::sampling == Sampling::transitions) {
          replay_.sample_transitions(config_.batch_episodes, rng_, batch_);
        } else {
          replay_.sample(config_.batch_episodes, rng_, batch_);
        }
      });
      const Statistics s = timed(time_.update, [&] { return learner_.update(batch_); });
      require(s.size() == static_cast<int>(K), "statistics of an update", s.size(), "differ from the method's statistic_names");
      ++updates_;
      --pending_updates_;
      if (!guard(s)) return;
      for (std::size_t k = 0; k < K; ++k) sums_[k] += s[static_cast<int>(k)].value;
      ++sum_count_;
      if (terminal_ && (updates_ % 20 == 0)) progress_line();
    }
  }

  /// False (and the run stopped, naming what) when an update produced a non-finite statistic or parameter.
  bool guard(const Statistics& s) {
    for (int k = 0; k < s.size(); ++k)
      if (!std::isfinite(s[k].value)) {
        result_.stopped = detail::concat("non-finite ", s[k].name, " = ", s[k].value, " at update ", updates_, " (method ",
                                         AgentT::method, ")");
        return false;
      }
    if (const std::string_view p = learner_.non_finite_parameter(); !p.empty()) {
      result_.stopped = detail::concat("non-finite parameter ", p, " after update ", updates_, " (method ", AgentT::method, ")");
      return false;
    }
    return true;
  }

  /// False (and the run stopped, naming the step) when the environment returned a non-finite observation or
  /// reward; `t` is the step within the episode (0: the reset).
  template <class Observation>
  bool environment_sound(const Observation& o, double reward, int t) {
    return environment_sound(o, reward, [&] {
      return detail::concat(" at environment step ", env_steps_ + t, " (episode ", episodes_ + 1, ", t = ", t, ")");
    });
  }
  /// The same, with `where()` naming the place.
  template <class Observation, class Where>
  bool environment_sound(const Observation& o, double reward, const Where& where) {
    if (const std::string bad = detail::first_non_finite(o); !bad.empty()) {  // cosil/core/check_env.hpp
      result_.stopped = "non-finite " + bad + where();
      return false;
    }
    if (!std::isfinite(reward)) {
      result_.stopped = detail::concat("non-finite reward = ", reward, where());
      return false;
    }
    return true;
  }

  void maybe_evaluate() {
    const long i = env_steps_ / limit_;
    if (on_policy || config_.envs > 1) {  // a rollout can pass several multiples of eval_interval at once
      if (last_eval_iteration_ < 0 || i / config_.eval_interval != last_eval_iteration_ / config_.eval_interval) evaluate_now();
    } else if (i != last_eval_iteration_ && i % config_.eval_interval == 0) {
      evaluate_now();
    }
  }

  void evaluate_now() {
    last_eval_iteration_ = env_steps_ / limit_;
    Evaluation ev = timed(time_.evaluation, [&] { return evaluate(learner_, std::span<E* const>(eval_envs_), config_.eval_episodes, eval_rng_); });
    ev.env_steps = env_steps_;
    ev.episodes = episodes_;
    ev.updates = updates_;
    ev.wall_seconds = now() - start_;
    const double n = sum_count_ ? static_cast<double>(sum_count_) : std::nan("");
    for (std::size_t k = 0; k < AgentT::statistic_names.size(); ++k) {
      ev.statistics.push_back(sums_[k] / n);
      sums_[k] = 0;
    }
    sum_count_ = 0;
    result_.evaluations.push_back(ev);
    result_.final_eval = ev;
    if (result_.evaluations.size() == 1 || ev.success_rate > result_.best_eval.success_rate ||
        (ev.success_rate == result_.best_eval.success_rate && ev.mean_return > result_.best_eval.mean_return))
      result_.best_eval = ev;
    timed(time_.saving, [&] { write_progress(); });
    if (terminal_) progress_line();
  }

  static std::string progress_header() {
    std::string h = "env_step,episodes,updates,wall_s,eval_return,eval_success,eval_length";
    for (const char* name : AgentT::statistic_names) h += std::string(",") + name;
    return h;
  }

  void write_progress() const {
    if (config_.out.empty()) return;
    std::ostringstream csv;
    csv << progress_header() << "\n";
    for (const auto& e : result_.evaluations) {
      csv << e.env_steps << ',' << e.episodes << ',' << e.updates << ',' << detail::format_double(e.wall_seconds) << ','
          << detail::format_double(e.mean_return) << ',' << detail::format_double(e.success_rate) << ','
          << detail::format_double(e.mean_length);
      for (double v : e.statistics) csv << ',' << detail::format_double(v);
      csv << '\n';
    }
    const std::string text = csv.str();
    io::write_atomically(config_.out / "progress.csv", std::vector<unsigned char>(text.begin(), text.end()));
  }

  static std::string eval_json(const Evaluation& e) {
    std::ostringstream j;
    j << "{\"env_step\": " << e.env_steps << ", \"return\": " << detail::format_double(e.mean_return)
      << ", \"success\": " << detail::format_double(e.success_rate) << ", \"length\": " << detail::format_double(e.mean_length) << "}";
    return j.str();
  }

  void write_summary() const {
    if (config_.out.empty()) return;
    std::ostringstream j;
    const double wall = result_.wall_seconds;
    j << "{\n  \"cosil_version\": \"" << version << "\",\n  \"build_flags\": \"" << COSIL_BUILD_FLAGS << "\",\n  \"agent\": \""
      << AgentT::method << "\",\n";
    if (!describe_.empty()) j << "  " << describe_ << ",\n";
    j << "  \"seed\": " << config_.seed << ",\n  \"threads\": " << nn::num_threads()
      << ",\n  \"products\": \"" << (nn::bf16_products() ? "bf16" : "fp32") << "\",\n  \"env_steps_budget\": " << total_
      << ",\n  \"env_steps\": " << result_.env_steps << ",\n  \"episodes\": " << result_.episodes << ",\n  \"updates\": " << result_.updates
      << ",\n  \"wall_seconds\": " << detail::format_double(wall)
      << ",\n  \"collection_wall_seconds\": " << detail::format_double(result_.collection_seconds)
      << ",\n  \"cpu_seconds\": " << (std::isfinite(result_.cpu_seconds) ? detail::format_double(result_.cpu_seconds) : std::string("null"))
      << ",\n  \"wall_seconds_by_part\": " << time_json(result_.time)
      << ",\n  \"updates_per_second\": " << detail::format_double(wall > 0 ? result_.updates / wall : 0.0)
      << ",\n  \"env_steps_per_second\": " << detail::format_double(wall > 0 ? result_.env_steps / wall : 0.0)
      << ",\n  \"replay_bytes_per_transition\": " << detail::format_double(replay_.bytes_per_transition())
      << ",\n  \"interrupted\": " << (result_.interrupted ? "true" : "false")
      << ",\n  \"stopped\": " << (result_.stopped.empty() ? std::string("null") : record::json(result_.stopped))
      << ",\n  \"final_eval\": " << eval_json(result_.final_eval) << ",\n  \"best_eval\": " << eval_json(result_.best_eval) << "\n}\n";
    const std::string text = j.str();
    io::write_atomically(config_.out / "summary.json", std::vector<unsigned char>(text.begin(), text.end()));
  }

  void fill_totals(double wall_seconds, double cpu_seconds) {
    result_.env_steps = env_steps_;
    result_.episodes = episodes_;
    result_.updates = updates_;
    result_.wall_seconds = wall_seconds;
    result_.cpu_seconds = cpu_seconds;
    result_.collection_seconds = collect_seconds_;
    result_.time = time_;
    // this process's share, at the same instant as the wall time (0 before run() started: a restore)
    result_.time.process = process_start_ > 0 ? wall_seconds - (process_start_ - start_) : 0.0;
  }

  /// One line (the resume tests and scripts drop lines with wall-clock fields by name): each part, and "other" =
  /// this process's wall time that none of them covers (the loop itself, progress lines, the summary).
  static std::string time_json(const TimeBreakdown& t) {
    std::ostringstream j;
    j << "{\"acting\": " << detail::format_double(t.acting) << ", \"environment\": " << detail::format_double(t.environment)
      << ", \"expert\": " << detail::format_double(t.expert) << ", \"replay\": " << detail::format_double(t.replay)
      << ", \"update\": " << detail::format_double(t.update) << ", \"evaluation\": " << detail::format_double(t.evaluation)
      << ", \"saving\": " << detail::format_double(t.saving) << ", \"other\": " << detail::format_double(t.process - t.sum()) << "}";
    return j.str();
  }

  /// policy.cosil, then checkpoint.cosil: the agent's sections (Agent::write_checkpoint) and the loop's, written
  /// atomically with the one before kept as checkpoint.prev.cosil (docs/reliability.md §1).
  void checkpoint() {
    if (config_.out.empty()) return;
    const Stopwatch watch{time_.saving};
    learner_.save_policy(config_.out / "policy.cosil");
    elapsed_ = now() - start_;
    cpu_elapsed_ = cpu_now() - cpu_start_;
    CheckpointWriter w;
    learner_.write_checkpoint(w);
    w.section("train.identity").put_text(identity());
    io::Bytes& sc = w.section("train.schedule");
    sc.put_le<std::uint8_t>(static_cast<std::uint8_t>(phase_));
    sc.put_le<std::uint8_t>(iteration_open_ ? 1 : 0);
    for (const long v : {pending_updates_, iteration_, env_steps_, episodes_, updates_, total_, last_eval_iteration_, sum_count_})
      sc.put_le<std::int64_t>(v);
    sc.put_f64(elapsed_);
    sc.put_le<std::uint32_t>(static_cast<std::uint32_t>(sums_.size()));
    for (const double v : sums_) sc.put_f64(v);
    io::Bytes& random = w.section("train.random");
    put_rng(random, rng_);
    put_rng(random, eval_rng_);
    for (const Rng& r : slot_rngs_) put_rng(random, r);  // envs > 1: the slots' streams
    io::Bytes& rows = w.section("train.rows");
    rows.put_le<std::uint64_t>(result_.evaluations.size());
    for (const auto& e : result_.evaluations) put_evaluation(rows, e);
    put_evaluation(rows, result_.final_eval);
    put_evaluation(rows, result_.best_eval);
    replay_.save(w.section("train.replay"));
    w.section("train.cpu").put_f64(cpu_elapsed_);  // its own section: checkpoints written before it still resume
    if (replay_.has_behaviour()) replay_.save_behaviour(w.section("train.replay.behaviour"));
    io::write_atomically_keeping_previous(config_.out / "checkpoint.cosil", config_.out / "checkpoint.prev.cosil", w.encode());
  }

  /// What a checkpoint must agree with to be resumed by this trainer: the method, the thread count (the engine's
  /// sums are split by thread, so another count gives other rounding), the loop's settings and the caller's
  /// description of the run (the program's run configuration), one "key = value" per line.
  std::string identity() const {
    std::string text = std::string("method = ") + AgentT::method + "\nthreads = " + std::to_string(nn::num_threads()) + "\n";
    if (nn::bf16_products()) text += "products = bf16\n";  // only then: checkpoints written before bf16 existed still match
    record::append_lines(config_, text);
    return text + "run = " + describe_ + "\n";
  }

  static void put_evaluation(io::Bytes& b, const Evaluation& e) {
    for (const long v : {e.env_steps, e.episodes, e.updates}) b.put_le<std::int64_t>(v);
    for (const double v : {e.wall_seconds, e.mean_return, e.success_rate, e.mean_length}) b.put_f64(v);
    b.put_le<std::uint32_t>(static_cast<std::uint32_t>(e.statistics.size()));
    for (const double v : e.statistics) b.put_f64(v);
  }
  static Evaluation get_evaluation(io::Reader& r) {
    Evaluation e;
    for (long* v : {&e.env_steps, &e.episodes, &e.updates}) *v = static_cast<long>(r.get_le<std::int64_t>());
    for (double* v : {&e.wall_seconds, &e.mean_return, &e.success_rate, &e.mean_length}) *v = r.get_f64();
    const auto k = r.get_le<std::uint32_t>();
    if (k != 0 && k != AgentT::statistic_names.size())
      throw IoError(r.what + ": an evaluation row of " + std::to_string(k) + " statistics, the method reports " +
                    std::to_string(AgentT::statistic_names.size()));
    for (std::uint32_t i = 0; i < k; ++i) e.statistics.push_back(r.get_f64());
    return e;
  }

 public:
  /// Loads the run's last complete checkpoint for resuming (run() calls it when config.resume, once): the
  /// agent's state, the schedule's position, the random streams, the rows written so far and the replay buffer;
  /// progress.csv is rewritten from those rows. checkpoint.cosil is used when it is sound, else
  /// checkpoint.prev.cosil; a checkpoint of another method or configuration, or of another thread count, is
  /// refused naming the difference. Returns a line saying what was resumed.
  std::string restore() {
    if (restored_) return restore_note_;
    require(!config_.out.empty(), "resume", "true", "needs the run folder (TrainConfig::out)");
    std::string why;
    for (const char* name : {"checkpoint.cosil", "checkpoint.prev.cosil"}) {
      const auto path = config_.out / name;
      std::optional<CheckpointReader> reader;
      try {
        reader.emplace(CheckpointReader::read(path));
      } catch (const IoError& e) {  // missing, torn or corrupt: the previous one may be sound
        why += std::string(why.empty() ? "" : "; ") + e.what();
        continue;
      }
      load(*reader);
      restored_ = true;
      restore_note_ = detail::concat("resumed ", config_.out.string(), " from ", name, " at env step ", env_steps_, " of ", total_,
                                     " (", updates_, " updates, ", result_.evaluations.size(), " evaluations)",
                                     phase_ == Phase::finished ? ": the run had finished" : "",
                                     why.empty() ? std::string() : " (" + why + ")");
      return restore_note_;
    }
    throw IoError("cannot resume " + config_.out.string() + ": " + why +
                  " (a run killed before its first checkpoint starts again: cosil train --overwrite)");
  }

 private:
  void load(const CheckpointReader& r) {
    {
      io::Reader id = r.section("train.identity");
      const std::string stored = id.get_text(1 << 20), mine = identity();
      id.expect_end();
      if (stored != mine) {  // name the first line that differs
        std::istringstream a(stored), b(mine);
        std::string la, lb;
        while (true) {
          const bool ga = static_cast<bool>(std::getline(a, la)), gb = static_cast<bool>(std::getline(b, lb));
          if (!ga || !gb || la != lb) break;
        }
        if (la.rfind("threads = ", 0) == 0 && lb.rfind("threads = ", 0) == 0)
          throw Error(r.what() + ": written with " + la + ", this process has " + lb +
                      " (the engine's sums are split by thread: resume with the same thread count)");
        throw Error(r.what() + ": written by another run configuration: its '" + la + "', this run's '" + lb + "'");
      }
    }
    io::Reader sc = r.section("train.schedule");
    const auto phase = sc.get_le<std::uint8_t>(), open = sc.get_le<std::uint8_t>();
    long v[8];
    for (long& x : v) x = static_cast<long>(sc.get_le<std::int64_t>());
    const double elapsed = sc.get_f64();
    const auto k = sc.get_le<std::uint32_t>();
    if (phase > static_cast<std::uint8_t>(Phase::finished) || open > 1 || k != sums_.size() || v[5] != total_ ||
        std::any_of(v, v + 8, [](long x) { return x < -1; }))
      throw IoError(sc.what + ": a schedule position out of range (corrupt)");
    decltype(sums_) sums{};
    for (double& x : sums) x = sc.get_f64();
    sc.expect_end();
    io::Reader random = r.section("train.random");
    Rng rng, eval_rng;
    get_rng(random, rng);
    get_rng(random, eval_rng);
    std::vector<Rng> slot_rngs(slot_rngs_.size());
    for (Rng& s : slot_rngs) get_rng(random, s);
    random.expect_end();
    io::Reader rows = r.section("train.rows");
    const auto count = rows.get_count(60, "evaluation rows");  // a row takes at least 60 bytes
    std::vector<Evaluation> evaluations;
    for (std::uint64_t i = 0; i < count; ++i) evaluations.push_back(get_evaluation(rows));
    const Evaluation final_eval = get_evaluation(rows), best_eval = get_evaluation(rows);
    rows.expect_end();
    io::Reader replay = r.section("train.replay");
    replay_.load(replay);
    replay.expect_end();
    if (r.has("train.replay.behaviour")) {
      io::Reader behaviour = r.section("train.replay.behaviour");
      replay_.load_behaviour(behaviour);
      behaviour.expect_end();
    }
    double cpu_elapsed = std::nan("");  // a checkpoint from before cpu_seconds: not known from here on
    if (r.has("train.cpu")) {
      io::Reader cpu = r.section("train.cpu");
      cpu_elapsed = cpu.get_f64();
      cpu.expect_end();
      if (!(cpu_elapsed >= 0) && !std::isnan(cpu_elapsed)) throw IoError(cpu.what + ": a negative CPU time (corrupt)");
    }
    if (records_behaviour && replay_.episodes() > 0 && !replay_.has_behaviour())
      throw IoError(r.what() + ": its rollout has no pre-squash action samples (written by an older build; this run "
                    "cannot be resumed: cosil train --overwrite)");
    learner_.read_checkpoint(r);
    phase_ = static_cast<Phase>(phase);
    iteration_open_ = open == 1;
    pending_updates_ = v[0];
    iteration_ = v[1];
    env_steps_ = v[2];
    episodes_ = v[3];
    updates_ = v[4];
    last_eval_iteration_ = v[6];
    sum_count_ = v[7];
    elapsed_ = elapsed;
    cpu_elapsed_ = cpu_elapsed;
    sums_ = sums;
    rng_ = rng;
    eval_rng_ = eval_rng;
    slot_rngs_ = std::move(slot_rngs);
    result_.evaluations = std::move(evaluations);
    result_.final_eval = final_eval;
    result_.best_eval = best_eval;
    fill_totals(elapsed_, cpu_elapsed_);
    if (phase_ != Phase::finished) write_progress();  // the rows of the checkpoint, not those written after it
  }

  void progress_line() const {
    const double wall = now() - start_;
    const double sps = wall > 0 ? env_steps_ / wall : 0, ups = wall > 0 ? updates_ / wall : 0;
    const double eta = sps > 0 ? (total_ - env_steps_) / sps : 0;
    const auto& e = result_.final_eval;
    std::fprintf(stderr, "\r  %ld/%ld env steps  %.0f steps/s  %.1f updates/s  ETA %.0fs  | eval return %.3f success %.2f   ",
                 env_steps_, total_, sps, ups, eta, e.mean_return, e.success_rate);
    std::fflush(stderr);
  }

  AgentT& learner_;
  E& env_;
  E& eval_env_;
  Labels labels_;
  TrainConfig config_;
  std::string describe_;
  ReplayT replay_;
  Rng rng_, eval_rng_;
  EpisodeT episode_;
  EpisodeBatch<typename AgentT::Scalar> batch_;
  std::vector<std::size_t> all_episodes_;  // the on-policy rollout's indices
  double collect_seconds_ = 0;             // this process's (not restored on resume: a timing, not a result)
  TimeBreakdown time_;                     // likewise, by part
  std::deque<E> slot_envs_;                // envs > 1: the environments of slots 1 … N−1 (a deque: E need not move)
  std::vector<Rng> slot_rngs_;             // and their random streams
  std::deque<E> eval_slot_envs_;           // the evaluation's environments beside eval_env_ (TrainConfig::eval_envs)
  std::vector<E*> eval_envs_;              // eval_env_ and those
  TrainResult result_;
  // the schedule's position (what a checkpoint holds besides the agent, the replay and the random streams)
  enum class Phase : std::uint8_t { warmup, warmup_updates, iterating, finished };
  Phase phase_ = Phase::warmup;
  bool iteration_open_ = false;  // its episode collected, its updates (pending_updates_) or evaluation still due
  long pending_updates_ = 0, iteration_ = 0;
  double elapsed_ = 0;           // wall seconds before this process (a resumed run's clock continues)
  double cpu_elapsed_ = 0;       // CPU seconds before this process, likewise (NaN: not known)
  double cpu_start_ = 0;         // cpu_now() at run()'s start, less cpu_elapsed_
  bool restored_ = false;
  std::string restore_note_;
  long env_steps_ = 0, episodes_ = 0, updates_ = 0, total_ = 0, last_eval_iteration_ = -1;
  bool record_states_ = false;
  int limit_ = 1;
  double start_ = 0;
  double process_start_ = 0;  // when this process's run() began
  std::array<double, AgentT::statistic_names.size()> sums_{};
  long sum_count_ = 0;
  bool terminal_ = false;
};

template <class A, class E, class X>
Trainer(A&, E&, E&, X, TrainConfig, std::string = "") -> Trainer<A, E, rollout::ExpertLabels<X>>;
template <class A, class E>
Trainer(A&, E&, E&, TrainConfig, std::string = "") -> Trainer<A, E, rollout::NoLabels>;

}  // namespace cosil
