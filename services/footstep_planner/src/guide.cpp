// The global guide of long plans: weighted A* over exact footholds (see guide.hpp).
//
// Why footholds and not region sequences: what dead-ends the receding windows is which
// foot stands where (the stones hold a foot only at one yaw band and alternate sides; the
// block rows leave bands barely wider than the minimum step width). A region sequence says
// nothing about that; a chain of actual, validated stances does. Each successor is exact:
// the set of sole centres that keep the whole rotated sole inside a region is the region's
// polygon with every edge moved in by the sole's support along that edge's normal, and its
// intersection with the reach box is a convex polygon; the successor is that polygon's point
// nearest to a target, so it is valid by construction (and checked again).
#include "guide.hpp"
#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <queue>
#include <unordered_map>

namespace foothold::footstep_planner {
namespace {

struct Stance {
  Eigen::Vector3d p;
  double yaw;
  Foot foot;   // the foot this node places
  int region;  // index into the preprocessed regions, -1 for a start foot
  int parent;  // the node standing when this foot was placed (-1 for the first start foot)
  double g;
};

// Nearest point of a convex polygon (vertex list, either orientation) to t.
Eigen::Vector2d nearest_in(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& t) {
  const size_t n = poly.size();
  if (n == 1) return poly[0];
  double area2 = 0.0;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d& a = poly[i];
    const Eigen::Vector2d& b = poly[(i + 1) % n];
    area2 += a.x() * b.y() - a.y() * b.x();
  }
  const double orient = area2 >= 0 ? 1.0 : -1.0;
  bool inside = n >= 3;
  for (size_t i = 0; i < n && inside; ++i) {
    const Eigen::Vector2d a = poly[i], ab = poly[(i + 1) % n] - a;
    inside = orient * (ab.x() * (t.y() - a.y()) - ab.y() * (t.x() - a.x())) >= 0.0;
  }
  if (inside) return t;
  Eigen::Vector2d best = poly[0];
  double best_d = 1e300;
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = poly[i], ab = poly[(i + 1) % n] - a;
    const double len2 = ab.squaredNorm();
    const double s = len2 > 1e-18 ? std::clamp((t - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector2d q = a + s * ab;
    const double d = (q - t).squaredNorm();
    if (d < best_d) {
      best_d = d;
      best = q;
    }
  }
  return best;
}

// The sole centres that keep the whole sole, at this yaw, on `reg` and inside the reach
// box of a stance foot at P (u: its forward axis, v: sideways away from it): the region's
// edges moved in by the sole's support along their normals, clipped by the box.
void feasible_centres(const Region& reg, double yaw, const Eigen::Vector2d& P, const Eigen::Vector2d& u,
                      const Eigen::Vector2d& v, const PlannerParams& params, std::vector<Eigen::Vector2d>* poly,
                      std::vector<Eigen::Vector2d>* scratch) {
  const double hl = 0.5 * params.foot_length_m, hw = 0.5 * params.foot_width_m;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  poly->clear();
  for (const auto& [f, l] : {std::pair{-params.max_backward_m, params.min_width_m}, std::pair{params.max_forward_m, params.min_width_m},
                             std::pair{params.max_forward_m, params.max_width_m}, std::pair{-params.max_backward_m, params.max_width_m}})
    poly->push_back(P + f * u + l * v);
  for (size_t e = 0; e < reg.normals_xy.size() && !poly->empty(); ++e) {
    const Eigen::Vector2d& nrm = reg.normals_xy[e];
    const double support = hl * std::abs(nrm.x() * cy + nrm.y() * sy) + hw * std::abs(-nrm.x() * sy + nrm.y() * cy);
    clip_halfplane(*poly, nrm, reg.offsets[e] - support - 1e-9, scratch);
    poly->swap(*scratch);
  }
}

// Exact check of a sole centre q (at yaw, on reg) stepped from the stance foot at stance_p:
// reach box, height limits, every corner inside the region. Returns its height or NaN.
double exact_height(const Region& reg, double yaw, const Eigen::Vector3d& stance_p, const Eigen::Vector2d& u,
                    const Eigen::Vector2d& v, const Eigen::Vector2d& q, const PlannerParams& params) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double z = reg.height(q.x(), q.y());
  const double dz = z - stance_p.z();
  if (dz > params.max_step_up_m || dz < -params.max_step_down_m) return nan;
  const Eigen::Vector2d d = q - stance_p.head<2>();
  const double fwd = u.dot(d), lat = v.dot(d);
  if (fwd > params.max_forward_m + 1e-7 || fwd < -params.max_backward_m - 1e-7 || lat < params.min_width_m - 1e-7 ||
      lat > params.max_width_m + 1e-7)
    return nan;
  const double hl = 0.5 * params.foot_length_m, hw = 0.5 * params.foot_width_m;
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  for (double kx : {-hl, hl})
    for (double ky : {-hw, hw}) {
      const Eigen::Vector2d corner(q.x() + cy * kx - sy * ky, q.y() + sy * kx + cy * ky);
      for (size_t e = 0; e < reg.normals_xy.size(); ++e)
        if (reg.normals_xy[e].dot(corner) > reg.offsets[e] + 1e-7) return nan;
    }
  return z;
}

bool near_enough(const Region& reg, const Eigen::Vector3d& p, double reach, const PlannerParams& params) {
  const double dx = std::max({0.0, reg.lo_xy.x() - p.x(), p.x() - reg.hi_xy.x()});
  const double dy = std::max({0.0, reg.lo_xy.y() - p.y(), p.y() - reg.hi_xy.y()});
  return std::hypot(dx, dy) <= reach + 1e-9 && reg.z_min - p.z() <= params.max_step_up_m &&
         p.z() - reg.z_max <= params.max_step_down_m;
}

}  // namespace

