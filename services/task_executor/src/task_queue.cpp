#include "foothold/task_executor/task_queue.hpp"

#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor {

const char* to_string(QueueState state) {
  switch (state) {
    case QueueState::kIdle: return "idle";
    case QueueState::kRunning: return "running";
    case QueueState::kPaused: return "paused";
    case QueueState::kFinished: return "finished";
  }
  return "?";
}

void TaskQueue::load(std::string sequence_name, std::vector<TaskPtr> tasks, Stack& stack) {
  reset(stack);
  sequence_name_ = std::move(sequence_name);
  tasks_ = std::move(tasks);
  current_ = 0;
  state_ = tasks_.empty() ? QueueState::kFinished : QueueState::kRunning;
  notify("loaded sequence '" + sequence_name_ + "' (" + std::to_string(tasks_.size()) + " tasks)");
}

void TaskQueue::tick(Stack& stack) {
  if (state_ != QueueState::kRunning || current_ >= tasks_.size()) return;
  Task& task = *tasks_[current_];
  if (!current_started_) {
    current_started_ = true;
    retry_current_ = false;
    current_start_utime_ = stack.now_utime();
    task.start(stack);
    notify("started '" + task.name() + "'");
  }
  const TaskResult result = task.tick(stack);
  if (result.kind == TaskResult::Kind::kRunning) return;
  finish_current(result, stack.now_utime());
}

void TaskQueue::finish_current(const TaskResult& result, int64_t now_utime) {
  Task& task = *tasks_[current_];
  TaskRecord record;
  record.index = static_cast<int>(current_);
  record.name = task.name();
  record.type = task.type();
  record.result = result.kind;
  record.message = result.message;
  record.start_utime = current_start_utime_;
  record.end_utime = now_utime;
  history_.push_back(record);
  while (history_.size() > max_history_) history_.pop_front();

  if (result.kind == TaskResult::Kind::kSucceeded) {
    ++current_;
    current_started_ = false;
    if (current_ >= tasks_.size()) {
      state_ = QueueState::kFinished;
      notify("ended '" + task.name() + "'; sequence finished");
      return;
    }
    if (step_mode_) {
      step_mode_ = false;
      state_ = QueueState::kPaused;
      pause_reason_ = "stepped one task";
    }
    notify("ended '" + task.name() + "'");
    return;
  }
  // Failed or rejected: stay on this task, paused, so the operator can fix things and retry.
  retry_current_ = true;
  current_started_ = false;
  step_mode_ = false;
  state_ = QueueState::kPaused;
  pause_reason_ = std::string(result.kind == TaskResult::Kind::kRejected ? "rejected: " : "failed: ") +
                  "'" + task.name() + "': " + result.message;
  notify(pause_reason_);
}

void TaskQueue::pause(const std::string& reason) {
  if (state_ != QueueState::kRunning) return;
  state_ = QueueState::kPaused;
  pause_reason_ = reason;
  notify("paused: " + reason);
}

void TaskQueue::resume() {
  if (state_ != QueueState::kPaused) return;
  state_ = QueueState::kRunning;
  pause_reason_.clear();
  notify(retry_current_ ? "continue: retrying the failed task" : "continue");
}

void TaskQueue::step() {
  if (state_ != QueueState::kPaused && state_ != QueueState::kRunning) return;
  step_mode_ = true;
  state_ = QueueState::kRunning;
  pause_reason_.clear();
  notify("step one task");
}

void TaskQueue::reset(Stack& stack) {
  if (current_started_ && current_ < tasks_.size()) {
    Task& task = *tasks_[current_];
    task.cancel(stack);
    TaskRecord record;
    record.index = static_cast<int>(current_);
    record.name = task.name();
    record.type = task.type();
    record.result = TaskResult::Kind::kFailed;
    record.cancelled = true;
    record.message = "cancelled by reset";
    record.start_utime = current_start_utime_;
    record.end_utime = stack.now_utime();
    history_.push_back(record);
    while (history_.size() > max_history_) history_.pop_front();
  }
  const bool had_tasks = !tasks_.empty();
  tasks_.clear();
  current_ = 0;
  current_started_ = false;
  retry_current_ = false;
  step_mode_ = false;
  state_ = QueueState::kIdle;
  pause_reason_.clear();
  if (had_tasks) notify("reset");
}

QueueSnapshot TaskQueue::snapshot() const {
  QueueSnapshot s;
  s.sequence_name = sequence_name_;
  s.state = state_;
  s.pause_reason = pause_reason_;
  if (current_ < tasks_.size()) {
    s.has_current = true;
    s.current_index = static_cast<int>(current_);
    s.current_name = tasks_[current_]->name();
    s.current_type = tasks_[current_]->type();
    for (std::size_t i = current_ + 1; i < tasks_.size(); ++i) {
      s.pending.push_back({static_cast<int>(i), tasks_[i]->name(), tasks_[i]->type()});
    }
  }
  s.history.assign(history_.begin(), history_.end());
  return s;
}

void TaskQueue::notify(const std::string& event) {
  if (listener_) listener_(event);
}

}  // namespace foothold::task_executor
