// The terrain under each swing and the apex that clears it, on the DRC course's hard case:
// from the flat top (z 0.35) down a 15° ramp whose near edge stands at z 0.50.
#include "foothold/footstep_planner/lcm_convert.hpp"
#include "foothold/footstep_planner/swing_profile.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace foothold::footstep_planner;

namespace {

// A rectangle x0..x1 × y0..y1 on the plane z = z_at_x0 - tan(pitch) (x - x0).
RegionInput slab(int id, double x0, double x1, double y0, double y1, double z_at_x0, double pitch_rad = 0.0) {
  RegionInput r;
  r.id = id;
  const double slope = std::tan(pitch_rad);
  const Eigen::Vector3d n = Eigen::Vector3d(slope, 0.0, 1.0).normalized();
  auto z = [&](double x) { return z_at_x0 - slope * (x - x0); };
  r.polygon_W = {{x0, y0, z(x0)}, {x1, y0, z(x1)}, {x1, y1, z(x1)}, {x0, y1, z(x0)}};
  r.plane_W << n, -n.dot(r.polygon_W.front());
  return r;
}

PlannedStep step_at(Foot foot, double x, double y, double z, double pitch_rad = 0.0) {
  PlannedStep s;
  s.foot = foot;
  s.p_W = {x, y, z};
  s.rpy_rad = {0.0, pitch_rad, 0.0};
  return s;
}

Problem flat_top_and_ramp_down() {
  Problem problem;
  problem.regions = {slab(0, 3.99, 5.20, -1.2, 1.2, 0.35), slab(1, 5.23, 6.36, -1.2, 1.2, 0.50, 15.0 * M_PI / 180.0)};
  problem.start_left = {{5.01, 0.51, 0.35}, 0.0};
  problem.start_right = {{5.40, 0.30, 0.46}, 0.0};  // already on the ramp
  return problem;
}

}  // namespace

TEST(SwingProfile, ApexClearsTheRampEdgeAboveBothFootholds) {
  const Problem problem = flat_top_and_ramp_down();
  const double z_to = 0.50 - std::tan(15.0 * M_PI / 180.0) * (5.66 - 5.23);
  const std::vector<SwingProfile> profiles = swing_profiles(problem, {step_at(Foot::kLeft, 5.66, 0.53, z_to)});
  ASSERT_EQ(profiles.size(), 1u);
  const SwingProfile& p = profiles.front();
  ASSERT_GE(p.path_dist_m.size(), 30u);  // 0.65 m at 2 cm
  ASSERT_EQ(p.path_dist_m.size(), p.height_m.size());
  EXPECT_FLOAT_EQ(p.path_dist_m.front(), 0.0f);
  EXPECT_NEAR(p.path_dist_m.back(), std::hypot(0.65, 0.02), 1e-5);
  for (size_t i = 1; i < p.path_dist_m.size(); ++i) EXPECT_GT(p.path_dist_m[i], p.path_dist_m[i - 1]);
  // The ramp's edge (0.50) is the highest terrain; the profile starts on the flat top.
  EXPECT_NEAR(*std::max_element(p.height_m.begin(), p.height_m.end()), 0.50, 1e-6);
  EXPECT_NEAR(p.height_m.front(), 0.35, 1e-6);
  // Apex above the higher foothold (the landing, ~0.385) so the sole clears 0.50 by 5 cm.
  EXPECT_NEAR(p.apex_height_m, 0.50 + 0.05 - z_to, 1e-6);
  EXPECT_GT(p.apex_height_m, 0.10);  // the controller's default would hit the edge
}

