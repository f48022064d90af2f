// A fixed set of worker threads for the per-frame loops. Threads are created once, so a
// frame costs two condition-variable wake-ups instead of thread creation.
#pragma once

#include <atomic>
#include <condition_variable>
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
  /// of fn for per-thread scratch space. Not re-entrant. `fn` is referred to, not copied
  /// (a std::function would allocate for the per-frame lambdas' captures).
  template <class Fn>
  void parallel_for(int tasks, const Fn& fn) {
    run(tasks, Job{&fn, [](const void* f, int task, int thread) { (*static_cast<const Fn*>(f))(task, thread); }});
  }

 private:
  struct Job {
    const void* fn;
    void (*call)(const void* fn, int task, int thread);
  };
  void run(int tasks, Job job);
  void work(int thread);
  void drain(int thread);

  std::vector<std::thread> workers_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::condition_variable done_;
  Job job_{nullptr, nullptr};
  int tasks_ = 0;
  std::atomic<int> next_task_{0};
  int generation_ = 0;
  int busy_workers_ = 0;
  bool quit_ = false;
};

}  // namespace foothold::fusion
