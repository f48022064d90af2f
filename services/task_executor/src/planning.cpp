#include "foothold/task_executor/planning.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>

#include "foothold/common/geometry.hpp"

namespace foothold::task_executor {

Eigen::Isometry3d Stance::frame_W() const {
  const Eigen::Vector3d origin = 0.5 * (left_W.translation() + right_W.translation());
  const double yaw_l = yaw_of(left_W.linear());
  const double yaw_r = yaw_of(right_W.linear());
  const double yaw = yaw_l + 0.5 * wrap_angle(yaw_r - yaw_l);
  return make_isometry(origin.x(), origin.y(), origin.z(), 0, 0, yaw);
}

namespace {

// Half-extent of the foot rectangle along unit direction a (2D), for foot yaw `yaw`.
double foot_support(const Eigen::Vector2d& a, double yaw, double half_length, double half_width) {
  const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw));
  const Eigen::Vector2d v(-std::sin(yaw), std::cos(yaw));
  return half_length * std::abs(a.dot(u)) + half_width * std::abs(a.dot(v));
}

// Largest support over the yaw window. The support is a sum of |cos| terms whose maxima sit
// at the window ends or where the foot's diagonal aligns with a; dense sampling with a 1 mm
// margin covers the latter.
double max_foot_support(const Eigen::Vector2d& a, double yaw_lo, double yaw_hi, double half_length,
                        double half_width) {
  constexpr int kSamples = 64;
  double best = 0.0;
  for (int i = 0; i <= kSamples; ++i) {
    const double yaw = yaw_lo + (yaw_hi - yaw_lo) * i / kSamples;
    best = std::max(best, foot_support(a, yaw, half_length, half_width));
  }
  return best + 0.001;
}

double polygon_area_xy(const std::vector<Eigen::Vector2d>& poly) {
  double area = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const auto& p = poly[i];
    const auto& q = poly[(i + 1) % poly.size()];
    area += p.x() * q.y() - q.x() * p.y();
  }
  return 0.5 * area;
}

// Extent of the polygon along unit direction a.
double width_along(const std::vector<Eigen::Vector2d>& poly, const Eigen::Vector2d& a) {
  double lo = 1e300, hi = -1e300;
  for (const auto& p : poly) {
    lo = std::min(lo, a.dot(p));
    hi = std::max(hi, a.dot(p));
  }
  return hi - lo;
}

// With shrink_for_foot the rows bound the foot centre, and pieces too small or too narrow
// for a foot are left out unless require_foot_fits is false (the stance soles hold the feet
// by definition). Without, the rows are the piece's edges and every piece goes to the
// planner: it keeps the whole foot inside a region itself, drops the regions too small for
// a foot, and still treats them as terrain standing on the regions below (a stair tread the
// foot cannot use must still keep the foot off the ground beneath it).
// A region whose normal is finite and within max_slope_deg of vertical (atlas-sim falls on
// steeper faces).
bool walkable(const foothold::planar_region_t& region, const PlanningOptions& options) {
  const Eigen::Vector3d n(region.normal[0], region.normal[1], region.normal[2]);
  return n.allFinite() && n.norm() >= 0.5 && n.z() / n.norm() >= std::cos(options.max_slope_deg * M_PI / 180.0);
}