TEST(SwingProfile, FlatGroundNeedsNoExtraApexAndEachFootStartsFromItsLastPlacement) {
  Problem problem;
  problem.regions = {slab(0, -1, 3, -1, 1, 0.0)};
  problem.start_left = {{0, 0.13, 0}, 0.0};
  problem.start_right = {{0, -0.13, 0}, 0.0};
  const std::vector<PlannedStep> steps = {step_at(Foot::kLeft, 0.25, 0.13, 0), step_at(Foot::kRight, 0.5, -0.13, 0),
                                          step_at(Foot::kLeft, 0.75, 0.13, 0)};
  const std::vector<SwingProfile> profiles = swing_profiles(problem, steps);
  ASSERT_EQ(profiles.size(), 3u);
  EXPECT_NEAR(profiles[0].path_dist_m.back(), 0.25, 1e-6);
  EXPECT_NEAR(profiles[1].path_dist_m.back(), 0.50, 1e-6);  // right foot from its start
  EXPECT_NEAR(profiles[2].path_dist_m.back(), 0.50, 1e-6);  // left foot from step 0
  // The apex clears the ground by the clearance alone, below any controller default.
  for (const SwingProfile& p : profiles) EXPECT_NEAR(p.apex_height_m, 0.05, 1e-9);
}

TEST(SwingProfile, GapsHaveNoSamplesAndBlocksBesideThePathCount) {
  Problem problem;
  // Two slabs 0.4 m apart, and a 0.3 m block whose edge is 1 cm from the grown sole's side.
  problem.regions = {slab(0, -1, 0.2, -1, 1, 0.0), slab(1, 0.6, 2, -1, 1, 0.0),
                     slab(2, 0.0, 1.0, 0.13 + 0.075 + 0.03 + 0.01, 1, 0.3)};
  problem.start_left = {{0, 0.13, 0}, 0.0};
  problem.start_right = {{0.0, -0.13, 0}, 0.0};
  SwingOptions beside;
  const std::vector<SwingProfile> clear = swing_profiles(problem, {step_at(Foot::kLeft, 0.8, 0.13, 0)}, beside);
  ASSERT_EQ(clear.size(), 1u);
  for (size_t i = 0; i < clear[0].path_dist_m.size(); ++i) {
    const double x = clear[0].path_dist_m[i];
    EXPECT_FALSE(x - 0.155 > 0.2 && x + 0.155 < 0.6) << "a sample over the gap at " << x;
    EXPECT_NEAR(clear[0].height_m[i], 0.0, 1e-9);
  }
  EXPECT_LT(clear[0].path_dist_m.size(), 41u);
  // Grow the sole 2 cm more and the block's edge is under it: the apex must clear 0.3.
  SwingOptions wider = beside;
  wider.sole_margin_m += 0.02;
  const std::vector<SwingProfile> over = swing_profiles(problem, {step_at(Foot::kLeft, 0.8, 0.13, 0)}, wider);
  EXPECT_NEAR(over[0].apex_height_m, 0.35, 1e-9);
}

TEST(SwingProfile, ThePlanMessageCarriesTheProfileAndRaisesOnlyTooLowStepHeights) {
  Problem problem = flat_top_and_ramp_down();
  Plan plan;
  plan.status = PlanStatus::kOptimal;
  plan.steps = {step_at(Foot::kLeft, 5.66, 0.53, 0.385), step_at(Foot::kRight, 5.70, 0.27, 0.375)};
  drc::footstep_plan_request_t req{};
  req.default_step_params.step_height = 0.10f;
  const drc::footstep_plan_t msg = plan_to_message(req, problem, plan);
  ASSERT_EQ(msg.num_steps, 2);
  const drc::footstep_t& over_edge = msg.footsteps[0];
  EXPECT_EQ(over_edge.num_terrain_pts, static_cast<int>(over_edge.terrain_path_dist.size()));
  EXPECT_EQ(over_edge.terrain_height.size(), over_edge.terrain_path_dist.size());
  EXPECT_GT(over_edge.num_terrain_pts, 30);
  EXPECT_NEAR(over_edge.params.step_height, 0.50 + 0.05 - 0.385, 1e-5);
  // The right foot moves down the ramp from 5.40: its own ramp is the highest terrain,
  // and the request's 10 cm stays.
  EXPECT_FLOAT_EQ(msg.footsteps[1].params.step_height, 0.10f);
}
