// Mixed-integer convex footstep planning over convex safe regions (Deits & Tedrake,
// Humanoids 2014), solved by our own branch-and-bound over (region, yaw sector) assignments
// with a convex QP per node. Every returned plan has passed validate_plan().
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <Eigen/Core>

#include <string>
#include <vector>

namespace foothold::footstep_planner {

/// A walkable region after preprocessing: its polygon projected onto the xy plane,
/// counter-clockwise, as half-planes a·p <= b with unit a.
struct Region {
  int id = 0;     ///< RegionInput::id
  int index = 0;  ///< index into Problem::regions
  Eigen::Vector4d plane_W;                     ///< unit normal with n_z > 0
  std::vector<Eigen::Vector2d> polygon_xy;     ///< counter-clockwise, strictly convex
  std::vector<Eigen::Vector2d> normals_xy;     ///< unit outward normal of each edge
  std::vector<double> offsets;                 ///< a·p <= offset per edge
  double z_min = 0.0, z_max = 0.0;             ///< height range over the polygon
  Eigen::Vector2d lo_xy, hi_xy;                ///< bounding box of the polygon shrunk by half the foot width

  /// Height of the plane at (x, y).
  double height(double x, double y) const {
    return -(plane_W[0] * x + plane_W[1] * y + plane_W[3]) / plane_W[2];
  }
  /// Signed distance from p to the polygon (negative inside).
  double signed_distance(const Eigen::Vector2d& p) const;
};

/// Sets RegionInput::start_sole on the regions that are a start foot's sole and little more
/// (a rectangle along the foot holding it, at most 1.5 cm larger on every side): the task
/// executor's stance soles. footstep-planner's service and one-shot both call it.
void mark_start_soles(Problem* problem, const PlannerParams& params);

/// Keeps the walkable regions of `input`: drops regions steeper than params.max_slope_rad,
/// facing down, degenerate (under 3 distinct vertices or ~zero area), non-convex, with
/// non-finite numbers, or too small to hold the foot. Each drop is described in `notes`.
std::vector<Region> preprocess_regions(const std::vector<RegionInput>& input,
                                       const PlannerParams& params, std::vector<std::string>* notes);

/// Roll and pitch that lay a foot with this yaw flat on the plane with unit normal n_W.
Eigen::Vector3d foot_rpy(const Eigen::Vector3d& n_W, double yaw_rad);

/// Checks a plan with exact trigonometry: feet alternate starting with the foot that did
/// not move last; each step is within the reachable box (forward/backward, min/max width)
/// and yaw and height limits of the previous foot; the whole foot rectangle lies inside its
/// region's polygon and its centre on the region's plane. Returns "" when valid, else the
/// first violation. `tolerance_m` allows for rounding.
std::string validate_plan(const Problem& problem, const PlannerParams& params,
                          const std::vector<PlannedStep>& steps, double tolerance_m = 1e-6);

/// Plans from the problem's start feet towards its goal. `previous` (optional) is a plan
/// from an earlier solve on nearly the same problem: its steps seed the search (warm
/// start), so a re-plan after one executed step finds its incumbent at once.
/// Never throws on bad geometry: the result's status and message say what was wrong.
Plan plan_footsteps(const Problem& problem, const PlannerParams& params,
                    const std::vector<PlannedStep>* previous = nullptr);

}  // namespace foothold::footstep_planner
