// The thread pool's pieces the engine builds its splits on (cosil/nn/parallel.hpp): the block-aligned split,
// parallel_ranges, and run_concurrently — both passes on their own thread, nothing split again inside them, and
// an exception of either pass carried to the caller only after both have finished.
#include <catch2/catch.hpp>

#include <atomic>
#include <array>
#include <chrono>
#include <random>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cosil/nn/gru.hpp"
#include "cosil/nn/lstm.hpp"
#include "cosil/nn/parallel.hpp"
#include "support/random_matrix.hpp"

using namespace cosil::nn;

namespace {

/// Restores one thread when a test leaves (also by a failed REQUIRE).
struct Threads {
  explicit Threads(int n) { set_num_threads(n); }
  ~Threads() { set_num_threads(1); }
  Threads(const Threads&) = delete;
  Threads& operator=(const Threads&) = delete;
};

}  // namespace

TEST_CASE("block_split_begin: contiguous ranges covering [0, n), each starting at a multiple of the block", "[nn][parallel]") {
  for (long n : {0L, 1L, 15L, 16L, 17L, 31L, 32L, 33L, 100L, 512L, 1000L})
    for (long block : {1L, 16L})
      for (int parts : {1, 2, 3, 7}) {
        INFO("n " << n << ", block " << block << ", parts " << parts);
        CHECK(block_split_begin(n, block, parts, 0) == 0);
        CHECK(block_split_begin(n, block, parts, parts) == n);
        for (int k = 0; k < parts; ++k) {
          const long b = block_split_begin(n, block, parts, k), e = block_split_begin(n, block, parts, k + 1);
          CHECK(b <= e);
          CHECK(b % block == 0);
          if (k + 1 < parts) CHECK(e % block == 0);
          if (block == 1) CHECK(b == split_begin(n, parts, k));
        }
      }
  // Whole blocks are shared out as evenly as split_begin shares n items; the rest of n / block goes to the last.
  CHECK(block_split_begin(100, 16, 2, 1) == 48);  // 6 blocks: 3 and 3, the last also takes rows 96–99
  CHECK(block_split_begin(33, 16, 2, 1) == 16);
}

TEST_CASE("parallel_ranges: every index once, split only when the pass is large, at the block's multiples", "[nn][parallel]") {
  const Threads threads(2);
  const long n = 1000;
  std::vector<int> visits(n, 0);
  std::vector<long> begins(2, -1);
  std::atomic<int> calls{0};
  parallel_ranges(n, parallel_min_elements, [&](long b, long e) {
    begins[static_cast<std::size_t>(calls.fetch_add(1))] = b;
    for (long i = b; i < e; ++i) ++visits[static_cast<std::size_t>(i)];
  }, /*block=*/16);
  CHECK(calls.load() == 2);
  for (long i = 0; i < n; ++i) CHECK(visits[static_cast<std::size_t>(i)] == 1);
  for (long b : begins) CHECK(b % 16 == 0);

  calls = 0;
  parallel_ranges(n, parallel_min_elements - 1, [&](long b, long e) {  // small: one range on the caller
    ++calls;
    CHECK(b == 0);
    CHECK(e == n);
  });
  CHECK(calls.load() == 1);

  calls = 0;
  parallel_ranges(31, parallel_min_elements, [&](long b, long e) {  // one whole block of 16 only: not split
    ++calls;
    CHECK(b == 0);
    CHECK(e == 31);
  }, /*block=*/16);
  CHECK(calls.load() == 1);
}

TEST_CASE("ThreadPool::run: more tasks than threads all run, once each; the extra ones on the caller", "[nn][parallel]") {
  const Threads threads(2);
  REQUIRE(thread_pool().threads() == 2);
  for (const int n : {1, 2, 3, 7}) {
    std::vector<std::atomic<int>> runs(static_cast<std::size_t>(n));
    std::vector<std::thread::id> where(static_cast<std::size_t>(n));
    auto task = [&](int k) {
      ++runs[static_cast<std::size_t>(k)];
      where[static_cast<std::size_t>(k)] = std::this_thread::get_id();
    };
    thread_pool().run(n, task);
    for (int k = 0; k < n; ++k) {
      INFO("tasks " << n << ", task " << k);
      CHECK(runs[static_cast<std::size_t>(k)].load() == 1);
      if (k == 0 || k >= 2) CHECK(where[static_cast<std::size_t>(k)] == std::this_thread::get_id());
      else CHECK(where[static_cast<std::size_t>(k)] != std::this_thread::get_id());
    }
  }
  // An exception of an extra task reaches the caller after the worker's task has finished.
  std::atomic<bool> worker_done{false};
  auto throwing = [&](int k) {
    if (k == 1) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      worker_done = true;
    }
    if (k == 2) throw std::runtime_error("task 2");
  };
  CHECK_THROWS_WITH(thread_pool().run(3, throwing), "task 2");
  CHECK(worker_done.load());
}

