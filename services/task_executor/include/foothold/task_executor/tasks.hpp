// The built-in tasks and the YAML sequence files that list them (config/tasks/*.yaml):
//
//   name: walk to goal with approval
//   tasks:
//     - {type: segment_terrain, name: "segment the terrain"}
//     - {type: plan_footsteps, name: "plan to the goal"}
//     - {type: prompt, name: "approve", message: "approve the footstep plan"}
//     - {type: commit_plan, name: "commit"}
//     - {type: wait_execution, name: "walk", timeout_s: 120}
//
// Types: prompt (message), delay (seconds), segment_terrain (timeout_s), plan_footsteps
// (goal [x, y] or the executor's goal, timeout_s), commit_plan, wait_execution (timeout_s),
// print (message), continuous_walk (see continuous_walking.hpp).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "foothold/common/config.hpp"
#include "foothold/task_executor/continuous_walking.hpp"
#include "foothold/task_executor/planning.hpp"
#include "foothold/task_executor/task.hpp"

namespace foothold::task_executor {

/// What a sequence file's tasks fall back on when they do not say.
struct SequenceDefaults {
  Eigen::Vector2d goal_xy = Eigen::Vector2d::Zero();  // the course goal, world frame, metres
  double goal_tolerance_m = 0.3;
  PlanningOptions planning;
  WalkingOptions walking;
};

struct Sequence {
  std::string name;
  std::vector<TaskPtr> tasks;
};

/// Builds a sequence from a YAML file; throws ConfigError naming the file, line and key of an
/// unknown task type or a bad parameter.
Sequence load_sequence(const Config& config, const SequenceDefaults& defaults);

}  // namespace foothold::task_executor
