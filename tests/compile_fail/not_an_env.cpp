// Must not compile: `Broken` has no episode_limit(), so it is not a cosil::Env, and the compiler's
// diagnostic names the concept.
#include "cosil/core/concepts.hpp"

struct Broken {
  using ActionSpace = cosil::Discrete<2>;
  using ObservationSpace = cosil::ObservationSpace<float, 1>;
  ObservationSpace::Observation reset(cosil::Rng&) { return {0.0f}; }
  cosil::Step<ObservationSpace::Observation> step(const int&) { return {}; }
};

template <cosil::Env E>
int run_one_episode(E& env) {
  cosil::Rng rng(0);
  env.reset(rng);
  return env.episode_limit();
}

int main() {
  Broken env;
  return run_one_episode(env);
}