TEST_CASE("ThreadPool::handoffs counts the runs handed to the workers, not those the caller ran alone", "[nn][parallel]") {
  ThreadPool pool(2);
  int ran = 0;
  auto task = [&](int k) {
    if (k == 0) ++ran;
  };
  const std::uint64_t start = pool.handoffs();
  pool.run(2, task);
  pool.run(3, task);
  CHECK(pool.handoffs() - start == 2);
  pool.run(1, task);  // one task: the caller alone
  CHECK(pool.handoffs() - start == 2);
  ThreadPool single(1);
  single.run(2, task);  // no worker: both tasks on the caller
  CHECK(single.handoffs() == 0);
  CHECK(ran == 4);
}

TEST_CASE("run_concurrently on two threads: one pass per thread, neither split again", "[nn][parallel]") {
  const Threads threads(2);
  std::thread::id first_id, second_id;
  int first_available = 0, second_available = 0;
  run_concurrently([&] { first_id = std::this_thread::get_id(); first_available = available_threads(); },
                   [&] { second_id = std::this_thread::get_id(); second_available = available_threads(); });
  CHECK(first_id == std::this_thread::get_id());
  CHECK(second_id != first_id);
  CHECK(first_available == 1);
  CHECK(second_available == 1);
  CHECK(available_threads() == 2);  // the caller leaves the task: its products split again

  // A nested split inside a pass runs on that pass's thread, whole.
  std::atomic<int> ranges{0};
  run_concurrently([&] { parallel_ranges(1000, parallel_min_elements, [&](long, long) { ++ranges; }); },
                   [&] { parallel_ranges(1000, parallel_min_elements, [&](long, long) { ++ranges; }); });
  CHECK(ranges.load() == 2);
}

TEST_CASE("run_concurrently: an exception of either pass reaches the caller after both have finished", "[nn][parallel]") {
  for (int n_threads : {1, 2}) {
    INFO(n_threads << " thread(s)");
    const Threads threads(n_threads);
    std::atomic<bool> second_done{false}, first_done{false};
    const auto slow = [](std::atomic<bool>& done) {
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
      done = true;
    };

    // The caller's pass throws: the worker's pass is finished when the exception arrives.
    second_done = false;
    try {
      run_concurrently([] { throw std::runtime_error("first"); }, [&] { slow(second_done); });
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()) == "first");
      if (n_threads == 2) CHECK(second_done.load());  // on one thread second() is not reached: first() threw
    }

    // The worker's pass throws: carried back, after the caller's pass has finished.
    first_done = false;
    try {
      run_concurrently([&] { slow(first_done); }, [] { throw std::runtime_error("second"); });
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()) == "second");
      CHECK(first_done.load());
    }

    // Both throw: the caller's pass's exception is the one that leaves.
    try {
      run_concurrently([] { throw std::runtime_error("first"); }, [] { throw std::runtime_error("second"); });
      FAIL("no exception");
    } catch (const std::runtime_error& e) {
      CHECK(std::string(e.what()) == "first");
    }

    // The pool still works after the exceptions.
    int a = 0, b = 0;
    run_concurrently([&] { a = 1; }, [&] { b = 2; });
    CHECK(a + b == 3);
  }
}

// ---- splits by the threads' measured speeds (SplitBalance) -------------------------------------------------

namespace {
/// Teaches a kind's balance that thread 0 is `ratio` times as fast as thread 1 (as a run of splits would).
void skew(SplitKind kind, double ratio) {
  const double units[2] = {100, 100}, seconds[2] = {1e-3, ratio * 1e-3};
  for (int i = 0; i < 400; ++i) SplitState::balance(kind).observe(2, units, seconds);
}
}  // namespace

