#include "foothold/task_executor/tasks.hpp"

#include "foothold/common/geometry.hpp"
#include "foothold/common/time.hpp"
#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor {
namespace {

class PromptTask : public Task {
 public:
  PromptTask(std::string name, std::string message) : Task(std::move(name), "prompt"), message_(std::move(message)) {}
  void start(Stack& stack) override { prompt_id_ = stack.prompt(name(), message_); }
  TaskResult tick(Stack& stack) override {
    const auto answer = stack.prompt_answer(prompt_id_);
    if (!answer) return TaskResult::running();
    if (*answer) return TaskResult::succeeded("accepted");
    return TaskResult::rejected("the operator rejected \"" + message_ + "\"");
  }

 private:
  std::string message_;
  int64_t prompt_id_ = 0;
};

class DelayTask : public Task {
 public:
  DelayTask(std::string name, double seconds) : Task(std::move(name), "delay"), seconds_(seconds) {}
  void start(Stack& stack) override { end_utime_ = stack.now_utime() + s_to_utime(seconds_); }
  TaskResult tick(Stack& stack) override {
    return stack.now_utime() >= end_utime_ ? TaskResult::succeeded() : TaskResult::running();
  }

 private:
  double seconds_;
  int64_t end_utime_ = 0;
};

class PrintTask : public Task {
 public:
  PrintTask(std::string name, std::string message) : Task(std::move(name), "print"), message_(std::move(message)) {}
  TaskResult tick(Stack& stack) override {
    stack.say(message_);
    return TaskResult::succeeded(message_);
  }

 private:
  std::string message_;
};

// Shared by the tasks that wait for an answer: fail after timeout_s.
class TimedTask : public Task {
 public:
  TimedTask(std::string name, std::string type, double timeout_s)
      : Task(std::move(name), std::move(type)), timeout_s_(timeout_s) {}
  void start(Stack& stack) override { start_utime_ = stack.now_utime(); }

 protected:
  bool timed_out(Stack& stack) const { return utime_to_s(stack.now_utime() - start_utime_) > timeout_s_; }
  double timeout_s_;
  int64_t start_utime_ = 0;
};

// The current stance: the latest NEXT_EXPECTED_DOUBLE_SUPPORT, which the bridge also sends
// while the robot stands.
std::optional<Stance> current_stance(Stack& stack) {
  const auto event = stack.latest_stance_event();
  if (!event) return std::nullopt;
  return event->expected;
}

class SegmentTerrainTask : public TimedTask {
 public:
  SegmentTerrainTask(std::string name, double timeout_s) : TimedTask(std::move(name), "segment_terrain", timeout_s) {}
  void start(Stack& stack) override {
    TimedTask::start(stack);
    request_ = 0;
  }
  TaskResult tick(Stack& stack) override {
    if (request_ == 0) {
      const auto stance = current_stance(stack);
      if (!stance) {
        return timed_out(stack) ? TaskResult::failed("no robot stance received (is atlas-bridge running?)")
                                : TaskResult::running();
      }
      request_ = stack.request_segmentation(stance->frame_W(), Stack::Moment::kStandstill);
    }
    if (auto regions = stack.take_regions(request_)) {
      const int n = regions->n_regions;
      stack.regions = std::move(*regions);
      if (n == 0) return TaskResult::failed("segmentation found no regions");
      return TaskResult::succeeded(std::to_string(n) + " regions");
    }
    if (timed_out(stack)) return TaskResult::failed("terrain-segmentation did not answer within " + std::to_string(timeout_s_) + " s");
    return TaskResult::running();
  }

 private:
  int64_t request_ = 0;
};

class PlanFootstepsTask : public TimedTask {
 public:
  PlanFootstepsTask(std::string name, Eigen::Vector2d goal_xy, PlanningOptions planning, double timeout_s)
      : TimedTask(std::move(name), "plan_footsteps", timeout_s), goal_xy_(goal_xy), planning_(planning) {}
  void start(Stack& stack) override {
    TimedTask::start(stack);
    request_utime_ = 0;
    stack.planned.reset();
  }
  TaskResult tick(Stack& stack) override {
    if (request_utime_ == 0) {
      const auto stance = current_stance(stack);
      if (!stance) return timed_out(stack) ? TaskResult::failed("no robot stance received") : TaskResult::running();
      if (!stack.regions) return TaskResult::failed("no terrain regions: run a segment_terrain task first");
      start_ = *stance;
      // One plan to the goal itself: the carrot is the goal.
      const Eigen::Isometry3d goal_W = carrot_goal(stance->frame_W(), goal_xy_, 1e9);
      auto iris = make_iris_regions(*stack.regions, yaw_of(goal_W.linear()), planning_);
      if (iris.empty()) return TaskResult::failed("none of the regions can hold a foot");
      request_utime_ = stack.now_utime();
      stack.request_plan(make_plan_request(*stance, -1, goal_W, std::move(iris), planning_, request_utime_));
    }
    if (auto reply = stack.take_plan(request_utime_)) {
      if (reply->plan.num_steps == 0 ||
          reply->status.status == foothold::footstep_plan_status_t::STATUS_INFEASIBLE ||
          reply->status.status == foothold::footstep_plan_status_t::STATUS_TIMEOUT) {
        return TaskResult::failed("no footstep plan: " + reply->status.message);
      }
      const std::string problem = check_plan(reply->plan, start_, -1, planning_);
      if (!problem.empty()) return TaskResult::failed("invalid plan: " + problem);
      stack.planned = reply->plan;
      return TaskResult::succeeded(std::to_string(reply->plan.num_steps) + " steps");
    }
    if (timed_out(stack)) return TaskResult::failed("footstep-planner did not answer within " + std::to_string(timeout_s_) + " s");
    return TaskResult::running();
  }

