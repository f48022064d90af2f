#include "mi_model.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>

namespace foothold::footstep_planner::mi {

Geometry::Geometry(const Problem& problem, const PlannerParams& params) : problem_(problem), params_(params) {
  const double yl = problem.start_left.yaw_rad;
  theta_ref = yl + 0.5 * wrap_pi(problem.start_right.yaw_rad - yl);
  w = params.yaw_sector_rad;
  e = sector_chord_error(w);  // the fast path's bound, so both tighten by the same amount
  const double x0 = -params.max_backward_m, x1 = params.max_forward_m;
  const double y0 = params.min_width_m, y1 = params.max_width_m;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  if (!params.rounded_reach) {
    // The lens through the box's side midpoints (Deits & Tedrake's two circles).
    const double hx = 0.5 * (x1 - x0), hy = 0.5 * (y1 - y0);
    const double r = (hx * hx + hy * hy) / (2.0 * hy);
    discs = {{Eigen::Vector2d(cx, y1 - r), r, 16}, {Eigen::Vector2d(cx, y0 + r), r, 16}};
  } else {
    // Four 1 m discs with their apexes on the box's sides.
    discs = {{Eigen::Vector2d(cx, y1 - 1.0), 1.0, 32},
             {Eigen::Vector2d(cx, y0 + 1.0), 1.0, 32},
             {Eigen::Vector2d(x1 - 1.0, cy), 1.0, 32},
             {Eigen::Vector2d(x0 + 1.0, cy), 1.0, 32}};
  }
  reach_max = std::hypot(std::max(params.max_forward_m, params.max_backward_m), params.max_width_m);
  corner[0] = Eigen::Vector2d(0.5 * params.foot_length_m, 0.5 * params.foot_width_m);
  corner[1] = Eigen::Vector2d(0.5 * params.foot_length_m, -0.5 * params.foot_width_m);
  corner[2] = -corner[0];
  corner[3] = -corner[1];
  start[0] = problem.start_left;
  start[1] = problem.start_right;
  for (FootPose& f : start) f.yaw_rad = theta_ref + wrap_pi(f.yaw_rad - theta_ref);
  goal_yaw = theta_ref + wrap_pi(problem.goal.yaw_rad - theta_ref);
}

int Geometry::sector_of(double theta) const { return static_cast<int>(std::floor((theta - theta_ref) / w + 0.5)); }

void Geometry::chord(int k, double* gc, double* c0, double* gs, double* s0) const {
  const double lo = sector_lo(k), hi = sector_hi(k);
  *gc = (std::cos(hi) - std::cos(lo)) / w;
  *gs = (std::sin(hi) - std::sin(lo)) / w;
  *c0 = std::cos(lo) - *gc * lo;
  *s0 = std::sin(lo) - *gs * lo;
}

void Geometry::yaw_limits(Foot moving, double* dmin, double* dmax) const {
  if (moving == Foot::kLeft) {
    *dmin = -params_.yaw_inward_rad;
    *dmax = params_.yaw_outward_rad;
  } else {
    *dmin = -params_.yaw_outward_rad;
    *dmax = params_.yaw_inward_rad;
  }
}

Eigen::Vector2d Geometry::goal_foot(Foot f) const {
  const double g = problem_.goal.yaw_rad;
  const double half = 0.5 * side_sign(f) * params_.nominal_width_m;
  return problem_.goal.p_W.head<2>() + Eigen::Vector2d(-std::sin(g) * half, std::cos(g) * half);
}

double box_distance(const Region& a, const Region& b) {
  const double dx = std::max({0.0, b.lo_xy.x() - a.hi_xy.x(), a.lo_xy.x() - b.hi_xy.x()});
  const double dy = std::max({0.0, b.lo_xy.y() - a.hi_xy.y(), a.lo_xy.y() - b.hi_xy.y()});
  return std::hypot(dx, dy);
}

std::vector<int> steps_to_regions(const std::vector<Region>& regions, const Geometry& g, const PlannerParams& params) {
  const int nr = static_cast<int>(regions.size());
  std::vector<int> depth(nr, -1);
  std::vector<int> queue;
  for (int r = 0; r < nr; ++r) {
    const Region& cand = regions[r];
    for (const FootPose& st : g.start) {
      const double dx = std::max({0.0, cand.lo_xy.x() - st.p_W.x(), st.p_W.x() - cand.hi_xy.x()});
      const double dy = std::max({0.0, cand.lo_xy.y() - st.p_W.y(), st.p_W.y() - cand.hi_xy.y()});
      if (depth[r] < 0 && std::hypot(dx, dy) <= g.reach_max + 1e-9 && cand.z_min - st.p_W.z() <= params.max_step_up_m &&
          st.p_W.z() - cand.z_max <= params.max_step_down_m) {
        depth[r] = 1;
        queue.push_back(r);
      }
    }
  }
  for (size_t head = 0; head < queue.size(); ++head) {
    const int a = queue[head];
    for (int b = 0; b < nr; ++b) {
      if (depth[b] >= 0 || box_distance(regions[a], regions[b]) > g.reach_max + 1e-9) continue;
      if (regions[b].z_min - regions[a].z_max > params.max_step_up_m ||
          regions[a].z_min - regions[b].z_max > params.max_step_down_m)
        continue;
      depth[b] = depth[a] + 1;
      queue.push_back(b);
    }
  }
  return depth;
}

int steps_to_goal_lower_bound(const std::vector<Region>& regions, const std::vector<int>& depth, const Problem& problem,
                              const Geometry& g) {
  const Eigen::Vector2d goal = problem.goal.p_W.head<2>();
  const Eigen::Vector2d s = 0.5 * (g.start[0].p_W + g.start[1].p_W).head<2>();
  // The stance centre moves at most reach_max per step (see planner.cpp).
  const int by_distance = static_cast<int>(std::floor((goal - s).norm() / g.reach_max));
  int best = -1;
  for (size_t r = 0; r < regions.size(); ++r) {
    if (depth[r] < 0 || regions[r].signed_distance(goal) > 0.0) continue;
    if (best < 0 || depth[r] < best) best = depth[r];
  }
  return best < 0 ? -1 : std::max(best, by_distance);
}

std::string unusable_input(const Problem& p, const PlannerParams& params, const std::vector<Region>& regions) {
  const bool finite = p.start_left.p_W.allFinite() && p.start_right.p_W.allFinite() &&
                      std::isfinite(p.start_left.yaw_rad) && std::isfinite(p.start_right.yaw_rad) &&
                      p.goal.p_W.allFinite() && std::isfinite(p.goal.yaw_rad);
  if (!finite) return "start or goal is not finite";
  if (params.max_steps < 1 || params.min_steps < 1 || params.min_steps > params.max_steps)
    return "max_steps must be >= min_steps >= 1";
  if (p.regions.empty()) return "empty region list";
  if (regions.empty()) return "no walkable region";
  // The fast path's tolerance for a start foot beside its (segmented, hence shrunken) region.
  auto on_some_region = [&](const Eigen::Vector3d& q) {
    for (const Region& r : regions)
      if (r.signed_distance(q.head<2>()) <= 0.12 && std::abs(r.height(q.x(), q.y()) - q.z()) <= 0.1) return true;
    return false;
  };
  if (!on_some_region(p.start_left.p_W)) return "start left foot is on no walkable region";
  if (!on_some_region(p.start_right.p_W)) return "start right foot is on no walkable region";
  return "";
}

double goal_miss_m(const Problem& problem, const std::vector<PlannedStep>& steps) {
  if (steps.empty()) return (0.5 * (problem.start_left.p_W + problem.start_right.p_W) - problem.goal.p_W).head<2>().norm();
  const PlannedStep& last = steps.back();
  const Eigen::Vector3d& other_foot =
      steps.size() >= 2 ? steps[steps.size() - 2].p_W
                        : (last.foot == Foot::kLeft ? problem.start_right.p_W : problem.start_left.p_W);
  return (0.5 * (last.p_W + other_foot) - problem.goal.p_W).head<2>().norm();
}

}  // namespace foothold::footstep_planner::mi
