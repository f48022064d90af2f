// The task queue: runs tasks in order; pause / continue / step one task / reset; a failing
// or rejected task pauses the queue with its reason, and continue retries it.
#pragma once

#include <cstdint>
#include <deque>
#include <functional>
#include <string>
#include <vector>

#include "foothold/task_executor/task.hpp"

namespace foothold::task_executor {

enum class QueueState { kIdle, kRunning, kPaused, kFinished };

struct TaskRecord {
  int index = 0;
  std::string name;
  std::string type;
  TaskResult::Kind result = TaskResult::Kind::kSucceeded;  // or kFailed / kRejected
  bool cancelled = false;
  std::string message;
  int64_t start_utime = 0;
  int64_t end_utime = 0;
};

struct QueueSnapshot {
  std::string sequence_name;
  QueueState state = QueueState::kIdle;
  std::string pause_reason;
  bool has_current = false;
  int current_index = -1;
  std::string current_name, current_type;
  struct Pending {
    int index;
    std::string name, type;
  };
  std::vector<Pending> pending;     // after the current task, in order
  std::vector<TaskRecord> history;  // oldest first, bounded
};

class TaskQueue {
 public:
  /// Called on every change (task started, ended, failed, paused, ...).
  using ChangeListener = std::function<void(const std::string& event)>;

  explicit TaskQueue(std::size_t max_history = 50) : max_history_(max_history) {}

  /// Replaces the queue with `tasks` and runs it (state RUNNING). Cancels a running task.
  void load(std::string sequence_name, std::vector<TaskPtr> tasks, Stack& stack);
  /// Advances the current task; starts the next when one ends. Call at a steady rate.
  void tick(Stack& stack);

  /// Operator commands.
  void pause(const std::string& reason);
  void resume();     // continue; retries a failed or rejected task
  void step();       // run exactly one task, then pause
  void reset(Stack& stack);

  QueueState state() const { return state_; }
  QueueSnapshot snapshot() const;
  void set_listener(ChangeListener listener) { listener_ = std::move(listener); }

 private:
  void finish_current(const TaskResult& result, int64_t now_utime);
  void notify(const std::string& event);

  std::string sequence_name_;
  std::vector<TaskPtr> tasks_;
  std::size_t current_ = 0;
  bool current_started_ = false;
  bool retry_current_ = false;   // the current task failed: continue restarts it
  bool step_mode_ = false;
  int64_t current_start_utime_ = 0;
  QueueState state_ = QueueState::kIdle;
  std::string pause_reason_;
  std::deque<TaskRecord> history_;
  std::size_t max_history_;
  ChangeListener listener_;
};

const char* to_string(QueueState state);

}  // namespace foothold::task_executor
