// Region margins for segmented terrain (the live service's configuration): terrain standing
// on a region is cut out with obstacle_margin_m, then only the region's own boundary moves in
// by edge_margin_m, and less on a piece barely longer than a foot, so a 30 cm stair tread
// beside the next riser stays walkable.
#include <gtest/gtest.h>

#include "foothold/footstep_planner/planner.hpp"

namespace foothold::footstep_planner {
namespace {

RegionInput box_top(int id, double x0, double x1, double y0, double y1, double z) {
  RegionInput r;
  r.id = id;
  r.plane_W = Eigen::Vector4d(0, 0, 1, -z);
  r.polygon_W = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  return r;
}

struct Extent {
  double x_lo = 1e9, x_hi = -1e9, y_lo = 1e9, y_hi = -1e9;
};
Extent extent_of(const Region& r) {
  Extent e;
  for (const auto& v : r.polygon_xy) {
    e.x_lo = std::min(e.x_lo, v.x());
    e.x_hi = std::max(e.x_hi, v.x());
    e.y_lo = std::min(e.y_lo, v.y());
    e.y_hi = std::max(e.y_hi, v.y());
  }
  return e;
}

TEST(RegionMargins, ATreadBesideTheNextRiserKeepsRoomForTheFoot) {
  PlannerParams params;
  params.obstacle_margin_m = 0.02;
  params.edge_margin_m = 0.04;
  const std::vector<RegionInput> input = {box_top(0, -1.0, 3.0, -1.0, 1.0, 0.0),    // ground
                                          box_top(1, 1.0, 1.3, -0.6, 0.6, 0.15),    // tread 1
                                          box_top(2, 1.3, 1.6, -0.6, 0.6, 0.32)};   // tread 2
  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(input, params, &notes);
  bool tread_seen = false;
  for (const Region& r : regions) {
    const Extent e = extent_of(r);
    if (r.id == 1) {
      tread_seen = true;
      // Cut at 1.28 by tread 2 (no edge margin on the cut); the outline's front edge moves
      // in by what the 28 cm leave: 14 - 12.5 - 0.5 = 1 cm; along the 1.2 m tread, 4 cm.
      EXPECT_NEAR(e.x_hi, 1.28, 1e-9);
      EXPECT_NEAR(e.x_lo, 1.01, 1e-9);
      EXPECT_NEAR(e.y_lo, -0.56, 1e-9);
      EXPECT_NEAR(e.y_hi, 0.56, 1e-9);
    }
    if (r.id == 0) {
      // No ground piece reaches under the treads; the outer boundary moved in by 4 cm.
      EXPECT_GE(e.x_lo, -0.96 - 1e-9);
      EXPECT_LE(e.y_hi, 0.96 + 1e-9);
      if (e.y_lo < 0.55 && e.y_hi > -0.55 && e.x_lo < 0.9) {
        EXPECT_LE(e.x_hi, 0.98 + 1e-9);
      }
    }
  }
  EXPECT_TRUE(tread_seen) << (notes.empty() ? "" : notes.front());

  // A plan from the ground onto tread 1 exists and is valid.
  Problem problem;
  problem.regions = input;
  problem.start_left.p_W = {0.84, 0.13, 0.0};
  problem.start_right.p_W = {0.84, -0.13, 0.0};
  problem.goal.p_W = {1.15, 0.0, 0.15};
  params.max_steps = 3;
  params.timeout_s = 5.0;
  const Plan plan = plan_footsteps(problem, params);
  ASSERT_FALSE(plan.steps.empty()) << plan.message;
  EXPECT_EQ(validate_plan(problem, params, plan.steps), "");
  EXPECT_EQ(plan.steps.back().region_id, 1) << plan.message;
}

TEST(RegionMargins, WithoutAnEdgeMarginPolygonsAreExact) {
  PlannerParams params;  // one-shot defaults: edge_margin_m = 0
  std::vector<std::string> notes;
  const auto regions = preprocess_regions({box_top(7, 0.0, 0.5, 0.0, 0.4, 0.1)}, params, &notes);
  ASSERT_EQ(regions.size(), 1u);
  const Extent e = extent_of(regions[0]);
  EXPECT_NEAR(e.x_lo, 0.0, 1e-12);
  EXPECT_NEAR(e.x_hi, 0.5, 1e-12);
}

}  // namespace
}  // namespace foothold::footstep_planner