void add_region(const std::vector<std::vector<float>>& vertices, const double normal[3], double offset,
                double heading_rad, const PlanningOptions& options, bool require_foot_fits,
                std::vector<drc::iris_region_t>* out) {
  if (vertices.size() < 3) return;
  std::vector<Eigen::Vector2d> poly;
  poly.reserve(vertices.size());
  for (const auto& v : vertices) {
    if (v.size() != 3 || !std::isfinite(v[0]) || !std::isfinite(v[1])) return;
    poly.emplace_back(v[0], v[1]);
  }
  double area = polygon_area_xy(poly);
  if (area < 0) {  // accept clockwise input too
    std::reverse(poly.begin(), poly.end());
    area = -area;
  }
  const bool drop_unfit = options.shrink_for_foot && require_foot_fits;
  if (drop_unfit && area < options.min_region_area_m2) return;

  const double yaw_lo = heading_rad - options.yaw_window_rad;
  const double yaw_hi = heading_rad + options.yaw_window_rad;
  const double half_length = 0.5 * options.foot_length_m;
  const double half_width = 0.5 * options.foot_width_m;
  // The edge margin gives way where the piece is barely wider than a foot facing the
  // heading (a 30 cm stair tread under a 25 cm sole): it may not take away more than leaves
  // the foot centre kPlacement_m of room either side, or stairs would be unwalkable.
  constexpr double kPlacement_m = 0.005;

  std::vector<Eigen::Vector3d> rows;  // (a_x, a_y, b)
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Eigen::Vector2d edge = poly[(i + 1) % poly.size()] - poly[i];
    if (edge.norm() < 1e-6) continue;
    const Eigen::Vector2d a = Eigen::Vector2d(edge.y(), -edge.x()).normalized();  // outward (CCW)
    const double spare = 0.5 * width_along(poly, a) - foot_support(a, heading_rad, half_length, half_width) - kPlacement_m;
    const double margin = std::clamp(spare, 0.0, options.edge_margin_m);
    const double shrink = options.shrink_for_foot ? max_foot_support(a, yaw_lo, yaw_hi, half_length, half_width) : 0.0;
    rows.emplace_back(a.x(), a.y(), a.dot(poly[i]) - margin - shrink);
  }
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& p : poly) centroid += p;
  centroid /= static_cast<double>(poly.size());
  if (drop_unfit) {
    // The shrunk set must still hold a foot centre: the vertex centroid is the test.
    for (const auto& row : rows) {
      if (row.x() * centroid.x() + row.y() * centroid.y() > row.z()) return;
    }
  }

  const int yaw_rows = options.shrink_for_foot ? 2 : 0;
  const int m = static_cast<int>(rows.size()) + yaw_rows;
  drc::iris_region_t region{};
  region.utime = 0;
  region.lin_con.m = m;
  region.lin_con.n = 3;
  region.lin_con.m_times_n = 3 * m;
  region.lin_con.A.assign(3 * m, 0.0);
  region.lin_con.b.assign(m, 0.0);
  auto A = [&](int row, int col) -> double& { return region.lin_con.A[col * m + row]; };  // column-major
  for (int r = 0; r < static_cast<int>(rows.size()); ++r) {
    A(r, 0) = rows[r].x();
    A(r, 1) = rows[r].y();
    region.lin_con.b[r] = rows[r].z();
  }
  if (yaw_rows > 0) {
    A(m - 2, 2) = 1.0;
    region.lin_con.b[m - 2] = yaw_hi;
    A(m - 1, 2) = -1.0;
    region.lin_con.b[m - 1] = -yaw_lo;
  }

  // Seed pose: on the plane above the centroid, z axis along the plane normal.
  const Eigen::Vector3d n = Eigen::Vector3d(normal[0], normal[1], normal[2]).normalized();
  const double z = -(offset + n.x() * centroid.x() + n.y() * centroid.y()) / n.z();
  Eigen::Vector3d x_axis = Eigen::Vector3d::UnitX() - n.x() * n;
  if (x_axis.norm() < 1e-6) x_axis = Eigen::Vector3d::UnitY() - n.y() * n;
  x_axis.normalize();
  Eigen::Isometry3d seed = Eigen::Isometry3d::Identity();
  seed.linear().col(0) = x_axis;
  seed.linear().col(1) = n.cross(x_axis);
  seed.linear().col(2) = n;
  seed.translation() = Eigen::Vector3d(centroid.x(), centroid.y(), z);
  region.seed_pose = to_position_3d(seed);
  out->push_back(region);
}

}  // namespace

std::vector<drc::iris_region_t> make_iris_regions(const foothold::planar_region_list_t& regions,
                                                  double heading_rad, const PlanningOptions& options) {
  std::vector<drc::iris_region_t> out;
  for (const auto& region : regions.regions) {
    if (!walkable(region, options)) continue;
    if (region.n_convex_pieces > 0) {
      for (const auto& piece : region.convex_pieces) {
        add_region(piece.vertices, region.normal, region.offset, heading_rad, options, true, &out);
      }
    } else {
      add_region(region.hull, region.normal, region.offset, heading_rad, options, true, &out);
    }
  }
  return out;
}

