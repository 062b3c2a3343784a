// cosil/nn/parallel.hpp — a small fork-join thread pool for the engine's products and time loops.
//
// Why not OpenMP: it would be a compile flag forced on users, and its runtime allocates; this pool starts its
// workers once, hands them a task as a function pointer and context (no std::function, no allocation), spins
// briefly between tasks (the per-step products of a recurrent layer are ~50 µs) and then sleeps.
//
// The number of threads is a process setting, like torch.set_num_threads: `cosil::nn::set_num_threads(n)`.
// Results are bitwise reproducible: every split the engine makes leaves each value's operations and their order
// as they are on one thread, so where the split falls does not change a result. That lets the products, the time
// loops and the element-wise passes share their work by the threads' measured speeds (SplitBalance below): the
// cores of a VM or of a hybrid CPU are not equally fast, and an even split waits for the slowest. The one split
// whose result depends on where it falls, Conv2d's per-thread weight-gradient sums, stays even.
#pragma once

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

#include "cosil/core/error.hpp"

namespace cosil::nn {

class ThreadPool {
 public:
  explicit ThreadPool(int threads = 1) { resize(threads); }
  ~ThreadPool() { stop_workers(); }
  ThreadPool(const ThreadPool&) = delete;
  ThreadPool& operator=(const ThreadPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// How many times run() has handed tasks to the workers (calls that ran on the caller alone do not count).
  /// Why: each hand-off is a round trip between cores (the ticket's cache line there, `pending_`'s back), whose
  /// cost depends on where the VM put its vCPUs; cosil-bench multiplies the count per update by the measured
  /// round trip (`cosil-bench peak --threads 2`) to say what the splits' synchronisation costs. Only the thread
  /// that calls run() writes it (run() is not reentrant).
  std::uint64_t handoffs() const { return handoffs_; }

  /// Whether the calling thread is running one of the pool's tasks (always, on a worker). Work started from
  /// inside a task runs on that thread alone: run() is not reentrant, so a nested run() executes its tasks one
  /// after another on the caller, and available_threads() is 1 there.
  static bool inside_task() { return inside_task_flag(); }

  void resize(int threads) {
    require(threads >= 1 && threads <= 256, "threads", threads, "must be in [1, 256]");
    if (threads == this->threads() && !workers_.empty()) return;
    stop_workers();
    stop_ = false;
    // The ticket a worker starts from is read here, not in the new thread: a run() issued before the thread
    // gets going must still count as new to it.
    const std::uint64_t start = ticket_.load(std::memory_order_acquire);
    for (int i = 1; i < threads; ++i) workers_.emplace_back([this, i, start] { worker_loop(i, start); });
  }

  /// Runs f(task) for task = 0 … n_tasks-1, task k on thread k (the caller runs task 0); returns when all are
  /// done. The splits ask for at most threads() tasks; any beyond that run on the caller after task 0 (never
  /// dropped), so that a caller that asks for more gets every task done, only later. Called from inside a task,
  /// it runs the tasks one after another on that thread (the pool has no idle thread to give). Only tasks the
  /// caller runs (0 and those beyond threads()) may throw (nn::run_concurrently carries a worker's exception back).
  template <class F>
  void run(int n_tasks, F& f) {
    if (n_tasks <= 1 || workers_.empty() || inside_task()) {
      for (int k = 0; k < n_tasks; ++k) f(k);
      return;
    }
    const int spread = std::min(n_tasks, threads());  // tasks 0 … spread-1 one per thread
    ++handoffs_;
    task_ = [](void* ctx, int k) { (*static_cast<F*>(ctx))(k); };
    context_ = &f;
    pending_.store(spread - 1, std::memory_order_relaxed);
    {
      // The ticket carries the generation and the task count together, so a worker that was not needed in one
      // generation can never pair the next generation's count with the old generation.
      std::lock_guard<std::mutex> lock(mutex_);
      const std::uint64_t next = (ticket_.load(std::memory_order_relaxed) >> 16) + 1;
      ticket_.store((next << 16) | static_cast<std::uint64_t>(spread), std::memory_order_release);
    }
    wake_.notify_all();
    std::exception_ptr error;  // the workers hold f: an exception of the caller's tasks waits for them before it leaves
    {
      const TaskScope scope;
      try {
        f(0);
        for (int k = spread; k < n_tasks; ++k) f(k);
      } catch (...) {
        error = std::current_exception();
      }
    }
    while (pending_.load(std::memory_order_acquire) != 0) spin_pause();
    if (error) std::rethrow_exception(error);
  }

 private:
  static bool& inside_task_flag() {
    static thread_local bool flag = false;
    return flag;
  }
  /// Marks the caller as inside a task while it runs its share (task 0), also when that share throws.
  struct TaskScope {
    TaskScope() { inside_task_flag() = true; }
    ~TaskScope() { inside_task_flag() = false; }
    TaskScope(const TaskScope&) = delete;
    TaskScope& operator=(const TaskScope&) = delete;
  };

  static void spin_pause() {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#else
    std::this_thread::yield();
#endif
  }

  void worker_loop(int index, std::uint64_t seen) {
    inside_task_flag() = true;  // a worker only ever runs tasks
    for (;;) {
      // Spin for a while (tasks come in quick succession inside a time loop), then sleep.
      int spins = 0;
      while (ticket_.load(std::memory_order_acquire) == seen && !stop_.load(std::memory_order_acquire)) {
        if (++spins > 20000) {
          std::unique_lock<std::mutex> lock(mutex_);
          wake_.wait(lock, [&] {
            return ticket_.load(std::memory_order_acquire) != seen || stop_.load(std::memory_order_acquire);
          });
        } else {
          spin_pause();
        }
      }
      if (stop_.load(std::memory_order_acquire)) return;
      seen = ticket_.load(std::memory_order_acquire);
      if (index < static_cast<int>(seen & 0xffff)) {
        task_(context_, index);
        pending_.fetch_sub(1, std::memory_order_acq_rel);
      }
    }
  }

  void stop_workers() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    wake_.notify_all();
    for (auto& w : workers_) w.join();
    workers_.clear();
  }

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::atomic<std::uint64_t> ticket_{0};
  std::atomic<int> pending_{0};
  std::atomic<bool> stop_{false};
  void (*task_)(void*, int) = nullptr;
  void* context_ = nullptr;
  std::uint64_t handoffs_ = 0;
};

/// The engine's pool (one per process). Starts with one thread.
inline ThreadPool& thread_pool() {
  static ThreadPool pool(1);
  return pool;
}

/// The relative speeds of the pool's threads on one kind of split work, learnt from the time each thread's share
/// took, so that the next split gives each thread work in proportion to its speed. Why: on this project's 2-vCPU
/// VM one vCPU ran the update 1.27x slower than the other for an hour, at an FMA peak only 6 % lower
/// (docs/performance.md, "Splits by measured speed"); an even split waits for it, a split by speed does not. Hybrid CPUs (performance and efficiency cores)
/// are the same case. The estimate of thread k is an exponential average (weight 1/16) of its rate — units of
/// work per second — relative to the mean rate of the threads in the same split, so products of different shapes
/// can feed one estimate; a split whose shares took less than a few microseconds teaches nothing and is ignored.
/// Only the thread that calls the pool uses it (run() is not reentrant), so it needs no synchronisation.
class SplitBalance {
 public:
  static constexpr int max_threads = 256;
  SplitBalance() { reset(); }
  void reset() { speed_.fill(1.0); }
  double speed(int k) const { return speed_[static_cast<std::size_t>(k)]; }

