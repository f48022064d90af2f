// Conversion between the DRC planning messages and the planner's types, shared by the
// planner's service mode and the task executor.
//
// Conventions (foothold's use of the DRC layouts):
//  * The start stance is the last left and the last right foot among the request's
//    existing_steps (the expected double support); both are required.
//  * An iris region's rows without a yaw term (|A[i][2]| <= 1e-9) bound the foothold's
//    surface polygon in x, y; it lies on the plane through seed_pose normal to its z axis.
//    Rows with a yaw term are C-space limits the planner does not need (it keeps the whole
//    foot inside the polygon itself) and are ignored.
//  * The response carries the new steps only (not the start stance). Each step's
//    infeasibility is 0 for a plan that reaches the goal; for a partial plan (status
//    infeasible / timeout with steps) it is the distance in metres by which the plan's
//    final stance misses the goal. An empty response means no plan.
//  * Each step carries the terrain under its swing (terrain_path_dist / terrain_height,
//    see swing_profile.hpp) and params.step_height raised from the request's default to
//    the apex that clears it.
#pragma once

#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/swing_profile.hpp"

#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>

namespace foothold::footstep_planner {

/// Request -> problem and parameters (params fields > 0 override `defaults`). Throws
/// InvalidInput naming the field for NaN, absurd sizes or a missing stance foot.
Problem problem_from_request(const drc::footstep_plan_request_t& request, const PlannerParams& defaults,
                             PlannerParams* params);

/// Plan -> response, with iris_region_assignments indexing the request's iris_regions and
/// each step's swing profile over the problem's regions.
drc::footstep_plan_t plan_to_message(const drc::footstep_plan_request_t& request, const Problem& problem,
                                     const Plan& plan, const SwingOptions& swing = {});

}  // namespace foothold::footstep_planner