GuideResult plan_guide(const Problem& problem, const PlannerParams& params, const std::vector<Region>& regions,
                       const Eigen::Vector2d& goal_xy, std::chrono::steady_clock::time_point deadline) {
  GuideResult out;
  const int nr = static_cast<int>(regions.size());
  const double reach = std::hypot(std::max(params.max_forward_m, params.max_backward_m), params.max_width_m);
  const double goal_tol = 0.9 * params.goal_tolerance_m;
  const double gyaw = problem.goal.yaw_rad;
  // Inflated heuristic (weighted A*): the guide needs a way through quickly, not the fewest
  // steps; the windows that follow it optimise the steps.
  const double inflation = 2.0;
  const double stride = std::max(params.max_forward_m, 0.05);

  std::vector<Stance> nodes;
  nodes.reserve(1 << 14);
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
  std::unordered_map<uint64_t, double> best_g;
  auto key = [](const Eigen::Vector3d& p, double yaw, Foot foot) {
    const uint64_t ix = static_cast<uint64_t>(std::llround(p.x() / 0.04)) & 0xFFFFF;
    const uint64_t iy = static_cast<uint64_t>(std::llround(p.y() / 0.04)) & 0xFFFFF;
    const uint64_t it = static_cast<uint64_t>(std::llround(wrap_pi(yaw) / (M_PI / 32)) + 64) & 0x7F;
    return (ix << 28) | (iy << 8) | (it << 1) | (foot == Foot::kLeft ? 0u : 1u);
  };
  auto centre = [&](const Stance& a, const Stance& b) { return Eigen::Vector2d(0.5 * (a.p + b.p).head<2>()); };

  for (Foot mover : {Foot::kLeft, Foot::kRight}) {
    if (problem.first_foot && mover != *problem.first_foot) continue;
    const FootPose& m = mover == Foot::kLeft ? problem.start_left : problem.start_right;
    const FootPose& s = mover == Foot::kLeft ? problem.start_right : problem.start_left;
    nodes.push_back({m.p_W, m.yaw_rad, mover, -1, -1, 0.0});
    nodes.push_back({s.p_W, s.yaw_rad, other(mover), -1, static_cast<int>(nodes.size()) - 1, 0.0});
    const double h = (centre(nodes[nodes.size() - 2], nodes.back()) - goal_xy).norm() / stride;
    open.push({inflation * h, static_cast<int>(nodes.size()) - 1});
  }

  std::vector<int> near;
  std::vector<Eigen::Vector2d> poly, clipped;
  std::vector<double> yaws;
  int goal_node = -1;
  bool timed_out = false;
  while (!open.empty() && goal_node < 0) {
    if ((out.expanded & 31) == 0 && std::chrono::steady_clock::now() >= deadline) {
      timed_out = true;
      break;
    }
    const int ni = open.top().second;
    open.pop();
    const Stance st = nodes[ni];
    if (st.parent >= 0 && st.region >= 0) {
      const auto it = best_g.find(key(st.p, st.yaw, st.foot));
      if (it != best_g.end() && it->second < st.g - 1e-12) continue;  // superseded
    }
    ++out.expanded;
    const Foot mover = other(st.foot);
    const double sigma = side_sign(mover);
    const double c = std::cos(st.yaw), s = std::sin(st.yaw);
    const Eigen::Vector2d u(c, s), v(-sigma * s, sigma * c);  // forward, and sideways away from the stance foot
    const Eigen::Vector2d P = st.p.head<2>();

    near.clear();
    for (int r = 0; r < nr; ++r)
      if (near_enough(regions[r], st.p, reach, params)) near.push_back(r);
    // Yaws within the limits: the stance's own, halfway and fully outward, slightly
    // inward, and the goal's yaw clamped to the limits (so the final stance can square up).
    yaws.clear();
    for (double d : {0.0, -params.yaw_inward_rad, 0.5 * params.yaw_outward_rad, params.yaw_outward_rad,
                     std::clamp(sigma * wrap_pi(gyaw - st.yaw), -params.yaw_inward_rad, params.yaw_outward_rad)}) {
      bool dup = false;
      for (double y : yaws) dup = dup || std::abs(y - (st.yaw + sigma * d)) < 1e-6;
      if (!dup) yaws.push_back(st.yaw + sigma * d);
    }
    const Eigen::Vector2d goal_foot = goal_xy + 0.5 * sigma * params.nominal_width_m * Eigen::Vector2d(-std::sin(gyaw), std::cos(gyaw));
    // Strides (nominal, longest, widest, in place, backwards) and the goal stance.
    const Eigen::Vector2d targets[] = {
        P + params.nominal_forward_m * u + params.nominal_width_m * v,
        P + params.max_forward_m * u + params.nominal_width_m * v,
        P + params.max_forward_m * u + params.max_width_m * v,
        P + params.max_width_m * v,
        P + params.nominal_width_m * v,
        P - params.max_backward_m * u + params.nominal_width_m * v,
        goal_foot,          // the goal stance's foot
        2.0 * goal_xy - P,  // a stance centred on the goal
    };
    for (int r : near) {
      const Region& reg = regions[r];
      for (double yaw : yaws) {
        feasible_centres(reg, yaw, P, u, v, params, &poly, &clipped);
        if (poly.empty()) continue;
        for (const Eigen::Vector2d& t : targets) {
          const Eigen::Vector2d q = nearest_in(poly, t);
          const double z = exact_height(reg, yaw, st.p, u, v, q, params);
          if (std::isnan(z)) continue;
          const Eigen::Vector2d d = q - P;
          const double fwd = u.dot(d), lat = v.dot(d), dz = z - st.p.z();
          const Eigen::Vector3d p(q.x(), q.y(), z);
          const double dev = (fwd - params.nominal_forward_m) * (fwd - params.nominal_forward_m) +
                             (lat - params.nominal_width_m) * (lat - params.nominal_width_m) + dz * dz;
          const double g = st.g + 1.0 + 2.0 * dev;
          const uint64_t k = key(p, yaw, mover);
          const auto it = best_g.find(k);
          if (it != best_g.end() && it->second <= g) continue;
          best_g[k] = g;
          nodes.push_back({p, yaw, mover, r, ni, g});
          const int id = static_cast<int>(nodes.size()) - 1;
          const double miss = (0.5 * (P + q) - goal_xy).norm();
          if (miss <= goal_tol) {
            goal_node = id;
            break;
          }
          open.push({g + inflation * miss / stride, id});
        }
        if (goal_node >= 0) break;
      }
      if (goal_node >= 0) break;
    }
  }
  const bool reached = goal_node >= 0;
  out.exhausted = !reached && !timed_out;
  if (!reached) {
    // The way towards the stance nearest the goal, for a plan that approaches it.
    double nearest = (centre(nodes[0], nodes[1]) - goal_xy).norm();
    for (size_t i = 0; i < nodes.size(); ++i) {
      if (nodes[i].region < 0) continue;
      const double d = (centre(nodes[nodes[i].parent], nodes[i]) - goal_xy).norm();
      if (d < nearest) {
        nearest = d;
        goal_node = static_cast<int>(i);
      }
    }
    if (goal_node < 0) return out;
  }
  for (int i = goal_node; nodes[i].region >= 0; i = nodes[i].parent) {
    const Stance& n = nodes[i];
    const Region& reg = regions[n.region];
    PlannedStep step;
    step.foot = n.foot;
    step.p_W = n.p;
    step.rpy_rad = foot_rpy(reg.plane_W.head<3>(), wrap_pi(n.yaw));
    step.region_id = reg.id;
    step.region_index = reg.index;
    out.steps.push_back(step);
  }
  std::reverse(out.steps.begin(), out.steps.end());
  // Valid by construction; the check guards the construction.
  if (!validate_plan_on(regions, problem, params, out.steps, 1e-6).empty()) out.steps.clear();
  if (!reached) out.closest.swap(out.steps);
  return out;
}

