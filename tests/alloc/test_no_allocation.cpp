// Proves that a full update — actor forward and backward, critic forward and backward, the target critic,
// three Adam steps, Polyak averaging — allocates nothing after the first call with a given batch shape
// (architecture.md, performance rules). The global operator new is replaced by a counting one; this file is
// its own test executable so that the counter sees every allocation of the process.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include <filesystem>

#include "cosil/learner/dagger.hpp"
#include "cosil/learner/learner.hpp"
#include "cosil/learner/policy.hpp"
#include "cosil/learner/td3.hpp"
#include "cosil/replay/episode_replay.hpp"

namespace {
std::atomic<long> allocations{0};
}

// The replacement operator delete below frees exactly what the replacement operator new malloc'ed; GCC cannot
// see that pairing through inlined std::allocator calls and warns.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
#endif

void* operator new(std::size_t n) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n) { return operator new(n); }
void* operator new(std::size_t n, std::align_val_t a) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::aligned_alloc(static_cast<std::size_t>(a), (n + static_cast<std::size_t>(a) - 1) / static_cast<std::size_t>(a) * static_cast<std::size_t>(a))) return p;
  throw std::bad_alloc();
}
void* operator new[](std::size_t n, std::align_val_t a) { return operator new(n, a); }
void operator delete(void* p) noexcept { std::free(p); }
void operator delete[](void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t) noexcept { std::free(p); }
void operator delete(void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::align_val_t) noexcept { std::free(p); }
void operator delete(void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }
void operator delete[](void* p, std::size_t, std::align_val_t) noexcept { std::free(p); }

namespace {
template <class Agent, class Obs, class Space>
long allocations_per_update(int threads) {
  cosil::nn::set_num_threads(threads);
  cosil::LearnerConfig cfg;  // the spec's networks: LSTM(128), MLPs [128, 128]
  Agent agent = Agent::template for_observations<Obs>(cfg, 0);
  cosil::EpisodeReplay<Obs, Space> replay(10000);
  cosil::Rng rng(1);
  for (int e = 0; e < 6; ++e) {
    typename cosil::EpisodeReplay<Obs, Space>::EpisodeT ep;
    typename Obs::Observation o{};
    ep.begin(o, Space::sample(rng));
    for (int t = 0; t < 10 + 7 * e; ++t) {
      for (auto& x : o) x = static_cast<typename Obs::Scalar>(rng.uniform(0, 3));
      ep.record(Space::sample(rng), rng.normal(), false, o, Space::sample(rng));
    }
    replay.add(ep);
  }
  cosil::EpisodeBatch<float> batch;
  const std::vector<std::size_t> picks{0, 1, 2, 3, 4, 5, 5, 2};
  // whole episodes: one packed batch; transitions (the Markovian methods): a fresh sample each time, so the
  // sampler is counted too
  auto fill = [&] {
    if constexpr (Agent::sampling == cosil::Sampling::transitions) replay.sample_transitions(16, rng, batch);
  };
  replay.pack_episodes(picks, batch);
  fill();
  agent.update(batch);  // the first call sizes the workspaces
  agent.update(batch);
  const long before = allocations.load();
  for (int k = 0; k < 3; ++k) {
    fill();
    agent.update(batch);
  }
  const long count = allocations.load() - before;
  cosil::nn::set_num_threads(1);
  return count;
}
}  // namespace

TEST_CASE("a full COSIL update allocates nothing after the first call (continuous, LSTM)", "[alloc]") {
  using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(1) == 0);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(2) == 0);
}

TEST_CASE("the same update on Eigen's products (set_eigen_products) allocates nothing after the first call", "[alloc]") {
  // the default runs float products on cosil's kernel (its per-thread block of op(A)); this is the other backend
  using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;
  cosil::nn::set_eigen_products(true);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(1) == 0);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(2) == 0);
  cosil::nn::set_eigen_products(false);
}

TEST_CASE("the same update on bf16 products (set_bf16_products) allocates nothing after the first call", "[alloc][bf16]") {
  if (!cosil::nn::bf16::available()) {
    WARN("not run: this CPU has no AVX512-BF16");
    return;
  }
  using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;
  cosil::nn::set_bf16_products(true);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(1) == 0);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 3>, cosil::Box<1>>(2) == 0);
  cosil::nn::set_bf16_products(false);
}

TEST_CASE("a full update allocates nothing after the first call (discrete SAC, GRU, Minigrid CNN)", "[alloc]") {
  using Agent = cosil::Learner<cosil::Entropy, cosil::Discrete<3>, cosil::memory::Gru<128>>;
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<std::uint8_t, 7, 7, 3>, cosil::Discrete<3>>(1) == 0);
}

TEST_CASE("a pixel COSIL update (Block-Picking's 84x84x3 CNNs) allocates nothing after the first call", "[alloc]") {
  // the convolutions' per-thread panels, the critic's in-place column reads, the fused ReLU and the threaded flatten
  using Agent = cosil::Learner<cosil::SquaredDistance, cosil::Box<4>, cosil::memory::Lstm<128>>;
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 84, 84, 3>, cosil::Box<4>>(1) == 0);
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<float, 84, 84, 3>, cosil::Box<4>>(2) == 0);
}

