// Top-view picture of a planning problem and its plan, for people.
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <string>

namespace foothold::footstep_planner {

/// Writes a PNG seen from above (x right, y up): regions filled by height (dark = low),
/// ignored regions as grey outlines, start feet as outlines, steps filled (left blue,
/// right red), the goal as a cross. Throws InvalidInput if the file cannot be written.
void render_plan_png(const std::string& path, const Problem& problem, const PlannerParams& params, const Plan& plan);

}  // namespace foothold::footstep_planner