  /// Speeds within this factor of each other count as equal: the split stays even. Why: the estimates wander by
  /// a few per cent around equal speeds, and an even split is then better than one that follows the noise — it
  /// also keeps the forward and backward passes' shares of a time loop on the same thread (measured: on equal
  /// cores, following the noise cost 1–3 %, docs/performance.md, "Splits by measured speed").
  static constexpr double equal_within = 1.10;

  /// cumulative[0 … parts]: where thread k's share begins, as a fraction of the work (0 and 1 at the ends).
  void cumulative(int parts, double* cumulative) const {
    const auto [slowest, fastest] = std::minmax_element(speed_.begin(), speed_.begin() + parts);
    const bool even = *fastest < equal_within * *slowest;
    double total = 0;
    for (int k = 0; k < parts; ++k) total += even ? 1.0 : speed_[static_cast<std::size_t>(k)];
    double sum = 0;
    cumulative[0] = 0;
    for (int k = 0; k < parts; ++k) {
      sum += even ? 1.0 : speed_[static_cast<std::size_t>(k)];
      cumulative[k + 1] = sum / total;
    }
    cumulative[parts] = 1;
  }

  /// Learns from one split: thread k did units[k] of work in seconds[k].
  void observe(int parts, const double* units, const double* seconds) {
    constexpr double min_seconds = 4e-6, weight = 1.0 / 16;
    double mean = 0;
    for (int k = 0; k < parts; ++k) {
      if (!(units[k] > 0) || !(seconds[k] >= min_seconds)) return;
      mean += units[k] / seconds[k];
    }
    mean /= parts;
    for (int k = 0; k < parts; ++k) {
      const double relative = std::clamp(units[k] / seconds[k] / mean, 0.2, 5.0);
      auto& s = speed_[static_cast<std::size_t>(k)];
      s += weight * (relative - s);
    }
  }

