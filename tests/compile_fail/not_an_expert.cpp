// Must not compile: the "expert" reads the observation instead of the privileged state, so it is not a
// cosil::Expert for the environment, and the diagnostic names the concept.
#include <string>

#include "cosil/core/concepts.hpp"
#include "../core/toy_envs.hpp"

template <class E, cosil::Expert<E> X>
int label(const E& env, X& expert) {
  return expert(env.state());
}

int main() {
  cosil::test::CueEnv env;
  auto wrong = [](const std::string&) { return 0; };
  return label(env, wrong);
}
