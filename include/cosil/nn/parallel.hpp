// cosil/nn/parallel.hpp — a small fork-join thread pool for the engine's products and time loops.
//
// Why not OpenMP: it would be a compile flag forced on users, and its runtime allocates; this pool starts its
// workers once, hands them a task as a function pointer and context (no std::function, no allocation), spins
// briefly between tasks (the per-step products of a recurrent layer are ~50 µs) and then sleeps.
//
// The number of threads is a process setting, like torch.set_num_threads: `cosil::nn::set_num_threads(n)`.
// With the same number of threads, results are bitwise reproducible (the split of work does not depend on
// timing).
#pragma once

#include <algorithm>
#include <atomic>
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
  /// done. n_tasks must not exceed threads(). Called from inside a task, it runs the tasks one after another on
  /// that thread (the pool has no idle thread to give). Tasks other than 0 must not throw (nn::run_concurrently
  /// carries a worker's exception back).
  template <class F>
  void run(int n_tasks, F& f) {
    if (n_tasks <= 1 || workers_.empty() || inside_task()) {
      for (int k = 0; k < n_tasks; ++k) f(k);
      return;
    }
    if (n_tasks > threads()) n_tasks = threads();
    task_ = [](void* ctx, int k) { (*static_cast<F*>(ctx))(k); };
    context_ = &f;
    pending_.store(n_tasks - 1, std::memory_order_relaxed);
    {
      // The ticket carries the generation and the task count together, so a worker that was not needed in one
      // generation can never pair the next generation's count with the old generation.
      std::lock_guard<std::mutex> lock(mutex_);
      const std::uint64_t next = (ticket_.load(std::memory_order_relaxed) >> 16) + 1;
      ticket_.store((next << 16) | static_cast<std::uint64_t>(n_tasks), std::memory_order_release);
    }
    wake_.notify_all();
    std::exception_ptr error;  // the workers hold f: an exception of task 0 waits for them before it leaves
    {
      const TaskScope scope;
      try {
        f(0);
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
};

/// The engine's pool (one per process). Starts with one thread.
inline ThreadPool& thread_pool() {
  static ThreadPool pool(1);
  return pool;
}
inline void set_num_threads(int threads) { thread_pool().resize(threads); }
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

/// Element-wise passes over fewer values than this run on the calling thread (a fork costs a few µs).
inline constexpr double parallel_min_elements = 262144;

/// f(begin, end) over [0, n) in contiguous ranges, one per thread, when the pass touches at least
/// parallel_min_elements values (`elements`); otherwise f(0, n) on the caller. With `block` > 1 the ranges start
/// at multiples of it (block_split_begin). The split depends only on n and the thread count, so results stay
/// reproducible.
template <class F>
void parallel_ranges(long n, double elements, F&& f, long block = 1) {
  const long blocks = n / block;
  const int parts =
      elements < parallel_min_elements || blocks < 2 ? 1 : static_cast<int>(std::min<long>(available_threads(), blocks));
  auto task = [&](int p) { f(block_split_begin(n, block, parts, p), block_split_begin(n, block, parts, p + 1)); };
  thread_pool().run(parts, task);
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
