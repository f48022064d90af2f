// A fixed set of worker threads for the per-frame loops. Threads are created once, so a
// frame costs two condition-variable wake-ups instead of thread creation.
#pragma once

#include <atomic>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <thread>
#include <vector>

namespace foothold::fusion {

class WorkerPool {
 public:
  /// `threads` counts the calling thread too: 1 runs everything inline, 2 adds one worker.
  /// Values below 1 mean std::thread::hardware_concurrency().
  explicit WorkerPool(int threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int threads() const { return static_cast<int>(workers_.size()) + 1; }

  /// Calls fn(task, thread) for every task in [0, tasks), tasks handed out dynamically, and
  /// returns when all have finished. `thread` is in [0, threads()) and identifies the caller
  /// of fn for per-thread scratch space. Not re-entrant.
  void parallel_for(int tasks, const std::function<void(int task, int thread)>& fn);

 private:
  void work(int thread);
  void drain(int thread);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  const std::function<void(int, int)>* job_ = nullptr;
  int tasks_ = 0;
  std::atomic<int> next_task_{0};
  int generation_ = 0;
  int busy_workers_ = 0;
  bool quit_ = false;
};

}  // namespace foothold::fusion
