#include "foothold/footstep_planner/swing_profile.hpp"

#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace foothold::footstep_planner {
namespace {

// A region as the swing sees it: its polygon in xy, its xy bounding box, and z over xy.
struct Terrain {
  std::vector<Eigen::Vector2d> polygon_xy;
  Eigen::Vector2d lo, hi;
  double zx, zy, z0;  // z = zx x + zy y + z0
};

std::vector<Terrain> terrain_of(const Problem& problem, double max_tilt_rad) {
  std::vector<Terrain> out;
  const double min_nz = std::cos(max_tilt_rad);
  for (const RegionInput& r : problem.regions) {
    const Eigen::Vector4d& pl = r.plane_W;
    const double nn = pl.head<3>().norm();
    if (r.polygon_W.size() < 3 || !(nn > 0.0) || std::abs(pl.z()) / nn < min_nz) continue;
    Terrain t;
    t.zx = -pl.x() / pl.z();
    t.zy = -pl.y() / pl.z();
    t.z0 = -pl.w() / pl.z();
    t.lo = t.hi = r.polygon_W.front().head<2>();
    for (const Eigen::Vector3d& p : r.polygon_W) {
      t.polygon_xy.push_back(p.head<2>());
      t.lo = t.lo.cwiseMin(p.head<2>());
      t.hi = t.hi.cwiseMax(p.head<2>());
    }
    out.push_back(std::move(t));
  }
  return out;
}

// Highest point of any terrain inside the rectangle centred at c with axes (u, v) and
// half-sizes (hu, hv); -inf when no terrain overlaps it. The maximum of a plane over a
// convex polygon is at one of its vertices, so clipping each polygon by the rectangle's
// four sides and evaluating the plane at what is left is exact.
double highest_under(const std::vector<Terrain>& terrain, const Eigen::Vector2d& c, const Eigen::Vector2d& u,
                     const Eigen::Vector2d& v, double hu, double hv, std::vector<Eigen::Vector2d>* a,
                     std::vector<Eigen::Vector2d>* b) {
  const Eigen::Vector2d reach(std::abs(u.x()) * hu + std::abs(v.x()) * hv, std::abs(u.y()) * hu + std::abs(v.y()) * hv);
  const Eigen::Vector2d lo = c - reach, hi = c + reach;
  double best = -std::numeric_limits<double>::infinity();
  for (const Terrain& t : terrain) {
    if ((t.hi.array() < lo.array()).any() || (t.lo.array() > hi.array()).any()) continue;
    clip_halfplane(t.polygon_xy, u, u.dot(c) + hu, a);
    clip_halfplane(*a, -u, -u.dot(c) + hu, b);
    clip_halfplane(*b, v, v.dot(c) + hv, a);
    clip_halfplane(*a, -v, -v.dot(c) + hv, b);
    for (const Eigen::Vector2d& p : *b) best = std::max(best, t.zx * p.x() + t.zy * p.y() + t.z0);
  }
  return best;
}

}  // namespace

std::vector<SwingProfile> swing_profiles(const Problem& problem, const std::vector<PlannedStep>& steps,
                                         const SwingOptions& options) {
  const std::vector<Terrain> terrain = terrain_of(problem, options.max_tilt_rad);
  const double hu = 0.5 * options.foot_length_m + options.sole_margin_m;
  const double hv = 0.5 * options.foot_width_m + options.sole_margin_m;
  const double spacing = std::max(options.sample_spacing_m, 1e-3);
  std::vector<Eigen::Vector2d> scratch_a, scratch_b;
  FootPose last[2] = {problem.start_left, problem.start_right};
  std::vector<SwingProfile> profiles;
  profiles.reserve(steps.size());
  for (const PlannedStep& step : steps) {
    FootPose& from = last[step.foot == Foot::kLeft ? 0 : 1];
    const Eigen::Vector2d p0 = from.p_W.head<2>(), p1 = step.p_W.head<2>();
    const double length = (p1 - p0).norm();
    const double yaw0 = from.yaw_rad, dyaw = wrap_pi(step.rpy_rad.z() - from.yaw_rad);
    const int n = std::max(2, static_cast<int>(std::ceil(length / spacing)) + 1);
    SwingProfile profile;
    double highest = -std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double s = static_cast<double>(i) / (n - 1);
      const double yaw = yaw0 + s * dyaw;
      const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw)), v(-u.y(), u.x());
      const double z = highest_under(terrain, p0 + s * (p1 - p0), u, v, hu, hv, &scratch_a, &scratch_b);
      if (!std::isfinite(z)) continue;
      profile.path_dist_m.push_back(static_cast<float>(s * length));
      profile.height_m.push_back(static_cast<float>(z));
      highest = std::max(highest, z);
    }
    const double higher_foothold = std::max(from.p_W.z(), step.p_W.z());
    if (std::isfinite(highest)) profile.apex_height_m = std::max(0.0, highest + options.clearance_m - higher_foothold);
    profiles.push_back(std::move(profile));
    from = {step.p_W, step.rpy_rad.z()};
  }
  return profiles;
}

}  // namespace foothold::footstep_planner