bool nearest_step(const PlannerParams& params, const std::vector<Region>& regions, const FootPose& stance, Foot mover,
                  const Eigen::Vector2d& target_xy, double yaw_rad, PlannedStep* step) {
  const double sigma = side_sign(mover);
  const double yaw = stance.yaw_rad + sigma * std::clamp(sigma * wrap_pi(yaw_rad - stance.yaw_rad), -params.yaw_inward_rad,
                                                         params.yaw_outward_rad);
  const double c = std::cos(stance.yaw_rad), s = std::sin(stance.yaw_rad);
  const Eigen::Vector2d u(c, s), v(-sigma * s, sigma * c);
  const double reach = std::hypot(std::max(params.max_forward_m, params.max_backward_m), params.max_width_m);
  std::vector<Eigen::Vector2d> poly, scratch;
  double best = std::numeric_limits<double>::infinity();
  for (const Region& reg : regions) {
    if (!near_enough(reg, stance.p_W, reach, params)) continue;
    feasible_centres(reg, yaw, stance.p_W.head<2>(), u, v, params, &poly, &scratch);
    if (poly.empty()) continue;
    const Eigen::Vector2d q = nearest_in(poly, target_xy);
    const double z = exact_height(reg, yaw, stance.p_W, u, v, q, params);
    if (std::isnan(z) || (q - target_xy).norm() >= best) continue;
    best = (q - target_xy).norm();
    step->foot = mover;
    step->p_W << q, z;
    step->rpy_rad = foot_rpy(reg.plane_W.head<3>(), wrap_pi(yaw));
    step->region_id = reg.id;
    step->region_index = reg.index;
  }
  return std::isfinite(best);
}

}  // namespace foothold::footstep_planner
