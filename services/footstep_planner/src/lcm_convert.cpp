#include "foothold/footstep_planner/lcm_convert.hpp"

#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"

#include "internal.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace foothold::footstep_planner {
namespace {

constexpr int kMaxRegions = 10000;
constexpr int kMaxRows = 1000;

void check_pose(const bot_core::position_3d_t& p, const std::string& field) {
  const double t[3] = {p.translation.x, p.translation.y, p.translation.z};
  require_finite(t, 3, (field + ".translation").c_str());
  const double q[4] = {p.rotation.w, p.rotation.x, p.rotation.y, p.rotation.z};
  require_unit_quaternion(q, (field + ".rotation").c_str());
  for (double v : t) require(std::abs(v) < 1e5, field + ".translation: absurdly large");
}

FootPose foot_from(const drc::footstep_t& step) {
  const Eigen::Isometry3d X = to_isometry(step.pos);
  return {X.translation(), yaw_of(X.rotation())};
}

// The polygon {p : A p <= b} (2 columns) clipped out of a 200 m box, counter-clockwise.
std::vector<Eigen::Vector2d> polygon_from_halfplanes(const std::vector<Eigen::Vector3d>& rows) {
  std::vector<Eigen::Vector2d> poly = {{-100, -100}, {100, -100}, {100, 100}, {-100, 100}}, out;
  for (const auto& r : rows) {
    clip_halfplane(poly, r.head<2>(), r.z(), &out);
    poly.swap(out);
    if (poly.size() < 3) return {};
  }
  return poly;
}

}  // namespace

Problem problem_from_request(const drc::footstep_plan_request_t& req, const PlannerParams& defaults,
                             PlannerParams* params) {
  Problem problem;
  *params = defaults;
  const drc::footstep_plan_params_t& pp = req.params;
  require(req.num_existing_steps == static_cast<int>(req.existing_steps.size()), "num_existing_steps: does not match existing_steps");
  require(req.num_iris_regions == static_cast<int>(req.iris_regions.size()), "num_iris_regions: does not match iris_regions");
  require_count(req.num_iris_regions, kMaxRegions, "num_iris_regions");
  if (pp.max_num_steps > 0) params->max_steps = std::min(pp.max_num_steps, 100);
  if (pp.min_num_steps > 0) params->min_steps = std::min(pp.min_num_steps, params->max_steps);
  auto length = [](float v, double* out, const char* field) {
    if (v == 0.0f) return;
    require_in_range(v, 1e-3, 5.0, field);
    *out = v;
  };
  length(pp.min_step_width, &params->min_width_m, "params.min_step_width");
  length(pp.nom_step_width, &params->nominal_width_m, "params.nom_step_width");
  length(pp.max_step_width, &params->max_width_m, "params.max_step_width");
  length(pp.nom_forward_step, &params->nominal_forward_m, "params.nom_forward_step");
  length(pp.max_forward_step, &params->max_forward_m, "params.max_forward_step");
  length(pp.nom_upward_step, &params->max_step_up_m, "params.nom_upward_step");
  length(pp.nom_downward_step, &params->max_step_down_m, "params.nom_downward_step");
  require(params->min_width_m < params->max_width_m, "params: min_step_width must be below max_step_width");

  bool have_left = false, have_right = false;
  for (size_t i = 0; i < req.existing_steps.size(); ++i) {
    const drc::footstep_t& s = req.existing_steps[i];
    check_pose(s.pos, "existing_steps[" + std::to_string(i) + "].pos");
    (s.is_right_foot ? problem.start_right : problem.start_left) = foot_from(s);
    (s.is_right_foot ? have_right : have_left) = true;
  }
  require(have_left && have_right, "existing_steps: needs the stance (a left and a right foot)");
  if (req.params.leading_foot == drc::footstep_plan_params_t::LEAD_LEFT) problem.first_foot = Foot::kLeft;
  if (req.params.leading_foot == drc::footstep_plan_params_t::LEAD_RIGHT) problem.first_foot = Foot::kRight;

  check_pose(req.goal_pos, "goal_pos");
  const Eigen::Isometry3d goal = to_isometry(req.goal_pos);
  problem.goal.p_W = goal.translation();
  problem.goal.yaw_rad = yaw_of(goal.rotation());

  for (int i = 0; i < req.num_iris_regions; ++i) {
    const std::string field = "iris_regions[" + std::to_string(i) + "]";
    const drc::iris_region_t& r = req.iris_regions[i];
    const drc::lin_con_t& c = r.lin_con;
    require(c.n == 3, field + ".lin_con.n: expected 3 (x, y, yaw)");
    require_count(c.m, kMaxRows, (field + ".lin_con.m").c_str());
    require(c.m_times_n == c.m * c.n && static_cast<int>(c.A.size()) == c.m_times_n && static_cast<int>(c.b.size()) == c.m,
            field + ".lin_con: sizes do not match");
    require_finite(c.A.data(), c.A.size(), (field + ".lin_con.A").c_str());
    require_finite(c.b.data(), c.b.size(), (field + ".lin_con.b").c_str());
    check_pose(r.seed_pose, field + ".seed_pose");
    std::vector<Eigen::Vector3d> rows;
    for (int k = 0; k < c.m; ++k) {
      const double ax = c.A[k], ay = c.A[c.m + k], ayaw = c.A[2 * c.m + k];
      if (std::abs(ayaw) > 1e-9 || std::hypot(ax, ay) < 1e-12) continue;
      rows.emplace_back(ax, ay, c.b[k]);
    }
    const Eigen::Isometry3d seed = to_isometry(r.seed_pose);
    const Eigen::Vector3d n = seed.rotation().col(2);
    RegionInput in;
    in.id = i;
    in.plane_W << n, -n.dot(seed.translation());
    if (std::abs(n.z()) > 1e-6) {
      for (const auto& p : polygon_from_halfplanes(rows))
        in.polygon_W.emplace_back(p.x(), p.y(), -(n.x() * p.x() + n.y() * p.y() + in.plane_W[3]) / n.z());
    }
    problem.regions.push_back(std::move(in));  // an empty or unbounded-free polygon is dropped with a note
  }
  mark_start_soles(&problem, *params);
  return problem;
}

