// cosil/core/step.hpp — what one environment step returns.
#pragma once

namespace cosil {

/// The result of Env::step (docs/domains.md §0.1).
///
/// `terminated` is a genuine end of the episode by the environment (d_t = 1: no bootstrap);
/// `truncated` means the episode limit was reached (d_t = 0: the last transition bootstraps,
/// docs/algorithms.md §1.2). `success` is the domain's success flag; the flag of an episode's last step is the
/// episode's success (docs/domains.md §0.2).
template <class Observation>
struct Step {
  Observation observation;
  double reward = 0.0;
  bool terminated = false;
  bool truncated = false;
  bool success = false;

  [[nodiscard]] bool done() const { return terminated || truncated; }
};

}  // namespace cosil