namespace {

// A stance sole region is the sole plus this much: a region exactly the size of a foot has
// no room for a foot centre, and the planner (rightly) drops such regions.
constexpr double kSoleSlack_m = 0.01;

// A foot re-landing this close to where it stands steps in place: the same foothold.
constexpr double kInPlace_m = 0.03;

// Sole-frame bounds of a stance sole region.
struct SoleBox {
  double lo_u, hi_u, lo_v, hi_v;
};

SoleBox full_sole_box(const PlanningOptions& options) {
  const double hx = 0.5 * options.foot_length_m + kSoleSlack_m, hy = 0.5 * options.foot_width_m + kSoleSlack_m;
  return {-hx, hx, -hy, hy};
}

void add_sole_region(const Eigen::Isometry3d& X_WF, const SoleBox& box, double heading_rad,
                     const PlanningOptions& options, std::vector<drc::iris_region_t>* out) {
  const Eigen::Vector3d n = X_WF.linear().col(2);
  const double normal[3] = {n.x(), n.y(), n.z()};
  std::vector<std::vector<float>> sole;
  for (const auto& [u, v] : {std::pair{box.hi_u, box.lo_v}, {box.hi_u, box.hi_v}, {box.lo_u, box.hi_v}, {box.lo_u, box.lo_v}}) {
    const Eigen::Vector3d p = X_WF * Eigen::Vector3d(u, v, 0.0);
    sole.push_back({static_cast<float>(p.x()), static_cast<float>(p.y()), static_cast<float>(p.z())});
  }
  // Where the foot stands is known exactly: no edge margin for segmentation's uncertainty.
  PlanningOptions exact = options;
  exact.edge_margin_m = 0.0;
  add_region(sole, normal, -n.dot(X_WF.translation()), heading_rad, exact, false, out);
}

// True when the point p_F (sole frame of the foot) lies in the sole region of the anchor,
// X_AF being the foot's pose in the anchor's sole frame, within tol_m.
bool in_anchor_region(const Eigen::Isometry3d& X_AF, const Eigen::Vector2d& p_F, const SoleBox& full, double tol_m) {
  const Eigen::Vector3d a = X_AF * Eigen::Vector3d(p_F.x(), p_F.y(), 0.0);
  return a.x() >= full.lo_u - tol_m && a.x() <= full.hi_u + tol_m && a.y() >= full.lo_v - tol_m &&
         a.y() <= full.hi_v + tol_m;
}

// The sole box of the foot at X_WF shrunk, side by side, until its corners lie in the
// anchor's sole region; nothing when that leaves less than the sole itself.
std::optional<SoleBox> clip_to_anchor(const Eigen::Isometry3d& X_WF, const Eigen::Isometry3d& anchor_W,
                                      const PlanningOptions& options) {
  const SoleBox full = full_sole_box(options);
  const Eigen::Isometry3d X_AF = anchor_W.inverse() * X_WF;
  if (std::abs(X_AF.translation().z()) > 0.02) return std::nullopt;  // another foothold
  SoleBox box = full;
  // The anchor is at most a few degrees off: moving a side in by a corner's excess along
  // the anchor's axes brings the corner inside within a few rounds.
  for (int round = 0; round < 8; ++round) {
    bool inside = true;
    for (const double su : {-1.0, 1.0}) {
      for (const double sv : {-1.0, 1.0}) {
        const Eigen::Vector2d corner(su < 0 ? box.lo_u : box.hi_u, sv < 0 ? box.lo_v : box.hi_v);
        const Eigen::Vector3d a = X_AF * Eigen::Vector3d(corner.x(), corner.y(), 0.0);
        const double over_u = std::max(a.x() - full.hi_u, full.lo_u - a.x());
        const double over_v = std::max(a.y() - full.hi_v, full.lo_v - a.y());
        if (over_u <= 0 && over_v <= 0) continue;
        inside = false;
        constexpr double kStep_m = 1e-4;
        if (over_u > 0) (su < 0 ? box.lo_u : box.hi_u) -= su * (over_u + kStep_m);
        if (over_v > 0) (sv < 0 ? box.lo_v : box.hi_v) -= sv * (over_v + kStep_m);
      }
    }
    if (inside) break;
  }
  const double hl = 0.5 * options.foot_length_m, hw = 0.5 * options.foot_width_m;
  if (box.lo_u > -hl || box.hi_u < hl || box.lo_v > -hw || box.hi_v < hw) return std::nullopt;
  for (const double u : {box.lo_u, box.hi_u})
    for (const double v : {box.lo_v, box.hi_v})
      if (!in_anchor_region(X_AF, {u, v}, full, 1e-3)) return std::nullopt;
  return box;
}

}  // namespace

