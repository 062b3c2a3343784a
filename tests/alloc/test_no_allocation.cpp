// Proves that a full update — actor forward and backward, critic forward and backward, the target critic,
// three Adam steps, Polyak averaging — allocates nothing after the first call with a given batch shape
// (architecture.md, performance rules). The global operator new is replaced by a counting one; this file is
// its own test executable so that the counter sees every allocation of the process.
#include <catch2/catch.hpp>

#include <atomic>
#include <cstdlib>
#include <new>

#include "cosil/learner/learner.hpp"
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
  replay.pack_episodes({0, 1, 2, 3, 4, 5, 5, 2}, batch);
  agent.update(batch);  // the first call sizes the workspaces
  agent.update(batch);
  const long before = allocations.load();
  for (int k = 0; k < 3; ++k) agent.update(batch);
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

TEST_CASE("a full update allocates nothing after the first call (discrete SAC, GRU, Minigrid CNN)", "[alloc]") {
  using Agent = cosil::Learner<cosil::Entropy, cosil::Discrete<3>, cosil::memory::Gru<128>>;
  CHECK(allocations_per_update<Agent, cosil::ObservationSpace<std::uint8_t, 7, 7, 3>, cosil::Discrete<3>>(1) == 0);
}

TEST_CASE("the counting allocator does count (so a zero above means something)", "[alloc]") {
  const long before = allocations.load();
  std::vector<int> v(100);
  v[static_cast<std::size_t>(allocations.load() % 100)] = 1;  // the vector is used, so its allocation stays
  CHECK(allocations.load() - before >= 1);
  CHECK(v.size() == 100);
}
