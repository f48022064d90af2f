// The global guide of long plans: a best-first search over exact footholds (not installed).
#pragma once

#include "foothold/footstep_planner/planner.hpp"

#include <chrono>
#include <vector>

namespace foothold::footstep_planner {

struct GuideResult {
  /// Alternating steps from the problem's start feet to a stance centred within
  /// params.goal_tolerance_m of `goal_xy`; every step passes validate_plan_on() on `regions`.
  /// Empty when none was found (which proves nothing: the search is not complete).
  std::vector<PlannedStep> steps;
  /// When no way to the goal was found: the steps to the stance found nearest to it.
  std::vector<PlannedStep> closest;
  long expanded = 0;       ///< stances expanded
  bool exhausted = false;  ///< every stance it can generate was expanded without reaching the goal
};

/// Weighted A* over stances. A successor of the foot that stands last is the other foot
/// placed, for each nearby region and a few yaws within the yaw limits, at the point of the
/// exact set of sole centres that hold the whole sole on that region *and* lie in the reach
/// box nearest to a few targets (nominal stride, towards the goal, square-up at the goal):
/// narrow stones and gap edges are found without a fine lattice. Costs count steps; the
/// heuristic is the stance centre's distance to the goal over the longest stride.
GuideResult plan_guide(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                       const Eigen::Vector2d& goal_xy, std::chrono::steady_clock::time_point deadline);

/// The valid step of `mover` from the stance foot `stance` (the validator's reach box, yaw
/// and height limits, the whole sole on one region, its centre on the region's plane) whose
/// sole centre is nearest to target_xy, at yaw_rad clamped into the yaw limits. False when
/// no region within reach holds the foot at that yaw.
bool nearest_step(const PlannerParams& params, const std::vector<Region>& regions, const FootPose& stance, Foot mover,
                  const Eigen::Vector2d& target_xy, double yaw_rad, PlannedStep* step);

}  // namespace foothold::footstep_planner
