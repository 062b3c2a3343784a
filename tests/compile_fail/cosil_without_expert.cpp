// Must not compile: COSIL learns from a state expert (needs_expert), so training it without an Expert is refused,
// and the diagnostic says what is missing.
#include "../core/toy_envs.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/train/trainer.hpp"

int main() {
  using Agent = cosil::Learner<cosil::CrossEntropy, cosil::Discrete<2>, cosil::memory::Lstm<8>>;
  Agent agent = Agent::for_observations<cosil::test::CueEnv::ObservationSpace>(cosil::LearnerConfig{}, 0);
  cosil::test::CueEnv env, eval_env;
  cosil::Trainer trainer(agent, env, eval_env, cosil::TrainConfig{});
  return trainer.run().episodes > 0 ? 0 : 1;
}
