// The thread pool's pieces the engine builds its splits on (cosil/nn/parallel.hpp): the block-aligned split,
// parallel_ranges, and run_concurrently — both passes on their own thread, nothing split again inside them, and
// an exception of either pass carried to the caller only after both have finished.
#include <catch2/catch.hpp>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "cosil/nn/parallel.hpp"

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
