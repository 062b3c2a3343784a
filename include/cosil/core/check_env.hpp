// cosil/core/check_env.hpp — checks a user's environment (and its expert) against the rules the training loop
// relies on (cosil/core/concepts.hpp), before any training: run it once on a new environment.
//
//   cosil::Rng rng(0);
//   const auto report = cosil::check_env(env, expert, rng);   // or check_env(env, rng) without an expert
//   if (!report.ok()) std::fprintf(stderr, "%s", report.text().c_str());
//
// It plays a few episodes with uniform-random actions (and, for a Box space, the corner actions) and reports,
// each in words naming the step and the field: a non-finite observation or reward; an episode that is both
// terminated and truncated; an episode that does not end by episode_limit() (the trainer truncates it there: a
// note, not a problem); a reset that gives another episode for the same seed (the environment draws from
// somewhere else than the Rng it is given); an expert action outside the action space or not finite. Without
// state() it notes which methods cannot train on the environment.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <string>
#include <type_traits>
#include <vector>

#include "cosil/core/concepts.hpp"
#include "cosil/core/error.hpp"
#include "cosil/core/rng.hpp"
#include "cosil/core/spaces.hpp"

namespace cosil {

/// What check_env found: problems (the training loop would misbehave or stop) and notes (worth knowing).
struct EnvReport {
  std::vector<std::string> problems, notes;
  bool ok() const { return problems.empty(); }
  std::string text() const {
    std::string s;
    for (const auto& p : problems) s += "problem: " + p + "\n";
    for (const auto& n : notes) s += "note: " + n + "\n";
    return s.empty() ? "ok\n" : s;
  }
};

namespace detail {
struct NoExpert {};

/// Collects the first message of each kind of fault (a fault usually repeats at every episode).
struct Reporter {
  EnvReport report;
  std::vector<std::string> kinds;
  void add(std::vector<std::string>& list, const std::string& kind, std::string message) {
    if (std::find(kinds.begin(), kinds.end(), kind) != kinds.end()) return;
    kinds.push_back(kind);
    list.push_back(std::move(message));
  }
  void problem(const std::string& kind, std::string message) { add(report.problems, kind, std::move(message)); }
  void note(const std::string& kind, std::string message) { add(report.notes, kind, std::move(message)); }
};

/// "observation[j] = v" for the first non-finite value of a floating-point observation; empty otherwise (also
/// the training loop's guard, cosil/train/trainer.hpp).
template <class Observation>
std::string first_non_finite(const Observation& o) {
  if constexpr (std::is_floating_point_v<typename Observation::value_type>)
    for (std::size_t j = 0; j < o.size(); ++j)
      if (!std::isfinite(o[j])) return concat("observation[", j, "] = ", o[j]);
  return {};
}

template <class Space>
std::string action_text(const typename Space::Action& a) {
  if constexpr (Space::is_discrete) return std::to_string(a);
  else {
    std::ostringstream s;
    s << '[';
    for (std::size_t j = 0; j < a.size(); ++j) s << (j ? ", " : "") << a[j];
    return s.str() + ']';
  }
}

template <class Space>
bool valid_action(const typename Space::Action& a) {
  if constexpr (Space::is_discrete) return Space::contains(a);
  else return std::all_of(a.begin(), a.end(), [](float x) { return std::isfinite(x); }) && Space::contains(a);
}

/// One episode's observations and rewards, flattened, for the determinism check.
struct Trace {
  std::vector<double> values;
  bool operator==(const Trace& o) const {  // NaN equals NaN here: a non-finite value is its own problem
    return std::equal(values.begin(), values.end(), o.values.begin(), o.values.end(),
                      [](double a, double b) { return a == b || (std::isnan(a) && std::isnan(b)); });
  }
};

template <Env E, class X>
Trace play(E& env, X& expert, std::uint64_t seed, int episode, int corner, Reporter& report) {
  using Space = action_space_t<E>;
  Rng rng(seed), actions(seed ^ 0xac7105ULL);
  Trace trace;
  auto where = [&](int t) { return concat(" (episode ", episode, ", step ", t, ")"); };
  auto record = [&](const auto& o, double r, int t) {
    for (const auto v : o) trace.values.push_back(static_cast<double>(v));
    trace.values.push_back(r);
    if (const auto bad = first_non_finite(o); !bad.empty()) report.problem("observation", "non-finite " + bad + where(t));
    if (!std::isfinite(r)) report.problem("reward", concat("non-finite reward = ", r, where(t)));
  };
  auto ask_expert = [&](int t) {
    if constexpr (!std::is_same_v<X, NoExpert>) {
      const action_t<E> a = expert(env.state());
      if (!valid_action<Space>(a))
        report.problem("expert", "the expert's action " + action_text<Space>(a) + " is outside the action space" + where(t));
    } else {
      (void)t;
    }
  };
  record(env.reset(rng), 0.0, 0);
  ask_expert(0);
  const int limit = env.episode_limit();
  for (int t = 1; t <= limit; ++t) {
    typename Space::Action a = Space::sample(actions);
    if constexpr (!Space::is_discrete)
      if (corner != 0) a.fill(corner > 0 ? Space::high : Space::low);  // the bounds must be accepted
    const auto st = env.step(a);
    record(st.observation, st.reward, t);
    ask_expert(t);
    if (st.terminated && st.truncated)
      report.problem("flags", "step() returned terminated and truncated both" + where(t) +
                                  ": terminated is a genuine end (no bootstrap), truncated a time limit");
    if (st.done()) return trace;
  }
  report.note("limit", concat("an episode did not end within episode_limit() = ", limit,
                              " steps; the training loop truncates it there (set truncated = true at the limit)"));
  return trace;
}

template <Env E, class X>
EnvReport check(E& env, X& expert, std::uint64_t seed, int episodes) {
  Reporter r;
  if (env.episode_limit() < 1) {
    r.problem("limit", concat("episode_limit() = ", env.episode_limit(), ": must be >= 1"));
    return r.report;
  }
  for (int e = 0; e < episodes; ++e) {
    const int corner = action_space_t<E>::is_discrete ? 0 : (e % 3) - 1;  // Box: low corner, random, high corner
    const Trace first = play(env, expert, seed + static_cast<std::uint64_t>(e), e, corner, r);
    Reporter again;  // the replay of the same seed: its faults are the first play's
    const Trace second = play(env, expert, seed + static_cast<std::uint64_t>(e), e, corner, again);
    if (!(first == second))
      r.problem("seed", concat("reset() with the same seed gave another episode (episode ", e,
                               "): every random draw must come from the Rng passed to reset()"));
  }
  if constexpr (!PrivilegedEnv<E>)
    r.note("state", "no state(): methods that learn from a state expert (cosil, dagger, bc+sac, bc2sac, adv-off) "
                    "cannot train on it; sac and td3 can");
  return r.report;
}
}  // namespace detail

/// Checks `env` alone (no expert). `rng` seeds the episodes it plays.
template <Env E>
EnvReport check_env(E& env, Rng& rng, int episodes = 6) {
  detail::NoExpert none;
  return detail::check(env, none, rng(), episodes);
}

/// Checks `env` and its state expert: also that every expert action, at every state, is inside the action space.
template <Env E, class X>
  requires Expert<X, E>
EnvReport check_env(E& env, X& expert, Rng& rng, int episodes = 6) {
  return detail::check(env, expert, rng(), episodes);
}

}  // namespace cosil
