// Tasks of the task executor (Director's asynchronous task queue): a task may run over many
// ticks; it reports Running until it succeeds, fails or is rejected by the operator.
#pragma once

#include <memory>
#include <string>

namespace foothold::task_executor {

class Stack;

struct TaskResult {
  enum class Kind { kRunning, kSucceeded, kFailed, kRejected };
  Kind kind = Kind::kRunning;
  std::string message;  // plain words; why it failed, or what it did

  static TaskResult running() { return {}; }
  static TaskResult succeeded(std::string message = "") { return {Kind::kSucceeded, std::move(message)}; }
  static TaskResult failed(std::string message) { return {Kind::kFailed, std::move(message)}; }
  static TaskResult rejected(std::string message) { return {Kind::kRejected, std::move(message)}; }
};

class Task {
 public:
  Task(std::string name, std::string type) : name_(std::move(name)), type_(std::move(type)) {}
  virtual ~Task() = default;

  const std::string& name() const { return name_; }
  const std::string& type() const { return type_; }

  /// Called once before the first tick of each run (again when a failed task is retried).
  virtual void start(Stack& stack) {}
  /// Advances the task; called by the queue's tick while the task is current and running.
  virtual TaskResult tick(Stack& stack) = 0;
  /// The queue was reset while this task ran: release what it holds.
  virtual void cancel(Stack& stack) {}

 private:
  std::string name_;
  std::string type_;
};

using TaskPtr = std::unique_ptr<Task>;

}  // namespace foothold::task_executor