std::vector<drc::iris_region_t> stance_iris_regions(const Stance& stance, double heading_rad,
                                                    const PlanningOptions& options) {
  std::vector<drc::iris_region_t> out;
  for (const Eigen::Isometry3d* X_WF : {&stance.left_W, &stance.right_W})
    add_sole_region(*X_WF, full_sole_box(options), heading_rad, options, &out);
  return out;
}

std::vector<drc::iris_region_t> SoleAnchors::regions(const Stance& stance, double heading_rad,
                                                     const PlanningOptions& options) {
  std::vector<drc::iris_region_t> out;
  for (const bool right : {false, true}) {
    const Eigen::Isometry3d& X_WF = right ? stance.right_W : stance.left_W;
    std::optional<Eigen::Isometry3d>& anchor_W = right ? right_W_ : left_W_;
    std::optional<SoleBox> box;
    if (anchor_W) box = clip_to_anchor(X_WF, *anchor_W, options);
    if (!box) {  // a new foothold (or the first stance): it anchors here
      anchor_W = X_WF;
      box = full_sole_box(options);
    }
    add_sole_region(X_WF, *box, heading_rad, options, &out);
  }
  return out;
}

std::vector<const FootholdMemory::Held*> FootholdMemory::matching(const Stance& stance) const {
  std::vector<const Held*> out;
  for (const bool right : {false, true}) {
    const Eigen::Vector3d foot = (right ? stance.right_W : stance.left_W).translation();
    // The latest placement wins: held_ is in commit order.
    for (auto it = held_.rbegin(); it != held_.rend(); ++it) {
      if (it->right == right && (it->p_W - foot).norm() <= kInPlace_m) {
        out.push_back(&*it);
        break;
      }
    }
  }
  return out;
}

void FootholdMemory::on_commit(const drc::footstep_plan_t& plan, const Stance& stance) {
  std::vector<Held> next;
  for (const Held* h : matching(stance)) next.push_back(*h);
  const size_t n = std::min(plan.footsteps.size(), plan.iris_region_assignments.size());
  for (size_t i = 0; i < n; ++i) {
    const int k = plan.iris_region_assignments[i];
    if (k < 0 || k >= static_cast<int>(plan.iris_regions.size())) continue;
    const drc::footstep_t& f = plan.footsteps[i];
    const Eigen::Vector3d p_W(f.pos.translation.x, f.pos.translation.y, f.pos.translation.z);
    if (((f.is_right_foot ? stance.right_W : stance.left_W).translation() - p_W).norm() <= kInPlace_m) continue;
    next.push_back({f.is_right_foot != 0, p_W, plan.iris_regions[k]});
  }
  held_ = std::move(next);
}

std::vector<drc::iris_region_t> FootholdMemory::under(const Stance& stance) const {
  std::vector<drc::iris_region_t> out;
  for (const Held* h : matching(stance)) out.push_back(h->region);
  return out;
}