TEST_CASE("TD3, DAgger and the Markovian updates allocate nothing after the first call", "[alloc]") {
  using Obs = cosil::ObservationSpace<float, 3>;
  using Td3 = cosil::Td3<cosil::Box<1>, cosil::memory::Lstm<128>>;
  CHECK(allocations_per_update<Td3, Obs, cosil::Box<1>>(1) == 0);
  CHECK(allocations_per_update<Td3, Obs, cosil::Box<1>>(2) == 0);
  using Dagger = cosil::Dagger<cosil::CrossEntropy, cosil::Discrete<3>, cosil::memory::Lstm<128>>;
  CHECK(allocations_per_update<Dagger, Obs, cosil::Discrete<3>>(1) == 0);
  using DaggerC = cosil::Dagger<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Gru<128>>;
  CHECK(allocations_per_update<DaggerC, Obs, cosil::Box<1>>(1) == 0);
  using MarkovSac = cosil::Learner<cosil::Entropy, cosil::Box<1>, cosil::memory::None>;
  CHECK(allocations_per_update<MarkovSac, Obs, cosil::Box<1>>(1) == 0);
  using MarkovTd3 = cosil::Td3<cosil::Box<1>, cosil::memory::None>;
  CHECK(allocations_per_update<MarkovTd3, Obs, cosil::Box<1>>(1) == 0);
}

namespace {
using PolicyObs = cosil::ObservationSpace<float, 3>;
using PolicyAgent = cosil::Learner<cosil::SquaredDistance, cosil::Box<1>, cosil::memory::Lstm<128>>;
using DeployedPolicy = cosil::Policy<cosil::Box<1>, cosil::memory::Lstm<128>>;
/// `agent`'s policy as deployment reads it: saved to policy.cosil and loaded back.
DeployedPolicy deployed(const PolicyAgent& agent) {
  const auto path = std::filesystem::temp_directory_path() / "cosil_alloc_policy.cosil";
  agent.save_policy(path);
  auto policy = DeployedPolicy::load<PolicyObs>(path);
  std::filesystem::remove(path);
  return policy;
}
}  // namespace

namespace {
/// Allocations of 50 Policy::step calls after the first (which sizes the workspaces).
long allocations_per_50_steps() {
  using Obs = PolicyObs;
  auto policy = deployed(PolicyAgent::for_observations<Obs>(cosil::LearnerConfig{}, 3));
  Obs::Observation o{0.1f, -0.2f, 0.3f};
  policy.step(o);  // sizes the workspaces
  policy.reset();
  const long before = allocations.load();
  float sum = 0;
  for (int t = 0; t < 50; ++t) {
    o[0] = static_cast<float>(t) / 50;
    sum += policy.step(o)[0];
  }
  policy.reset();
  CHECK(std::isfinite(sum));
  return allocations.load() - before;
}
}  // namespace

TEST_CASE("Policy::step allocates nothing after the first call", "[alloc][policy]") {
  CHECK(allocations_per_50_steps() == 0);
}

TEST_CASE("Policy::step on bf16 products allocates nothing after the first call", "[alloc][policy][bf16]") {
  if (!cosil::nn::bf16::available()) {
    WARN("not run: this CPU has no AVX512-BF16");
    return;
  }
  cosil::nn::set_bf16_products(true);
  CHECK(allocations_per_50_steps() == 0);
  cosil::nn::set_bf16_products(false);
}

TEST_CASE("Policy::act_batch, Policy::sample(_batch) and a learner's act_batch allocate nothing after the first call", "[alloc][policy]") {
  using Obs = PolicyObs;
  PolicyAgent agent = PolicyAgent::for_observations<Obs>(cosil::LearnerConfig{}, 4);
  auto policy = deployed(agent);
  constexpr int K = 8;
  std::vector<cosil::ActingState<float>> states(K);
  std::vector<cosil::ActingState<float>*> pointers;
  std::vector<Obs::Observation> obs(K, Obs::Observation{0.1f, -0.2f, 0.3f});
  std::vector<const Obs::Observation*> observations;
  std::vector<cosil::Rng> streams(K, cosil::Rng(5));
  std::vector<cosil::Rng*> rngs;
  for (int i = 0; i < K; ++i) {
    states[static_cast<std::size_t>(i)] = policy.initial_state();
    pointers.push_back(&states[static_cast<std::size_t>(i)]);
    observations.push_back(&obs[static_cast<std::size_t>(i)]);
    rngs.push_back(&streams[static_cast<std::size_t>(i)]);
  }
  std::vector<cosil::Box<1>::Action> actions;
  policy.act_batch(pointers, observations, actions);  // sizes the workspaces
  policy.sample_batch(pointers, observations, rngs, actions);
  agent.act_batch(pointers, observations, /*deterministic=*/false, rngs, actions);
  (void)policy.sample(states[0], obs[0], streams[0]);
  const long before = allocations.load();
  float sum = 0;
  for (int t = 0; t < 20; ++t) {
    for (auto& o : obs) o[0] = static_cast<float>(t) / 20;
    policy.act_batch(pointers, observations, actions);
    sum += actions[0][0];
    policy.sample_batch(pointers, observations, rngs, actions);  // sampled evaluation (cosil eval --sampled)
    sum += actions[1][0];
    sum += policy.sample(states[2], obs[2], streams[2])[0];
    agent.act_batch(pointers, observations, /*deterministic=*/false, rngs, actions);
    sum += actions[K - 1][0];
  }
  CHECK(allocations.load() - before == 0);
  CHECK(std::isfinite(sum));
}

TEST_CASE("the counting allocator does count (so a zero above means something)", "[alloc]") {
  const long before = allocations.load();
  std::vector<int> v(100);
  v[static_cast<std::size_t>(allocations.load() % 100)] = 1;  // the vector is used, so its allocation stays
  CHECK(allocations.load() - before >= 1);
  CHECK(v.size() == 100);
}
