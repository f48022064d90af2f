// One-shot mode files: a footstep list in the planner's plan.json layout in, what the robot
// did out.
#pragma once

#include <string>
#include <vector>

#include "foothold/atlas_sim/stepping_sim.hpp"

namespace foothold::atlas_sim {

/// Parses {"steps":[{"foot":"left|right","position":[x,y,z],"rpy":[r,p,y]}, ...]} (other keys
/// are ignored, so footstep-planner's plan.json is accepted as it is). Steps get indices
/// 0, 1, ... and default timing. Throws InvalidInput naming `source` and the field.
std::vector<StepTarget> parse_steps_json(const std::string& text, const std::string& source);

/// The outcome of executing a step list from the course's start stance.
struct WalkResult {
  int completed_steps = 0;
  double duration_s = 0.0;
  BehaviorState behavior;              // fall_count 1 and the reason if it fell
  std::vector<StepTarget> landed;      // true sole pose of each step that touched down
};

/// Runs the simulator on `steps` until they are done or the robot falls (explicit clock,
/// faster than real time). A step list the controller refuses throws InvalidInput.
WalkResult walk(const terrain::World& world, const SimOptions& options,
                const std::vector<StepTarget>& steps);

/// {"course":..., "completed_steps":n, "fell":bool, "fall_code":c, "fall_reason":"...",
///  "duration_s":t, "landed":[{"index":k,"foot":"left","position":[x,y,z],"rpy":[r,p,y]}]}
std::string walk_result_json(const WalkResult& result, const std::string& course_name);

}  // namespace foothold::atlas_sim
