// cosil/learner/methods.hpp — the one method table: a method's name → its composed type, for a given action
// space and memory. The cosil program, the tests and the docs read it; `cosil methods` prints it.
//
//   cosil::with_method<cosil::Box<1>, cosil::memory::Lstm<128>>("td3", [&]<class Agent>() { ... });
//   cosil::with_memory("gru", [&]<class Memory>() { ... });
//
// COSIL's divergence follows the action space (docs/algorithms.md §2.1): the cross-entropy for Discrete<N> [D4],
// the squared distance on tanh(m) for Box<D> [D2]; DAgger and the hybrids (BC+SAC, BC2SAC, ADV-Off, ADV-On) imitate
// with the same divergence (§5 item 1).
#pragma once

#include <array>
#include <string>
#include <string_view>
#include <type_traits>

#include "cosil/core/error.hpp"
#include "cosil/core/spaces.hpp"
#include "cosil/divergence/divergence.hpp"
#include "cosil/divergence/hybrid.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/ppo.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/memory/memory.hpp"

namespace cosil {

/// COSIL's (and DAgger's) divergence for an action space.
template <ActionSpace Space>
using imitation_divergence_t = std::conditional_t<Space::is_discrete, CrossEntropy, SquaredDistance>;

struct MethodInfo {
  std::string_view name;
  std::string_view summary;
  std::string_view section;  ///< of docs/algorithms.md
  bool discrete, continuous;  ///< the action spaces it supports
  bool needs_expert;
};

inline constexpr std::array<MethodInfo, 9> methods{{
    {"cosil", "COSIL: soft actor-critic whose entropy bonus is a divergence to the state expert, alpha tuned to D-bar",
     "2.2, 2.3", true, true, true},
    {"sac", "recurrent SAC (continuous) or SAC-Discrete: the entropy bonus, no expert", "2.5, 2.6", true, true, false},
    {"td3", "recurrent TD3: deterministic actor, target-policy smoothing, min of both Q heads, no expert", "2.7", false, true,
     false},
    {"dagger", "DAgger: behaviour cloning on the learner's own rollouts, labelled online by the state expert", "2.8", true,
     true, true},
    {"bc+sac", "BC+SAC: SAC(-D) whose actor loss mixes behaviour cloning, w_BC L_BC + (1 - w_BC) L_SAC (--bc-weight)", "2.9",
     true, true, true},
    {"bc2sac", "BC2SAC: pure behaviour cloning for the first p_BC of the budget, then SAC(-D) (--bc-fraction)", "2.10", true,
     true, true},
    {"adv-off", "ADV-Off: off-policy ADVISOR, imitation weighted per step by an auxiliary imitation head (--advisor-alpha)",
     "2.11", true, true, true},
    {"ppo", "recurrent PPO: on-policy rollouts of B whole episodes, GAE(lambda), clipped surrogate, value network, no expert",
     "2.13", true, true, false},
    {"adv-on", "ADV-On: on-policy ADVISOR, PPO whose actor loss mixes imitation by an auxiliary head's weight (--advisor-alpha)",
     "2.13", true, true, true},
}};

inline std::string method_names() {
  std::string s;
  for (const auto& m : methods) s += (s.empty() ? "" : "|") + std::string(m.name);
  return s;
}

inline const MethodInfo& find_method(std::string_view name) {
  for (const auto& m : methods)
    if (m.name == name) return m;
  throw Error("--method = '" + std::string(name) + "': unknown method (available: " + method_names() + ")");
}

/// Refuses `info`'s method on an action space it does not support, naming both (`domain`: whose actions they are).
inline void require_action_space(const MethodInfo& info, bool discrete, std::string_view domain = "this domain") {
  if (discrete ? !info.discrete : !info.continuous)
    throw Error("--method = '" + std::string(info.name) + "': supports " + (info.discrete ? "discrete" : "continuous") +
                " actions only, and " + std::string(domain) + "'s are " + (discrete ? "discrete" : "continuous"));
}

/// Calls `f.template operator()<Agent>()` with the composed type of method `name` for this action space and
/// memory; an error names the method when it does not support the action space.
template <ActionSpace Space, memory::Memory M, class F>
decltype(auto) with_method(std::string_view name, F&& f) {
  require_action_space(find_method(name), Space::is_discrete);
  using D = imitation_divergence_t<Space>;
  if (name == "sac") return f.template operator()<Learner<Entropy, Space, M>>();
  if (name == "dagger") return f.template operator()<Dagger<D, Space, M>>();
  if (name == "bc+sac") return f.template operator()<Learner<BcPlusSac<D>, Space, M>>();
  if (name == "bc2sac") return f.template operator()<Learner<BcThenSac<D>, Space, M>>();
  if (name == "adv-off") return f.template operator()<Learner<Advisor<D>, Space, M>>();
  if (name == "ppo") return f.template operator()<Ppo<Space, M>>();
  if (name == "adv-on") return f.template operator()<AdvOn<D, Space, M>>();
  if constexpr (!Space::is_discrete)
    if (name == "td3") return f.template operator()<Td3<Space, M>>();
  return f.template operator()<Learner<D, Space, M>>();  // "cosil"
}

/// The training loop's settings a method's defaults change (0: keep the domain's).
struct MethodLoopDefaults {
  int batch_episodes = 0;
};

/// A method's own defaults, applied over the domain's (docs/algorithms.md §4.3) and under the user's options:
/// discrete ADV-Off targets β_H = 0 (the reference README's value; it lets α fall towards 0, leaving the ADVISOR
/// weight to balance imitation and RL); the on-policy methods collect rollouts of 16 episodes (the paper's 16
/// processes with num-steps the episode limit, §2.13), returned for the caller's TrainConfig. Unknown names are
/// left to find_method.
inline MethodLoopDefaults apply_method_defaults(std::string_view method, LearnerConfig& config) {
  if (method == "adv-off") config.target_entropy_ratio = 0.0;
  if (method == "ppo" || method == "adv-on") return {16};
  return {};
}

inline constexpr std::array<std::string_view, 3> memory_names{"lstm", "gru", "none"};

/// Refuses a memory name that with_memory does not know, listing the known ones.
inline void require_memory(std::string_view name) {
  std::string known;
  for (const auto m : memory_names) {
    if (m == name) return;
    known += (known.empty() ? "" : "|") + std::string(m);
  }
  throw Error("--memory = '" + std::string(name) + "': unknown memory (available: " + known + ")");
}

/// The width of the memories with_memory composes: the paper's 128 [D9]. Another width is a composition of its own
/// (memory::Lstm<H>), since the width is part of the type.
inline constexpr int memory_width = 128;

/// Refuses a memory_hidden that the named memory does not have (with_memory's are memory_width wide).
inline void require_memory_width(std::string_view memory, int memory_hidden) {
  if (memory != "none" && memory_hidden != memory_width)
    throw Error("--memory-hidden = " + std::to_string(memory_hidden) + ": the " + std::string(memory) + " of the method table is " +
                std::to_string(memory_width) + " wide (compiled in); another width is a C++ composition, memory::" +
                (memory == "gru" ? "Gru" : "Lstm") + "<H>");
}

/// Calls `f.template operator()<Memory>()` for "lstm" (LSTM(128), the default [D9]), "gru" (GRU(128)) or "none"
/// (the Markovian methods, §2.12).
template <class F>
decltype(auto) with_memory(std::string_view name, F&& f) {
  require_memory(name);
  if (name == "lstm") return f.template operator()<memory::Lstm<memory_width>>();
  if (name == "gru") return f.template operator()<memory::Gru<memory_width>>();
  return f.template operator()<memory::None>();
}

}  // namespace cosil