 private:
  std::array<double, max_threads> speed_{};
};

/// The kinds of split work, each with its own estimate (a product's rate and a memory-bound pass's can differ
/// between the cores by different factors).
enum class SplitKind { products, time_loops, element_wise };

/// The process's split state: whether splits are balanced, and one SplitBalance per kind of work. (A struct, not
/// a nn::detail namespace: types.hpp, which includes this header, names cosil::detail unqualified.)
struct SplitState {
  static std::atomic<bool>& balanced() {
    static std::atomic<bool> on{true};
    return on;
  }
  static SplitBalance& balance(SplitKind kind) {
    static std::array<SplitBalance, 3> balances;
    return balances[static_cast<std::size_t>(kind)];
  }
};

/// Whether splits follow the threads' measured speeds (the default) or share the work evenly, as before
/// session 20 — a benchmark's way to compare the two in one build. Results are the same either way.
inline void set_balanced_splits(bool on) { SplitState::balanced().store(on, std::memory_order_relaxed); }
inline bool balanced_splits() { return SplitState::balanced().load(std::memory_order_relaxed); }
/// The speed estimate of one kind of split work (read-only use: tests, benchmarks).
inline const SplitBalance& split_balance(SplitKind kind) { return SplitState::balance(kind); }

inline void set_num_threads(int threads) {
  if (threads != thread_pool().threads())
    for (SplitKind kind : {SplitKind::products, SplitKind::time_loops, SplitKind::element_wise}) SplitState::balance(kind).reset();
  thread_pool().resize(threads);
}
inline int num_threads() { return thread_pool().threads(); }
/// The threads a product or loop may split over from here: num_threads(), or 1 inside a pool task.
inline int available_threads() { return ThreadPool::inside_task() ? 1 : num_threads(); }

/// Splits [0, n) into `parts` contiguous ranges; range k is [split_begin(n, parts, k), split_begin(n, parts, k+1)).
inline long split_begin(long n, int parts, int k) { return n * k / parts; }

/// The same split at multiples of `block` (the last range also takes the n % block rest): range k is
/// [block_split_begin(n, block, parts, k), block_split_begin(n, block, parts, k+1)). Rows split in whole 16-row
/// blocks are whole vectors of every kernel, so each row is computed as on one thread and no two threads write
/// into one cache line.
inline long block_split_begin(long n, long block, int parts, int k) {
  return k >= parts ? n : split_begin(n / block, parts, k) * block;
}

/// Splits [0, n) into `parts` ranges at multiples of `block` by the threads' speeds on `kind` of work: bounds[0]
/// = 0, bounds[parts] = n, each range at least one block (n ≥ parts · block), the last also taking the n % block
/// rest. Even (block_split_begin) when balanced_splits() is off or `balance` is false (work whose result would
/// depend on where the split falls, which must then not depend on timing).
inline void balanced_split(SplitKind kind, long n, long block, int parts, long* bounds, bool balance = true) {
  if (!balance || !balanced_splits() || parts <= 1) {
    for (int k = 0; k <= parts; ++k) bounds[k] = block_split_begin(n, block, parts, k);
    return;
  }
  std::array<double, SplitBalance::max_threads + 1> cumulative;  // not zeroed: cumulative() writes [0, parts]
  SplitState::balance(kind).cumulative(parts, cumulative.data());
  const long blocks = n / block;
  bounds[0] = 0;
  for (int k = 1; k < parts; ++k) {
    const long b = std::lround(cumulative[static_cast<std::size_t>(k)] * static_cast<double>(blocks));
    bounds[k] = std::clamp(b, bounds[k - 1] / block + 1, blocks - (parts - k)) * block;
  }
  bounds[parts] = n;
}

/// Runs task(p) for p = 0 … parts-1, task p on thread p, timing each; feeds SplitBalance `kind` with units[p] (the
/// work task p was given) when balanced_splits() is on. A task must not throw unless it is task 0 (ThreadPool::run).
template <class F>
void run_balanced(SplitKind kind, int parts, const double* units, F&& task, bool balance = true) {
  if (parts <= 1 || !balance || !balanced_splits()) {
    thread_pool().run(parts, task);
    return;
  }
  // Not zeroed (2 KB per split on the update's path): every task writes its own entry, and only [0, parts) is read.
  std::array<double, SplitBalance::max_threads> seconds;
  auto timed = [&](int p) {
    const auto start = std::chrono::steady_clock::now();
    task(p);
    seconds[static_cast<std::size_t>(p)] = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  };
  thread_pool().run(parts, timed);
  if (ThreadPool::inside_task() || parts > thread_pool().threads()) return;  // ran one after another: no speeds seen
  SplitState::balance(kind).observe(parts, units, seconds.data());
}

/// f(begin, end) for the ranges of a balanced_split of [0, n), each on its own thread, timed for the balance
/// (`balance` false: an even split, untimed).
template <class F>
void run_split(SplitKind kind, long n, long block, int parts, F&& f, bool balance = true) {
  std::array<long, SplitBalance::max_threads + 1> bounds;  // not zeroed: written for [0, parts] before use
  std::array<double, SplitBalance::max_threads> units;
  balanced_split(kind, n, block, parts, bounds.data(), balance);
  for (int p = 0; p < parts; ++p) units[static_cast<std::size_t>(p)] = static_cast<double>(bounds[p + 1] - bounds[p]);
  run_balanced(kind, parts, units.data(), [&](int p) { f(bounds[static_cast<std::size_t>(p)], bounds[static_cast<std::size_t>(p) + 1]); },
               balance);
}

/// Element-wise passes over fewer values than this run on the calling thread (a fork costs a few µs).
inline constexpr double parallel_min_elements = 262144;

/// f(begin, end) over [0, n) in contiguous ranges, one per thread, when the pass touches at least
/// parallel_min_elements values (`elements`); otherwise f(0, n) on the caller. With `block` > 1 the ranges start
/// at multiples of it. The ranges follow the threads' speeds (run_split); f must compute each index the same way
/// whatever range it falls in, so results do not depend on the split.
template <class F>
void parallel_ranges(long n, double elements, F&& f, long block = 1) {
  const long blocks = n / block;
  const int parts =
      elements < parallel_min_elements || blocks < 2 ? 1 : static_cast<int>(std::min<long>(available_threads(), blocks));
  if (parts == 1) {
    f(0L, n);
    return;
  }
  run_split(SplitKind::element_wise, n, block, parts, f);
}

/// Runs two independent passes of an update at once, `first` on the calling thread and `second` on the pool's
/// worker, each on its one thread (the products and loops inside them do not split again), when exactly two
/// threads are available; otherwise first() then second(), each splitting its work over the threads as usual.
/// Why only at two: one pass per core keeps each pass's operands in that core's cache, where splitting every
/// product over both cores makes each half read what the other core wrote (docs/performance.md, "Independent
/// passes"); with more threads two passes would leave the others idle. The passes must not write anything the
/// other reads. Results are the same either way — every split the engine makes keeps each value's order of
/// operations — except Conv2d's weight gradients, summed per thread (so a backward pass of an image encoder run
/// here rounds as on one thread). An exception in either pass is rethrown here after both have finished.
template <class F0, class F1>
void run_concurrently(F0&& first, F1&& second) {
  if (available_threads() != 2) {
    first();
    second();
    return;
  }
  // run() rethrows the caller's exception (task 0) once the worker is done; a worker's task must not throw, so
  // second()'s is caught on the worker and rethrown here (if both throw, first()'s is the one that leaves).
  std::exception_ptr second_error;
  auto task = [&](int k) {
    if (k == 0) {
      first();
      return;
    }
    try {
      second();
    } catch (...) {
      second_error = std::current_exception();
    }
  };
  thread_pool().run(2, task);
  if (second_error) std::rethrow_exception(second_error);
}

}  // namespace cosil::nn