bool goes_nowhere(const drc::footstep_plan_t& plan, const Stance& stance, const Eigen::Vector2d& goal_xy,
                 double progress_m, double goal_tolerance_m) {
  constexpr double kTurn_rad = 0.2;
  Stance after = stance;
  for (const drc::footstep_t& step : plan.footsteps) (step.is_right_foot ? after.right_W : after.left_W) = to_isometry(step.pos);
  const Eigen::Isometry3d X_W0 = stance.frame_W(), X_W1 = after.frame_W();
  const double before_m = (X_W0.translation().head<2>() - goal_xy).norm();
  const double after_m = (X_W1.translation().head<2>() - goal_xy).norm();
  const double turn_rad = std::abs(wrap_angle(yaw_of(X_W1.linear()) - yaw_of(X_W0.linear())));
  return before_m - after_m < progress_m && turn_rad <= kTurn_rad && after_m > goal_tolerance_m;
}

Eigen::Isometry3d carrot_goal(const Eigen::Isometry3d& stance_W, const Eigen::Vector2d& goal_xy,
                              double distance_m) {
  const Eigen::Vector2d here = stance_W.translation().head<2>();
  Eigen::Vector2d to_goal = goal_xy - here;
  const double remaining = to_goal.norm();
  const double yaw = remaining > 1e-6 ? std::atan2(to_goal.y(), to_goal.x()) : yaw_of(stance_W.linear());
  const Eigen::Vector2d target = remaining <= distance_m ? goal_xy : Eigen::Vector2d(here + to_goal / remaining * distance_m);
  return make_isometry(target.x(), target.y(), stance_W.translation().z(), 0, 0, yaw);
}

Eigen::Isometry3d snap_carrot(const Eigen::Isometry3d& carrot_W, const foothold::planar_region_list_t& regions,
                              const PlanningOptions& options, double search_m) {
  const double yaw = yaw_of(carrot_W.linear());
  const Eigen::Vector2d ahead(std::cos(yaw), std::sin(yaw));
  const double half_length = 0.5 * options.foot_length_m + options.edge_margin_m;
  const double half_width = 0.5 * options.foot_width_m + options.edge_margin_m;
  // z of the first walkable piece holding the grown sole centred at p, along the heading.
  auto height_at = [&](const Eigen::Vector2d& p) -> std::optional<double> {
    for (const auto& region : regions.regions) {
      if (!walkable(region, options)) continue;
      const Eigen::Vector3d n(region.normal[0], region.normal[1], region.normal[2]);
      auto holds = [&](const std::vector<std::vector<float>>& poly) {
        const std::size_t k = poly.size();
        if (k < 3) return false;
        for (std::size_t i = 0; i < k; ++i) {
          const Eigen::Vector2d a(poly[i][0], poly[i][1]), b(poly[(i + 1) % k][0], poly[(i + 1) % k][1]);
          const Eigen::Vector2d edge = b - a;
          if (edge.norm() < 1e-9) continue;
          // Counter-clockwise from above: inside is left of every edge, by at least the
          // rectangle's reach towards it.
          const Eigen::Vector2d inward = Eigen::Vector2d(-edge.y(), edge.x()) / edge.norm();
          if (inward.dot(p - a) < foot_support(inward, yaw, half_length, half_width)) return false;
        }
        return true;
      };
      bool inside = false;
      if (region.n_convex_pieces > 0) {
        for (const auto& piece : region.convex_pieces) inside = inside || holds(piece.vertices);
      } else {
        inside = holds(region.hull);
      }
      if (inside) return -(n.x() * p.x() + n.y() * p.y() + region.offset) / n.z();
    }
    return std::nullopt;
  };
  const Eigen::Vector2d here = carrot_W.translation().head<2>();
  if (height_at(here)) return carrot_W;
  constexpr double kStep_m = 0.02;
  for (double d = kStep_m; d <= search_m + 1e-9; d += kStep_m) {
    for (const double signed_d : {d, -d}) {
      const Eigen::Vector2d p = here + signed_d * ahead;
      if (const auto z = height_at(p)) return make_isometry(p.x(), p.y(), *z, 0, 0, yaw);
    }
  }
  return carrot_W;
}

namespace {

drc::footstep_t make_foot(const Eigen::Isometry3d& X_WF, bool right, int id, const PlanningOptions& options) {
  drc::footstep_t step{};
  step.pos = to_position_3d(X_WF);
  step.id = id;
  step.is_right_foot = right;
  step.is_in_contact = true;
  step.num_terrain_pts = 0;
  step.params.step_height = static_cast<float>(options.step_height_m);
  return step;
}

}  // namespace

