// Helpers shared by the planner's translation units (not installed).
#pragma once

#include "foothold/footstep_planner/planner.hpp"

#include <cmath>
#include <string>
#include <vector>

namespace foothold::footstep_planner {

/// Angle wrapped into (-π, π].
inline double wrap_pi(double a) {
  a = std::fmod(a + M_PI, 2.0 * M_PI);
  if (a <= 0) a += 2.0 * M_PI;
  return a - M_PI;
}

/// Worst distance between the chord and the unit arc over one yaw sector of this width
/// (sampled finely, padded): how much the piecewise-linear sin/cos may cut reach. The fast
/// path and the Bonmin model must tighten by the same amount.
double sector_chord_error(double sector_rad);

/// `poly` (convex, either orientation) clipped by the half-plane a·p <= b into *out
/// (Sutherland–Hodgman, one edge); *out keeps its capacity, so a caller reusing it clips
/// without allocating.
void clip_halfplane(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& a, double b,
                    std::vector<Eigen::Vector2d>* out);

/// validate_plan on already preprocessed regions (the planner calls it on every leaf).
std::string validate_plan_on(const std::vector<Region>& regions, const Problem& problem,
                             const PlannerParams& params, const std::vector<PlannedStep>& steps,
                             double tol);

}  // namespace foothold::footstep_planner