TEST_CASE("SplitBalance: learns the threads' relative rates, ignores splits too short to time", "[nn][parallel]") {
  SplitBalance balance;
  double cumulative[3];
  balance.cumulative(2, cumulative);
  CHECK(cumulative[0] == 0);
  CHECK(cumulative[1] == 0.5);  // nothing learnt: even
  CHECK(cumulative[2] == 1);

  // Thread 1 takes twice as long for the same work: it should get a third.
  const double units[2] = {64, 64}, slow1[2] = {1e-3, 2e-3};
  for (int i = 0; i < 300; ++i) balance.observe(2, units, slow1);
  CHECK(balance.speed(1) / balance.speed(0) == Approx(0.5).epsilon(1e-3));
  balance.cumulative(2, cumulative);
  CHECK(cumulative[1] == Approx(2.0 / 3).epsilon(1e-3));

  // Speeds within SplitBalance::equal_within (10 %) of each other split evenly: the estimates' noise is not followed.
  {
    SplitBalance near;
    const double close[2] = {1e-3, 1.08e-3};
    for (int i = 0; i < 300; ++i) near.observe(2, units, close);
    CHECK(near.speed(1) < near.speed(0));
    double c[3];
    near.cumulative(2, c);
    CHECK(c[1] == 0.5);
  }

  // Rates are per unit: thread 1 given half the work in half the time is as fast as thread 0.
  const double halves[2] = {64, 32}, equal_rate[2] = {1e-3, 0.5e-3};
  for (int i = 0; i < 300; ++i) balance.observe(2, halves, equal_rate);
  CHECK(balance.speed(1) / balance.speed(0) == Approx(1.0).epsilon(1e-3));

  // Ignored: a share timed below a few microseconds, a share with no work.
  const double before = balance.speed(1);
  const double tiny[2] = {1e-6, 2e-6}, none[2] = {64, 0};
  balance.observe(2, units, tiny);
  balance.observe(2, none, slow1);
  CHECK(balance.speed(1) == before);

  // A stalled thread (a preempted vCPU) is not starved for ever: a rate counts as at least 0.2 of the mean, so
  // with two threads (the other then at most 2) at least 0.1 of the other's.
  const double stalled[2] = {1e-3, 1.0};
  for (int i = 0; i < 300; ++i) balance.observe(2, units, stalled);
  CHECK(balance.speed(1) / balance.speed(0) >= 0.0999);
  CHECK(balance.speed(1) / balance.speed(0) < 0.11);
  balance.reset();
  CHECK(balance.speed(1) == 1.0);
}

TEST_CASE("balanced_split: whole blocks in proportion to the learnt speeds, at least one each; even when off", "[nn][parallel]") {
  const Threads threads(2);
  long bounds[3];
  balanced_split(SplitKind::products, 1000, 16, 2, bounds);
  CHECK(bounds[0] == 0);
  CHECK(bounds[1] == block_split_begin(1000, 16, 2, 1));  // nothing learnt yet: the even split
  CHECK(bounds[2] == 1000);

  skew(SplitKind::products, 4.0);  // thread 0 four times as fast: 4/5 of the 62 whole blocks, 49.6 → 50
  balanced_split(SplitKind::products, 1000, 16, 2, bounds);
  CHECK(bounds[1] % 16 == 0);
  CHECK(bounds[1] == 16 * 50);
  CHECK(bounds[2] == 1000);
  balanced_split(SplitKind::products, 2, 1, 2, bounds);  // two items: one each, however skewed
  CHECK(bounds[1] == 1);
  balanced_split(SplitKind::products, 1000, 16, 2, bounds, /*balance=*/false);  // split-dependent work: even
  CHECK(bounds[1] == block_split_begin(1000, 16, 2, 1));
  balanced_split(SplitKind::time_loops, 1000, 16, 2, bounds);  // each kind has its own estimate
  CHECK(bounds[1] == block_split_begin(1000, 16, 2, 1));

  set_balanced_splits(false);
  balanced_split(SplitKind::products, 1000, 16, 2, bounds);
  CHECK(bounds[1] == block_split_begin(1000, 16, 2, 1));
  set_balanced_splits(true);

  set_num_threads(1);  // a new thread count forgets the speeds
  set_num_threads(2);
  balanced_split(SplitKind::products, 1000, 16, 2, bounds);
  CHECK(bounds[1] == block_split_begin(1000, 16, 2, 1));
}

