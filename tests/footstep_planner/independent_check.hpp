// A validity check written apart from the planner's own validator: it works on the raw
// input polygons (any vertex order), so a preprocessing or validator bug cannot hide a bad
// plan. Returns "" when the plan is physically walkable for the given parameters.
#pragma once

#include "foothold/footstep_planner/types.hpp"

#include <cmath>
#include <sstream>
#include <string>

namespace fp = foothold::footstep_planner;

inline bool inside_convex(const std::vector<Eigen::Vector3d>& poly, double x, double y, double tol) {
  // Inside iff the point is on the same side of every edge (either orientation).
  int sign = 0;
  for (size_t i = 0; i < poly.size(); ++i) {
    const auto& a = poly[i];
    const auto& b = poly[(i + 1) % poly.size()];
    const double len = std::hypot(b.x() - a.x(), b.y() - a.y());
    if (len < 1e-12) continue;
    const double c = ((b.x() - a.x()) * (y - a.y()) - (b.y() - a.y()) * (x - a.x())) / len;
    if (std::abs(c) <= tol) continue;
    const int s = c > 0 ? 1 : -1;
    if (sign == 0) sign = s;
    else if (s != sign) return false;
  }
  return true;
}

inline double plane_height(const Eigen::Vector4d& plane, double x, double y) {
  return -(plane[0] * x + plane[1] * y + plane[3]) / plane[2];
}

inline std::string independent_check(const fp::Problem& problem, const fp::PlannerParams& params,
                                     const std::vector<fp::PlannedStep>& steps) {
  fp::FootPose left = problem.start_left, right = problem.start_right;
  const double tol = 1e-5;
  for (size_t j = 0; j < steps.size(); ++j) {
    const auto& s = steps[j];
    std::ostringstream at;
    at << "step " << j << ": ";
    if (j > 0 && s.foot == steps[j - 1].foot) return at.str() + "same foot twice";
    const fp::FootPose& stance = s.foot == fp::Foot::kLeft ? right : left;
    const double side = s.foot == fp::Foot::kLeft ? 1.0 : -1.0;
    const double dx = s.p_W.x() - stance.p_W.x(), dy = s.p_W.y() - stance.p_W.y();
    const double fwd = std::cos(stance.yaw_rad) * dx + std::sin(stance.yaw_rad) * dy;
    const double lat = side * (-std::sin(stance.yaw_rad) * dx + std::cos(stance.yaw_rad) * dy);
    if (fwd > params.max_forward_m + tol || fwd < -params.max_backward_m - tol) return at.str() + "forward reach";
    if (lat > params.max_width_m + tol || lat < params.min_width_m - tol) return at.str() + "width";
    double dyaw = std::remainder(s.rpy_rad.z() - stance.yaw_rad, 2 * M_PI) * side;
    if (dyaw > params.yaw_outward_rad + 1e-6 || dyaw < -params.yaw_inward_rad - 1e-6) return at.str() + "yaw change";
    const double dz = s.p_W.z() - stance.p_W.z();
    if (dz > params.max_step_up_m + tol || dz < -params.max_step_down_m - tol) return at.str() + "height change";
    // The region (the union of its input polygons: a convex decomposition of one surface)
    // holds the whole sole, on its plane, facing up: every point of a 5 mm grid over the
    // sole lies in some polygon of that id.
    bool held = true;
    const int nx = static_cast<int>(std::ceil(params.foot_length_m / 0.005)), ny = static_cast<int>(std::ceil(params.foot_width_m / 0.005));
    for (int ix = 0; ix <= nx && held; ++ix) {
      for (int iy = 0; iy <= ny && held; ++iy) {
        const double cx = (ix / double(nx) - 0.5) * params.foot_length_m, cy = (iy / double(ny) - 0.5) * params.foot_width_m;
        const double x = s.p_W.x() + std::cos(s.rpy_rad.z()) * cx - std::sin(s.rpy_rad.z()) * cy;
        const double y = s.p_W.y() + std::sin(s.rpy_rad.z()) * cx + std::cos(s.rpy_rad.z()) * cy;
        bool in_some = false;
        for (const auto& r : problem.regions) {
          if (r.id != s.region_id) continue;
          const Eigen::Vector3d n = r.plane_W.head<3>().normalized();
          if (n.z() < std::cos(params.max_slope_rad)) continue;
          if (std::abs(plane_height(r.plane_W, s.p_W.x(), s.p_W.y()) - s.p_W.z()) > 1e-4) continue;
          in_some = in_some || inside_convex(r.polygon_W, x, y, -tol);
        }
        held = in_some;
      }
    }
    if (!held) return at.str() + "foot not wholly inside the walkable polygons of region " + std::to_string(s.region_id);
    // Nothing stands on top of the foot: sample the sole against every other surface.
    for (const auto& r : problem.regions) {
      if (std::abs(r.plane_W[2]) < 1e-6) continue;
      for (double kx : {-0.5, 0.0, 0.5})
        for (double ky : {-0.5, 0.0, 0.5}) {
          const double cx = kx * params.foot_length_m, cy = ky * params.foot_width_m;
          const double x = s.p_W.x() + std::cos(s.rpy_rad.z()) * cx - std::sin(s.rpy_rad.z()) * cy;
          const double y = s.p_W.y() + std::sin(s.rpy_rad.z()) * cx + std::cos(s.rpy_rad.z()) * cy;
          if (!inside_convex(r.polygon_W, x, y, -1e-3)) continue;
          const double above = plane_height(r.plane_W, x, y) - s.p_W.z();
          if (above > 0.05 && above < 1.5) return at.str() + "terrain above the foot (region " + std::to_string(r.id) + ")";
        }
    }
    fp::FootPose& moved = s.foot == fp::Foot::kLeft ? left : right;
    moved.p_W = s.p_W;
    moved.yaw_rad = s.rpy_rad.z();
  }
  return "";
}

/// Distance from the final stance's centre to the goal (xy).
inline double goal_miss_m(const fp::Problem& problem, const std::vector<fp::PlannedStep>& steps) {
  Eigen::Vector3d l = problem.start_left.p_W, r = problem.start_right.p_W;
  for (const auto& s : steps) (s.foot == fp::Foot::kLeft ? l : r) = s.p_W;
  return (0.5 * (l + r) - problem.goal.p_W).head<2>().norm();
}