drc::footstep_plan_t plan_to_message(const drc::footstep_plan_request_t& req, const Problem& problem, const Plan& plan,
                                     const SwingOptions& swing) {
  drc::footstep_plan_t msg{};
  msg.utime = req.utime;
  msg.params = req.params;
  msg.num_iris_regions = req.num_iris_regions;
  msg.iris_regions = req.iris_regions;
  double miss = 0.0;
  if (plan.status == PlanStatus::kInfeasible || plan.status == PlanStatus::kTimeout) {
    Eigen::Vector3d l = problem.start_left.p_W, r = problem.start_right.p_W;
    for (const auto& s : plan.steps) (s.foot == Foot::kLeft ? l : r) = s.p_W;
    miss = std::max(1e-3, (0.5 * (l + r) - problem.goal.p_W).head<2>().norm());
  }
  const std::vector<SwingProfile> profiles = swing_profiles(problem, plan.steps, swing);
  int id = 0;
  for (size_t k = 0; k < plan.steps.size(); ++k) {
    const PlannedStep& s = plan.steps[k];
    const SwingProfile& profile = profiles[k];
    drc::footstep_t f{};
    f.utime = req.utime;
    f.pos = to_position_3d(make_isometry(s.p_W.x(), s.p_W.y(), s.p_W.z(), s.rpy_rad.x(), s.rpy_rad.y(), s.rpy_rad.z()));
    f.id = id++;
    f.is_right_foot = s.foot == Foot::kRight;
    f.is_in_contact = false;  // a step to take; in-contact footsteps are the starting stance
    f.num_terrain_pts = static_cast<int32_t>(profile.path_dist_m.size());
    f.terrain_path_dist = profile.path_dist_m;
    f.terrain_height = profile.height_m;
    f.infeasibility = miss;
    f.params = req.default_step_params;
    f.params.step_height = std::max(f.params.step_height, static_cast<float>(profile.apex_height_m));
    msg.footsteps.push_back(f);
    msg.iris_region_assignments.push_back(s.region_id);
  }
  msg.num_steps = static_cast<int32_t>(msg.footsteps.size());
  return msg;
}

}  // namespace foothold::footstep_planner
