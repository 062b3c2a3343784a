// Must not compile: DAgger's labels come from the state expert, which needs a PrivilegedEnv; an environment without
// state() cannot have an Expert, and the diagnostic names the concept.
#include "../core/toy_envs.hpp"
#include "cosil/learner/dagger.hpp"
#include "cosil/train/trainer.hpp"

int main() {
  using Agent = cosil::Dagger<cosil::CrossEntropy, cosil::Discrete<2>, cosil::memory::Lstm<8>>;
  Agent agent = Agent::for_observations<cosil::test::PlainCueEnv::ObservationSpace>(cosil::LearnerConfig{}, 0);
  cosil::test::PlainCueEnv env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, &cosil::test::cue_expert, cosil::TrainConfig{});
  return trainer.run().episodes > 0 ? 0 : 1;
}
