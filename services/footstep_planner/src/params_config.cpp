#include "foothold/footstep_planner/params_config.hpp"

#include <cmath>

namespace foothold::footstep_planner {

PlannerParams params_from_config(const Config& c) {
  PlannerParams p;
  auto length = [&](const char* key, double* value) {
    *value = c.get<double>(key, *value);
    if (!(*value > 0) || !std::isfinite(*value) || *value > 10) c.fail(key, "expected a length in (0, 10] m");
  };
  length("foot_length_m", &p.foot_length_m);
  length("foot_width_m", &p.foot_width_m);
  length("nominal_forward_m", &p.nominal_forward_m);
  length("max_forward_m", &p.max_forward_m);
  length("max_backward_m", &p.max_backward_m);
  length("min_width_m", &p.min_width_m);
  length("nominal_width_m", &p.nominal_width_m);
  length("max_width_m", &p.max_width_m);
  length("yaw_outward_rad", &p.yaw_outward_rad);
  length("yaw_inward_rad", &p.yaw_inward_rad);
  length("max_step_up_m", &p.max_step_up_m);
  length("max_step_down_m", &p.max_step_down_m);
  length("max_slope_rad", &p.max_slope_rad);
  length("yaw_sector_rad", &p.yaw_sector_rad);
  length("timeout_s", &p.timeout_s);
  length("relative_gap", &p.relative_gap);
  length("goal_tolerance_m", &p.goal_tolerance_m);
  length("obstacle_margin_m", &p.obstacle_margin_m);
  length("max_leaning_face_m", &p.max_leaning_face_m);
  p.obstacle_margin_wide_m = c.get<double>("obstacle_margin_wide_m", p.obstacle_margin_wide_m);
  if (!(p.obstacle_margin_wide_m >= 0.0) || p.obstacle_margin_wide_m > 0.5)
    c.fail("obstacle_margin_wide_m", "expected a length in [0, 0.5] m");
  p.edge_margin_m = c.get<double>("edge_margin_m", p.edge_margin_m);
  if (!(p.edge_margin_m >= 0.0) || p.edge_margin_m > 0.5) c.fail("edge_margin_m", "expected a length in [0, 0.5] m");
  p.step_cost = c.get<double>("step_cost", p.step_cost);
  p.max_steps = c.get<int>("max_steps", p.max_steps);
  p.min_steps = c.get<int>("min_steps", p.min_steps);
  p.rounded_reach = c.get<bool>("rounded_reach", p.rounded_reach);
  p.approach_unreachable_goal = c.get<bool>("approach_unreachable_goal", p.approach_unreachable_goal);
  p.horizon_steps = c.get<int>("horizon_steps", p.horizon_steps);
  p.window_steps = c.get<int>("window_steps", p.window_steps);
  p.threads = c.get<int>("threads", p.threads);
  if (p.threads < 1 || p.threads > 16) c.fail("threads", "expected 1..16");
  if (p.horizon_steps < 1 || p.horizon_steps > 40) c.fail("horizon_steps", "expected 1..40");
  if (p.window_steps < 3 || p.window_steps > 20) c.fail("window_steps", "expected 3..20");
  if (p.min_width_m >= p.max_width_m) c.fail("max_width_m", "must exceed min_width_m");
  if (p.max_steps < 1 || p.min_steps < 1 || p.min_steps > p.max_steps) c.fail("max_steps", "need 1 <= min_steps <= max_steps");
  if (p.yaw_sector_rad > 1.0) c.fail("yaw_sector_rad", "sectors wider than 1 rad make the chord error large");
  auto weights = [&](const char* key, double* w) {
    if (!c.has(key)) return;
    const std::vector<double> v = c.get_vector(key, 6);
    for (int i = 0; i < 6; ++i) {
      if (!(v[i] >= 0) || !std::isfinite(v[i])) c.fail(key, "weights must be finite and >= 0");
      w[i] = v[i];
    }
  };
  weights("relative_weights", p.relative_weights);
  weights("final_relative_weights", p.final_relative_weights);
  weights("goal_weights", p.goal_weights);
  return p;
}

SwingOptions swing_options_from_config(const Config& c, const PlannerParams& params) {
  SwingOptions o;
  o.foot_length_m = params.foot_length_m;
  o.foot_width_m = params.foot_width_m;
  auto margin = [&](const char* key, double* value) {
    *value = c.get<double>(key, *value);
    if (!(*value >= 0.0) || *value > 0.3) c.fail(key, "expected a length in [0, 0.3] m");
  };
  margin("swing.clearance_m", &o.clearance_m);
  margin("swing.sole_margin_m", &o.sole_margin_m);
  return o;
}

RequestBudget request_budget_from_config(const Config& c) {
  RequestBudget b;
  b.budget_s = c.get<double>("request.budget_s", b.budget_s);
  b.min_timeout_s = c.get<double>("request.min_timeout_s", b.min_timeout_s);
  if (!(b.budget_s >= 0.0) || b.budget_s > 60.0) c.fail("request.budget_s", "expected seconds in [0, 60]");
  if (!(b.min_timeout_s > 0.0) || b.min_timeout_s > 60.0) c.fail("request.min_timeout_s", "expected seconds in (0, 60]");
  return b;
}

}  // namespace foothold::footstep_planner