TEST_CASE("run_split and parallel_ranges follow the balance and teach it; every index once", "[nn][parallel]") {
  const Threads threads(2);
  skew(SplitKind::element_wise, 4.0);
  std::vector<int> visits(4096, 0);
  long first_end = -1;
  parallel_ranges(4096, parallel_min_elements, [&](long b, long e) {
    if (b == 0) first_end = e;
    for (long i = b; i < e; ++i) ++visits[static_cast<std::size_t>(i)];
  });
  for (int v : visits) CHECK(v == 1);
  CHECK(first_end == 3277);  // four fifths (3,276.8) to the faster thread

  // Timed for real: thread 1 spins three times as long per unit, so its estimate falls well below thread 0's
  // (≈ 1/3). A busy machine can preempt either thread mid-spin and blur the timing, so up to five tries, each
  // from a fresh estimate; one clear result shows the timing reaches the balance.
  double ratio = 1;
  for (int attempt = 0; attempt < 5 && !(ratio < 0.85); ++attempt) {
    set_num_threads(1);  // a new thread count forgets the speeds
    set_num_threads(2);
    for (int i = 0; i < 40; ++i)
      run_split(SplitKind::products, 64, 1, 2, [&](long b, long e) {
        const auto until = std::chrono::steady_clock::now() + std::chrono::microseconds(b == 0 ? 2 : 6) * (e - b);
        while (std::chrono::steady_clock::now() < until) {
        }
      });
    ratio = split_balance(SplitKind::products).speed(1) / split_balance(SplitKind::products).speed(0);
  }
  CHECK(ratio < 0.85);
}

namespace {
/// Forward and backward of a recurrent layer over 32 sequences of unequal lengths on `threads` threads: the
/// output, dX and the four parameter gradients, in one matrix each.
template <class Layer>
std::vector<Matrix<float>> recurrent_pass(Layer& layer, int threads) {
  set_num_threads(threads);
  std::vector<int> lengths;
  for (int b = 0; b < 32; ++b) lengths.push_back(1 + (b * 37) % 60);
  const PackedLayout layout(lengths);
  std::mt19937 gen(5);
  const Matrix<float> X = cosil::test::uniform_matrix<float>(16, layout.total(), gen);
  const Matrix<float> dH = cosil::test::uniform_matrix<float>(layer.hidden(), layout.total(), gen);
  RecurrentWorkspace<float> ws;
  layer.forward(layout, X, ws);
  std::vector<Matrix<float>> out{layer.output(ws)};
  Matrix<float> dX(X.rows(), X.cols());
  MutRef<float> dx = dX;
  zero_grad(parameters_of<float>(layer));
  layer.backward(layout, X, ws, dH, &dx);
  out.push_back(dX);
  for (const auto& p : parameters_of<float>(layer)) out.push_back(p.parameter->grad);
  set_num_threads(1);
  return out;
}
}  // namespace

TEMPLATE_TEST_CASE("recurrent layers on two threads with a lopsided balance give the one-thread result bit for bit",
                   "[nn][parallel]", Lstm<float>, Gru<float>) {
  // The time loop shares the sequences by the threads' speeds on time loops and the products by theirs on
  // products; skewed 4 : 1 here (as a slow second core would teach them), the split falls far from even, and
  // every value must still be the one-thread value.
  std::mt19937 gen(3);
  TestType layer(16, 128);
  for (const auto& p : parameters_of<float>(layer))
    p.parameter->value = cosil::test::uniform_matrix<float>(p.parameter->value.rows(), p.parameter->value.cols(), gen);
  const auto one = recurrent_pass(layer, 1);
  set_num_threads(2);  // recurrent_pass's set_num_threads(2) keeps what is learnt here (same count)
  skew(SplitKind::time_loops, 4.0);
  skew(SplitKind::products, 4.0);
  std::array<double, 3> shares{};
  split_balance(SplitKind::time_loops).cumulative(2, shares.data());
  CHECK(shares[1] > 0.75);
  std::vector<int> lengths;  // recurrent_pass's batch
  for (int b = 0; b < 32; ++b) lengths.push_back(1 + (b * 37) % 60);
  std::vector<int> bounds;
  partition_by_length(PackedLayout(lengths), 2, bounds, shares.data());
  CHECK(bounds[1] > 16);  // more than half of the sequences on thread 0
  const auto two = recurrent_pass(layer, 2);
  REQUIRE(one.size() == two.size());
  for (std::size_t i = 0; i < one.size(); ++i) {
    INFO("result " << i << " (0: output, 1: dX, then the parameter gradients)");
    CHECK(one[i] == two[i]);
  }
}