drc::footstep_plan_request_t make_plan_request(const Stance& start, int lead_right,
                                               const Eigen::Isometry3d& goal_W,
                                               std::vector<drc::iris_region_t> iris_regions,
                                               const PlanningOptions& options, int64_t utime) {
  drc::footstep_plan_request_t request{};
  request.utime = utime;
  const Eigen::Isometry3d stance = start.frame_W();
  request.initial_state.utime = utime;
  request.initial_state.pose = to_position_3d(stance);
  request.initial_state.num_joints = 0;
  request.goal_pos = to_position_3d(goal_W);
  request.num_goal_steps = 0;
  request.num_existing_steps = 2;
  request.existing_steps = {make_foot(start.left_W, false, 0, options), make_foot(start.right_W, true, 1, options)};
  request.num_iris_regions = static_cast<int32_t>(iris_regions.size());
  request.iris_regions = std::move(iris_regions);
  auto& p = request.params;
  p.utime = utime;
  p.max_num_steps = options.max_num_steps;
  p.min_num_steps = options.min_num_steps;
  p.min_step_width = static_cast<float>(options.min_step_width_m);
  p.nom_step_width = static_cast<float>(options.nom_step_width_m);
  p.max_step_width = static_cast<float>(options.max_step_width_m);
  p.nom_forward_step = static_cast<float>(options.nom_forward_step_m);
  p.max_forward_step = static_cast<float>(options.max_forward_step_m);
  p.nom_upward_step = static_cast<float>(options.nom_upward_step_m);
  p.nom_downward_step = static_cast<float>(options.nom_downward_step_m);
  p.leading_foot = lead_right < 0 ? drc::footstep_plan_params_t::LEAD_AUTO
                                  : (lead_right ? drc::footstep_plan_params_t::LEAD_RIGHT
                                                : drc::footstep_plan_params_t::LEAD_LEFT);
  request.default_step_params.step_height = static_cast<float>(options.step_height_m);
  return request;
}

std::string check_plan(const drc::footstep_plan_t& plan, const Stance& start, int first_right,
                       const PlanningOptions& options) {
  if (plan.num_steps <= 0 || plan.footsteps.empty()) return "the plan has no steps";
  if (static_cast<int>(plan.footsteps.size()) != plan.num_steps) return "num_steps disagrees with the steps sent";
  Eigen::Isometry3d last[2] = {start.left_W, start.right_W};
  int previous_right = -1;
  for (std::size_t i = 0; i < plan.footsteps.size(); ++i) {
    const auto& step = plan.footsteps[i];
    const Eigen::Isometry3d X = to_isometry(step.pos);
    const double values[7] = {step.pos.translation.x, step.pos.translation.y, step.pos.translation.z,
                              step.pos.rotation.w, step.pos.rotation.x, step.pos.rotation.y, step.pos.rotation.z};
    for (double v : values) {
      if (!std::isfinite(v)) return "step " + std::to_string(i) + " is not finite";
    }
    const int right = step.is_right_foot ? 1 : 0;
    if (i == 0 && first_right >= 0 && right != first_right) {
      return std::string("the first step is for the ") + (right ? "right" : "left") +
             " foot, but that foot is in swing";
    }
    if (previous_right >= 0 && right == previous_right) return "steps " + std::to_string(i - 1) + " and " + std::to_string(i) + " are for the same foot";
    const Eigen::Isometry3d& other = last[1 - right];
    const Eigen::Vector3d delta = X.translation() - other.translation();
    if (delta.head<2>().norm() > options.max_step_distance_m) {
      return "step " + std::to_string(i) + " is " + std::to_string(delta.head<2>().norm()) + " m from the other foot";
    }
    if (std::abs(delta.z()) > options.max_step_dz_m) {
      return "step " + std::to_string(i) + " changes height by " + std::to_string(delta.z()) + " m";
    }
    last[right] = X;
    previous_right = right;
  }
  return "";
}

}  // namespace foothold::task_executor
