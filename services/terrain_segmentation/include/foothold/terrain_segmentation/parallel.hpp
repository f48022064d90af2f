// A minimal parallel-for over index ranges for the per-point stages.
#pragma once

#include <algorithm>
#include <atomic>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace foothold::terrain_segmentation {

/// Threads kept between parallel_for calls: a segmentation makes about fifteen of them, and
/// starting and joining a thread for each took ~25 us on the 2-core target (waking a waiting
/// one takes a few). One caller at a time; threads are added as a call needs them and end
/// with the process.
class WorkerPool {
 public:
  static WorkerPool& shared() {
    static WorkerPool pool;
    return pool;
  }

  /// Runs work(0) on the calling thread and work(1) .. work(workers - 1) on pool threads,
  /// and returns when all have returned. False, running nothing, when another thread is
  /// using the pool.
  bool run(int workers, const std::function<void(int)>& work) {
    std::unique_lock<std::mutex> in_use(use_, std::try_to_lock);
    if (!in_use.owns_lock()) return false;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      while (static_cast<int>(threads_.size()) < workers - 1) {
        const int index = static_cast<int>(threads_.size()) + 1;
        threads_.emplace_back([this, index] { serve(index); });
      }
      work_ = &work;
      workers_ = workers;
      running_ = workers - 1;
      ++round_;
    }
    start_.notify_all();
    std::exception_ptr failure;
    try {
      work(0);
    } catch (...) {
      failure = std::current_exception();  // rethrown once the pool threads are done with `work`
    }
    {
      std::unique_lock<std::mutex> lock(mutex_);
      finished_.wait(lock, [this] { return running_ == 0; });
    }
    if (failure) std::rethrow_exception(failure);
    return true;
  }

  ~WorkerPool() {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      stop_ = true;
    }
    start_.notify_all();
    for (std::thread& thread : threads_) thread.join();
  }

 private:
  WorkerPool() = default;

  void serve(int index) {
    uint64_t served = 0;
    std::unique_lock<std::mutex> lock(mutex_);
    for (;;) {
      start_.wait(lock, [&] { return stop_ || (round_ != served && index < workers_); });
      if (stop_) return;
      served = round_;
      const std::function<void(int)>* work = work_;
      lock.unlock();
      (*work)(index);
      lock.lock();
      if (--running_ == 0) finished_.notify_one();
    }
  }

  std::mutex use_;  // held by the caller of run() throughout
  std::mutex mutex_;
  std::condition_variable start_, finished_;
  std::vector<std::thread> threads_;
  const std::function<void(int)>* work_ = nullptr;
  uint64_t round_ = 0;
  int workers_ = 0, running_ = 0;
  bool stop_ = false;
};

/// Calls fn(begin, end, thread_index) on chunks of [0, n) from `threads` threads (the caller's
/// among them). Chunks are handed out dynamically so uneven work (dense cells) balances.
template <class Fn>
void parallel_for(std::size_t n, int threads, std::size_t chunk, Fn&& fn) {
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>((n + chunk - 1) / std::max<std::size_t>(chunk, 1))));
  if (workers <= 1) {
    if (n > 0) fn(std::size_t{0}, n, 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  const std::function<void(int)> work = [&](int thread_index) {
    for (;;) {
      const std::size_t begin = next.fetch_add(chunk);
      if (begin >= n) return;
      fn(begin, std::min(n, begin + chunk), thread_index);
    }
  };
  if (WorkerPool::shared().run(workers, work)) return;
  // The pool is busy (segmentations on two threads at once): threads of this call's own.
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& thread : pool) thread.join();
}

}  // namespace foothold::terrain_segmentation