 private:
  Eigen::Vector2d goal_xy_;
  PlanningOptions planning_;
  int64_t request_utime_ = 0;
  Stance start_;
};

class CommitPlanTask : public Task {
 public:
  explicit CommitPlanTask(std::string name) : Task(std::move(name), "commit_plan") {}
  TaskResult tick(Stack& stack) override {
    if (!stack.planned) return TaskResult::failed("there is no plan to commit");
    stack.commit_plan(*stack.planned);
    return TaskResult::succeeded("committed " + std::to_string(stack.planned->num_steps) + " steps");
  }
};

class WaitExecutionTask : public TimedTask {
 public:
  WaitExecutionTask(std::string name, double timeout_s) : TimedTask(std::move(name), "wait_execution", timeout_s) {}
  void start(Stack& stack) override {
    TimedTask::start(stack);
    seen_executing_ = false;
  }
  TaskResult tick(Stack& stack) override {
    if (const auto why = stack.fallen()) return TaskResult::failed("the robot fell: " + *why);
    const auto status = stack.plan_status();
    if (status && status->execution_status == drc::plan_status_t::EXECUTING) seen_executing_ = true;
    if (seen_executing_ && status && status->execution_status != drc::plan_status_t::EXECUTING) {
      return TaskResult::succeeded("plan executed");
    }
    if (timed_out(stack)) {
      return TaskResult::failed(seen_executing_ ? "the plan was still executing after " + std::to_string(timeout_s_) + " s"
                                                : "the robot never started the plan");
    }
    return TaskResult::running();
  }

 private:
  bool seen_executing_ = false;
};

Eigen::Vector2d goal_of(const Config& task, const SequenceDefaults& defaults) {
  if (!task.has("goal")) return defaults.goal_xy;
  const auto goal = task.get_vector("goal", 2);
  return {goal[0], goal[1]};
}

}  // namespace

Sequence load_sequence(const Config& config, const SequenceDefaults& defaults) {
  Sequence sequence;
  sequence.name = config.get<std::string>("name");
  const auto tasks = config.list("tasks");
  if (tasks.empty()) config.fail("tasks", "a sequence needs at least one task");
  for (const Config& task : tasks) {
    const std::string type = task.get<std::string>("type");
    const std::string name = task.get<std::string>("name", type);
    const double timeout_s = task.get<double>("timeout_s", 30.0);
    if (!(timeout_s > 0)) task.fail("timeout_s", "must be positive");
    if (type == "prompt") {
      sequence.tasks.push_back(std::make_unique<PromptTask>(name, task.get<std::string>("message")));
    } else if (type == "delay") {
      const double seconds = task.get<double>("seconds");
      if (!(seconds >= 0)) task.fail("seconds", "must not be negative");
      sequence.tasks.push_back(std::make_unique<DelayTask>(name, seconds));
    } else if (type == "print") {
      sequence.tasks.push_back(std::make_unique<PrintTask>(name, task.get<std::string>("message")));
    } else if (type == "segment_terrain") {
      sequence.tasks.push_back(std::make_unique<SegmentTerrainTask>(name, timeout_s));
    } else if (type == "plan_footsteps") {
      PlanningOptions planning = defaults.planning;
      planning.max_num_steps = task.get<int>("max_steps", 20);
      sequence.tasks.push_back(std::make_unique<PlanFootstepsTask>(name, goal_of(task, defaults), planning, timeout_s));
    } else if (type == "commit_plan") {
      sequence.tasks.push_back(std::make_unique<CommitPlanTask>(name));
    } else if (type == "wait_execution") {
      sequence.tasks.push_back(std::make_unique<WaitExecutionTask>(name, task.get<double>("timeout_s", 300.0)));
    } else if (type == "continuous_walk") {
      WalkingOptions walking = defaults.walking;
      walking.timeout_s = task.get<double>("timeout_s", walking.timeout_s);
      PlanningOptions planning = defaults.planning;
      planning.carrot_distance_m = task.get<double>("carrot_m", planning.carrot_distance_m);
      planning.max_num_steps = task.get<int>("max_steps", planning.max_num_steps);
      sequence.tasks.push_back(std::make_unique<ContinuousWalkTask>(
          name, goal_of(task, defaults), task.get<double>("goal_tolerance_m", defaults.goal_tolerance_m),
          planning, walking));
    } else {
      task.fail("type", "unknown task type \"" + type +
                            "\" (known: prompt, delay, print, segment_terrain, plan_footsteps, commit_plan, "
                            "wait_execution, continuous_walk)");
    }
  }
  return sequence;
}

}  // namespace foothold::task_executor
