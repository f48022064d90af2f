// Reference solvers for the footstep planner (issue 6, solvers (a) and (c)):
//  * plan_footsteps_bonmin: the fast path's mixed-integer model written out in full (region
//    binaries with a tight big-M per row, yaw sector binaries for the chord sin/cos, monotone
//    trim binaries) and solved by Bonmin (COIN-OR; Cbc + Ipopt). It is the yardstick of
//    optimality, seconds to minutes per plan, not the planner the robot walks on.
//  * refine_plan_ipopt: Ipopt on the continuous variables with the assignment (feet,
//    regions) fixed and the exact sin/cos of yaw, the reach discs as true circles.
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <limits>
#include <string>
#include <vector>

namespace foothold::footstep_planner {

struct BonminOptions {
  /// Limit for the whole solve (both parities of the last foot) in CPU seconds of this
  /// process, which is what Bonmin measures; on a loaded machine the wall time is longer.
  double time_limit_s = 60.0;
  /// Bonmin algorithm: B-OA (outer approximation; the fastest here), B-Hyb or B-BB.
  std::string algorithm = "B-OA";
  /// Relative gap at which Bonmin stops and calls the plan optimal.
  double relative_gap = 1e-6;
  /// Only plans cheaper than this are sought (Bonmin's cutoff). With the fast path's cost
  /// less its claimed gap, an infeasible result (message "no plan cheaper than the upper
  /// bound") proves the fast plan within that gap of the optimum, usually far sooner than
  /// solving from scratch.
  double upper_bound = std::numeric_limits<double>::infinity();
  /// Prints Bonmin's and Ipopt's own logs to stdout.
  bool verbose = false;
};

/// Solves the same model as plan_footsteps (same regions after preprocessing, sectors,
/// tightened reach and containment, cost) to Bonmin's optimality. The plan's cost is that
/// model's cost; gap = (cost - Bonmin's bound) / cost. Every returned step sequence has
/// passed validate_plan; status as for plan_footsteps ("timeout" at the time limit without
/// a verified plan reaching the goal). Never throws on bad geometry.
Plan plan_footsteps_bonmin(const Problem& problem, const PlannerParams& params, const BonminOptions& options = {});

/// Cost of a plan with the exact rotation of each foot (the model's cost with (cos, sin) in
/// place of the sector chords): relative, final-step and goal terms plus the step cost.
double exact_plan_cost(const Problem& problem, const PlannerParams& params, const std::vector<PlannedStep>& steps);

struct Refinement {
  Plan plan;                 ///< the refined plan, or the input plan when refinement did not help
  double cost_before = 0.0;  ///< exact_plan_cost of the input
  double cost_after = 0.0;   ///< exact_plan_cost of `plan` (<= cost_before)
  bool improved = false;     ///< Ipopt's point was valid and cheaper, and was taken
  std::string ipopt_status;  ///< Ipopt's return status, for the log
};

/// Moves the steps of a valid plan (feet, count and regions fixed) to the exact-trigonometry
/// optimum near it: positions and yaw free, each foot's rotation exact, reach through the
/// two true discs, whole-foot containment in the step's region piece. The result passes
/// validate_plan and never costs more (by exact_plan_cost) than the input; plan.cost is set
/// to that cost, status and gap are kept (they refer to the mixed-integer model).
Refinement refine_plan_ipopt(const Problem& problem, const PlannerParams& params, const Plan& plan,
                             double time_limit_s = 5.0);

}  // namespace foothold::footstep_planner
