// Region margins for segmented terrain (the live service's configuration): terrain standing
// on a region is cut out with obstacle_margin_m, then only the region's own boundary moves in
// by edge_margin_m, and less on a piece barely longer than a foot, so a 30 cm stair tread
// beside the next riser stays walkable.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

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

TEST(RegionMargins, TheObstacleMarginGrowsWhereThePieceHasRoom) {
  // The walking config: 2 cm, up to 5 cm where the piece has room beyond a foot length,
  // the far edge's 3 cm and half a centimetre of placement (28.5 cm in all). Three tops of
  // one height, each with a taller stack standing behind it (fused-stereo-like: the stacks'
  // segmented fronts at x = 1.0 + depth).
  PlannerParams params;
  params.obstacle_margin_m = 0.02;
  params.obstacle_margin_wide_m = 0.05;
  params.edge_margin_m = 0.03;
  std::vector<RegionInput> input;
  const double depths[] = {0.30, 0.32, 0.42};  // top to stack front
  for (int k = 0; k < 3; ++k) {
    const double y0 = -1.5 + 1.0 * k;
    input.push_back(box_top(10 + k, 1.0, 1.0 + depths[k], y0, y0 + 0.8, 0.28));
    input.push_back(box_top(20 + k, 1.0 + depths[k], 1.8, y0, y0 + 0.8, 0.42));
  }
  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(input, params, &notes);
  // A tread 30 cm to the riser leaves 28 cm past the 2 cm cut: nothing to give. At 32 cm,
  // 1.5 cm more; at 42 cm the full 3 cm more.
  const double expected_x_hi[] = {1.28, 1.32 - 0.02 - 0.015, 1.42 - 0.05};
  // The front edge's margin still gives way after that: half of what the cut piece leaves
  // beyond a foot and 1 cm of placement, at most 3 cm.
  const double expected_x_lo[] = {1.01, 1.0125, 1.03};
  int seen = 0;
  for (const Region& r : regions) {
    if (r.id < 10 || r.id > 12) continue;
    ++seen;
    EXPECT_NEAR(extent_of(r).x_hi, expected_x_hi[r.id - 10], 1e-9) << "top " << r.id;
    EXPECT_NEAR(extent_of(r).x_lo, expected_x_lo[r.id - 10], 1e-9) << "top " << r.id;
  }
  EXPECT_EQ(seen, 3);
  // The stacks' own far and side edges are outline edges: they keep the edge margin only.
  for (const Region& r : regions) {
    if (r.id >= 20) {
      EXPECT_NEAR(extent_of(r).x_hi, 1.77, 1e-9);
    }
  }

  // Off (the one-shot default), the 2 cm stand everywhere.
  params.obstacle_margin_wide_m = 0.0;
  for (const Region& r : preprocess_regions(input, params, &notes)) {
    if (r.id == 12) {
      EXPECT_NEAR(extent_of(r).x_hi, 1.40, 1e-9);
    }
  }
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

// The live service's margins (config/footstep_planner.yaml: obstacle 2 cm) with the given
// edge margin, and time enough to prove each plan.
PlannerParams live_params(double edge_margin_m) {
  PlannerParams params;
  params.obstacle_margin_m = 0.02;
  params.edge_margin_m = edge_margin_m;
  params.timeout_s = 5.0;
  return params;
}

// The rectangle x0..x1 × y0..y1 on the plane z = c + cx x + cy y.
RegionInput sloped(int id, double x0, double x1, double y0, double y1, double c, double cx, double cy) {
  RegionInput r;
  r.id = id;
  auto z = [&](double x, double y) { return c + cx * x + cy * y; };
  const Eigen::Vector3d n = Eigen::Vector3d(-cx, -cy, 1.0).normalized();
  r.polygon_W = {{x0, y0, z(x0, y0)}, {x1, y0, z(x1, y0)}, {x1, y1, z(x1, y1)}, {x0, y1, z(x0, y1)}};
  r.plane_W << n, -n.dot(r.polygon_W.front());
  return r;
}

// The plan from a stance with both feet at yaw 0 to `goal_W`, in at most max_steps; adds a
// failure when there is none or it is not valid.
Plan plan_from(Problem problem, PlannerParams params, const Eigen::Vector3d& left_W, const Eigen::Vector3d& right_W,
               const Eigen::Vector3d& goal_W, int max_steps) {
  problem.start_left = {left_W, 0.0};
  problem.start_right = {right_W, 0.0};
  problem.goal.p_W = goal_W;
  params.max_steps = max_steps;
  const Plan plan = plan_footsteps(problem, params);
  EXPECT_FALSE(plan.steps.empty()) << plan.message;
  EXPECT_EQ(validate_plan(problem, params, plan.steps), "");
  return plan;
}

TEST(RegionMargins, NoFootStandsWhereRegionsOfDifferentTiltOverlapAtACrease) {
  // The DRC peak from a live sweep: two halves rolled ±8° outward meet at a ridge on y = 0,
  // and each segmented half leaks past it (the left one to y = -0.067, the right one to
  // +0.103), claiming the other's face on its own plane. A valley (a ramp down onto a flat
  // pallet) is the same problem with the other sign.
  PlannerParams params = live_params(0.04);
  const double t = std::tan(8.0 * M_PI / 180.0);
  Problem problem;
  problem.regions = {sloped(0, 2.75, 4.0, -0.067, 1.19, 0.45, 0.0, -t), sloped(1, 2.70, 4.1, -1.2, 0.103, 0.45, 0.0, t)};
  std::vector<std::string> notes;
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, &notes);
  // Each keeps its own side of the ridge, obstacle_margin_m from it.
  for (const Region& r : regions) {
    const Extent e = extent_of(r);
    if (r.id == 0) {
      EXPECT_NEAR(e.y_lo, 0.02, 1e-9);
    }
    if (r.id == 1) {
      EXPECT_NEAR(e.y_hi, -0.02, 1e-9);
    }
  }
  // A walk along the ridge keeps both feet wholly on their own halves.
  const Plan plan = plan_from(problem, params, {3.0, 0.13, 0.45 - 0.13 * t}, {3.0, -0.13, 0.45 - 0.13 * t}, {3.7, 0.0, 0.45}, 8);
  ASSERT_FALSE(plan.steps.empty());
  for (const PlannedStep& s : plan.steps) {
    const double half_extent_y = 0.5 * (0.25 * std::abs(std::sin(s.rpy_rad.z())) + 0.15 * std::cos(s.rpy_rad.z()));
    EXPECT_TRUE(s.p_W.y() - half_extent_y >= 0.02 - 1e-6 || s.p_W.y() + half_extent_y <= -0.02 + 1e-6)
        << foot_name(s.foot) << " foot at y " << s.p_W.y() << " reaches across the ridge";
  }
  EXPECT_GE(plan.steps.back().p_W.x(), 3.5);
}

TEST(RegionMargins, ARampMeetsAFlatPalletAtTheCreaseLine) {
  // The DRC exit from a live sweep: the 15° ramp down meets the flat exit pallet (z 0.20) at
  // x = 6.38; the ramp's region reaches to 6.44, the pallet's back to 6.25. The robot at the
  // ramp's foot must still reach the pallet in one step.
  PlannerParams params = live_params(0.04);
  const double t = std::tan(15.0 * M_PI / 180.0);
  Problem problem;
  problem.regions = {sloped(0, 5.23, 6.44, -1.2, 1.2, 0.2 + t * 6.38, -t, 0.0), sloped(1, 6.25, 7.6, -1.2, 1.2, 0.2, 0.0, 0.0)};
  std::vector<std::string> notes;
  for (const Region& r : preprocess_regions(problem.regions, params, &notes)) {
    const Extent e = extent_of(r);
    if (r.id == 0) {
      EXPECT_NEAR(e.x_hi, 6.36, 1e-9);
    }
    if (r.id == 1) {
      EXPECT_NEAR(e.x_lo, 6.40, 1e-9);
    }
  }
  const double z_foot = 0.2 + t * (6.38 - 6.1);
  const Plan plan = plan_from(problem, params, {6.1, 0.13, z_foot}, {6.1, -0.13, z_foot}, {6.9, 0.0, 0.2}, 6);
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(plan.steps.back().region_id, 1);
  for (const PlannedStep& s : plan.steps)
    EXPECT_TRUE(s.p_W.x() + 0.125 <= 6.36 + 1e-6 || s.p_W.x() - 0.125 >= 6.40 - 1e-6)
        << foot_name(s.foot) << " foot at x " << s.p_W.x() << " straddles the crease";
}

TEST(RegionMargins, ATopOnlyPartlyAboveARegionBlocksItWhereItIsAbove) {
  // The DRC ramp's top from fused stereo: the 10° ramp's region runs 5 cm past its end
  // (x 2.80) under the peak's left half, a pallet rolled 8° outward whose ridge side stands
  // 13 cm above the ramp's end and whose outer side lies level with it. The pallet is
  // neither wholly above the ramp nor a crease (their heights differ by more than 5 cm
  // there), yet the ramp must end where the pallet stands on it.
  PlannerParams params = live_params(0.03);
  const double pitch = std::tan(10.0 * M_PI / 180.0), roll = std::tan(8.0 * M_PI / 180.0);
  Problem problem;
  problem.regions = {sloped(0, 1.63, 2.848, -1.19, 1.19, 0.146 - 1.6 * pitch, pitch, 0.0),
                     sloped(1, 2.805, 4.006, 0.027, 1.192, 0.514, 0.0, -roll)};
  std::vector<std::string> notes;
  for (const Region& r : preprocess_regions(problem.regions, params, &notes)) {
    if (r.id != 0) continue;
    for (const auto& v : r.polygon_xy) {
      // Where the pallet stands 2 cm or more above the ramp (y < 0.97 at the ramp's end),
      // nothing of the ramp reaches within obstacle_margin_m of it.
      if (v.y() > 0.05 && v.y() < 0.9) {
        EXPECT_LE(v.x(), 2.805 - 0.02 + 1e-9) << "ramp vertex at y " << v.y();
      }
    }
  }
  // A stance on the ramp's top steps up onto the pallet without a foot under its edge.
  const double z_foot = 0.146 + (2.5 - 1.6) * pitch;
  const Plan plan = plan_from(problem, params, {2.5, 0.40, z_foot}, {2.5, 0.14, z_foot}, {3.2, 0.45, 0.45}, 6);
  ASSERT_FALSE(plan.steps.empty());
  for (const PlannedStep& s : plan.steps) {
    if (s.region_id != 0) continue;
    const double toe_x = s.p_W.x() + 0.125 * std::cos(s.rpy_rad.z()) + 0.075 * std::abs(std::sin(s.rpy_rad.z()));
    EXPECT_LE(toe_x, 2.785 + 1e-6) << foot_name(s.foot) << " foot on the ramp reaches under the pallet";
  }
  EXPECT_EQ(plan.steps.back().region_id, 1);
}

TEST(RegionMargins, NoFootGoesUnderTheLeaningSideOfATiltedBlock) {
  // The lab course's rows 9 and 10 from fused stereo: the 0.28 m tops of row 9 and of the
  // stacks under row 10 come out as one region, with cinder blocks tilted 15° in pitch on
  // the stacks. The block at y 0..0.4 rises toward row 9: its top's segmented edge is at
  // x 4.503 (z 0.514), but its rear face, square to the top, leans back to x 4.459 at
  // z 0.381, 10 cm above row 9. A toe planned 2 cm behind the segmented edge stood under it
  // and the swing hit it (two stereo lab walks fell so). The block beside it (y -0.4..0)
  // falls toward row 9 and has no such overhang.
  PlannerParams params = live_params(0.03);
  const double t = std::tan(15.0 * M_PI / 180.0);
  Problem problem;
  problem.regions = {box_top(0, 4.083, 4.63, -0.78, 0.78, 0.28),
                     sloped(1, 4.503, 4.83, 0.01, 0.39, 0.4657 + t * 4.6831, -t, 0.0),    // rises toward row 9
                     sloped(2, 4.467, 4.83, -0.39, -0.01, 0.4657 - t * 4.6469, t, 0.0)};  // falls toward it
  std::vector<std::string> notes;
  // How far row 9's pieces reach in x along the line at height y.
  const std::vector<Region> regions = preprocess_regions(problem.regions, params, &notes);
  auto reach_x = [&](double y) {
    double best = -1e9;
    for (const Region& r : regions) {
      if (r.id != 0) continue;
      double lo = -1e9, hi = 1e9;
      for (size_t e = 0; e < r.normals_xy.size(); ++e) {
        const Eigen::Vector2d& a = r.normals_xy[e];
        const double rhs = r.offsets[e] - a.y() * y;  // a.x x <= rhs
        if (a.x() > 1e-12) hi = std::min(hi, rhs / a.x());
        else if (a.x() < -1e-12) lo = std::max(lo, rhs / a.x());
        else if (rhs < 0.0) hi = -1e9;
      }
      if (lo <= hi) best = std::max(best, hi);
    }
    return best;
  };
  double x_hi_leaning = -1e9, x_hi_falling = -1e9;
  for (double y = 0.02; y < 0.38; y += 0.02) x_hi_leaning = std::max(x_hi_leaning, reach_x(y));
  for (double y = -0.36; y < -0.03; y += 0.02) x_hi_falling = std::max(x_hi_falling, reach_x(y));
  // Behind the leaning block: the margin plus its lean times its side face's length (at
  // most 0.2 m, below the edge's 0.234 m above row 9): 3 cm behind where the face ends.
  EXPECT_NEAR(x_hi_leaning, 4.503 - 0.02 - t * 0.2, 2e-3);
  // Behind the falling one the margin alone would do; the largest convex piece behind
  // both blocks takes the leaning block's cut across, leaving row 9 30.7 cm for the sole.
  EXPECT_LE(x_hi_falling, 4.467 - 0.02 + 1e-6);
  EXPECT_GE(x_hi_falling, x_hi_leaning - 1e-6);

  // Stepping from row 9 onto the tilted tops, no foot on row 9 reaches under either block.
  const Plan plan = plan_from(problem, params, {4.25, 0.15, 0.28}, {4.25, -0.11, 0.28}, {4.66, 0.02, 0.47}, 6);
  ASSERT_FALSE(plan.steps.empty());
  for (const PlannedStep& s : plan.steps) {
    if (s.region_id != 0) continue;
    const double c = std::cos(s.rpy_rad.z()), sn = std::sin(s.rpy_rad.z());
    for (double kx : {-0.125, 0.125}) {
      for (double ky : {-0.075, 0.075}) {
        EXPECT_LT(s.p_W.x() + c * kx - sn * ky, 4.459) << foot_name(s.foot) << " foot reaches under a tilted block";
      }
    }
  }
  EXPECT_NE(plan.steps.back().region_id, 0);
}

TEST(RegionMargins, ABlockTiltedOnAStackLeansOutOnlyAlongItsOwnFace) {
  // The lab course's row-11 single top (z 0.14, 39 cm deep) between a row-10 block tilted
  // 15° on a two-block stack, rising toward it (its front edge at z 0.51, 0.37 m above),
  // and a row-12 block standing 14-24 cm above its front (fused from x 5.27). The tilted
  // block's front face leans out 3.6 cm along its 14 cm; taking its whole 0.37 m height
  // above the top (9.9 cm) left 27 cm, no room for the 5 cm margin at the front, and a
  // fast stereo walk's toe, 0.7 cm from the row-12 block, hit it as the foot lifted.
  PlannerParams params = live_params(0.03);
  params.obstacle_margin_wide_m = 0.05;
  const double t = std::tan(15.0 * M_PI / 180.0);
  const std::vector<RegionInput> input = {box_top(0, 4.86, 5.25, -0.4, 0.0, 0.14),
                                          sloped(1, 4.47, 4.83, -0.39, -0.01, 0.51 - t * 4.83, t, 0.0),
                                          box_top(2, 5.27, 5.64, -0.39, -0.01, 0.33)};
  std::vector<std::string> notes;
  int seen = 0;
  for (const Region& r : preprocess_regions(input, params, &notes)) {
    if (r.id != 0) continue;
    ++seen;
    const Extent e = extent_of(r);
    // Behind: 2 cm, the face's lean over at most 0.2 m, and 3 cm more for the room.
    EXPECT_NEAR(e.x_lo, 4.83 + 0.02 + t * 0.2 + 0.03, 1e-6);
    // In front: the full 5 cm from the row-12 block, and the sole still fits.
    EXPECT_NEAR(e.x_hi, 5.27 - 0.05, 1e-6);
    EXPECT_GE(e.x_hi - e.x_lo, params.foot_length_m + 0.02);
  }
  EXPECT_EQ(seen, 1) << (notes.empty() ? "" : notes.front());
}

TEST(RegionMargins, TheStanceSolesDoNotCutTheTreadBelow) {
  // From a stereo stairs walk: both feet on the third tread down (fused z 0.32, x to
  // 4.390), their toes 1.6 cm past its nose; the tread below is fused 26.2 cm deep
  // (x 4.427-4.689). The executor's stance soles (each foot grown by 1 cm) stand 17 cm above
  // that tread and reach over its back edge: as terrain above they cut it to 24.2 cm, no
  // sole fitted, and the robot stepped in place until a toe crept off the nose.
  PlannerParams params = live_params(0.03);
  auto sole = [](int id, double x, double y, double z) { return box_top(id, x - 0.135, x + 0.135, y - 0.085, y + 0.085, z); };
  Problem problem;
  problem.regions = {box_top(0, 4.427, 4.689, -0.593, 0.592, 0.15), box_top(1, 4.129, 4.390, -0.593, 0.592, 0.32),
                     box_top(2, 4.731, 6.292, -1.889, 0.547, 0.0), sole(3, 4.292, 0.136, 0.32), sole(4, 4.291, -0.126, 0.32)};
  problem.start_left = {{4.292, 0.136, 0.32}, 0.0};
  problem.start_right = {{4.291, -0.126, 0.32}, 0.0};
  mark_start_soles(&problem, params);
  for (const RegionInput& r : problem.regions) EXPECT_EQ(r.start_sole, r.id >= 3) << "region " << r.id;
  problem.goal.p_W = {5.29, 0.0, 0.0};
  params.max_steps = 6;
  const Plan plan = plan_footsteps(problem, params);
  ASSERT_FALSE(plan.steps.empty()) << plan.message;
  EXPECT_EQ(validate_plan(problem, params, plan.steps), "");
  EXPECT_TRUE(std::any_of(plan.steps.begin(), plan.steps.end(), [](const PlannedStep& s) { return s.region_id == 0; }))
      << "no step on the tread below: " << plan.message;
  EXPECT_EQ(plan.steps.back().region_id, 2) << plan.message;

  // Unmarked, the soles are terrain above the tread and leave it shorter than a sole.
  for (RegionInput& r : problem.regions) r.start_sole = false;
  for (const Region& r : preprocess_regions(problem.regions, params, nullptr)) {
    if (r.id == 0) {
      EXPECT_LT(extent_of(r).x_hi - extent_of(r).x_lo, 0.25);
    }
  }
}

TEST(RegionMargins, ATreadReachingIntoTheGrownLandingAboveStaysOnePiece) {
  // From a live stairs walk: the landing (z 0.86) comes out as convex pieces around the
  // hole the feet leave in the sweep; one ends 3 mm short of the tread below (z 0.70) with
  // a slanted edge. Grown by the 2 cm obstacle margin it reaches 1.7 cm into the tread;
  // cutting the tread along the landing piece's edges in polygon order split it diagonally
  // (no plan could step down). The tread must lose only that 1.7 cm.
  PlannerParams params;
  params.obstacle_margin_m = 0.02;
  RegionInput landing_piece;
  landing_piece.id = 1;
  landing_piece.plane_W = Eigen::Vector4d(0, 0, 1, -0.86);
  landing_piece.polygon_W = {{3.497, -0.055, 0.86}, {3.06, -0.6, 0.86}, {3.497, -0.6, 0.86}};
  const std::vector<RegionInput> input = {landing_piece, box_top(3, 3.50, 3.80, -0.59, 0.59, 0.70)};
  std::vector<std::string> notes;
  bool whole_tread = false;
  for (const Region& r : preprocess_regions(input, params, &notes)) {
    if (r.id != 3) continue;
    const Extent e = extent_of(r);
    whole_tread = whole_tread || (std::abs(e.x_lo - 3.517) < 1e-9 && std::abs(e.x_hi - 3.80) < 1e-9 &&
                                  std::abs(e.y_lo + 0.59) < 1e-9 && std::abs(e.y_hi - 0.59) < 1e-9);
  }
  EXPECT_TRUE(whole_tread);
}

TEST(RegionMargins, CoplanarAndStackedNeighboursAreNotCrease) {
  // Two overlapping pieces of one nearly level face (1.5° apart: segmentation noise) keep
  // their overlap; a block on the ground still cuts the ground.
  PlannerParams params;
  const double t = std::tan(1.5 * M_PI / 180.0);
  std::vector<std::string> notes;
  const auto regions = preprocess_regions({sloped(0, 0.0, 1.0, -0.1, 0.5, 0.2, 0.0, -t), sloped(1, 0.0, 1.0, -0.5, 0.1, 0.2, 0.0, t)},
                                          params, &notes);
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_NEAR(extent_of(regions[0]).y_lo, -0.1, 1e-9);
  EXPECT_NEAR(extent_of(regions[1]).y_hi, 0.1, 1e-9);
}

TEST(RegionMargins, AWallSliverCutsOnlyAroundItself) {
  // A wall face (nearly vertical, so not walkable) standing 10 cm above the ground, seen
  // from above: a 4 mm wide parallelogram along y with 2° corners (its top edge is offset
  // along the wall). Its edges moved out by the margin alone meet about 3 m beyond those
  // corners and cut a band along the wall's line out of any ground there (eod_cinders lost
  // a cinder layer's far side that way). Ground beyond the wall's ends must stay whole; the
  // ground around it loses the wall and its margin only.
  PlannerParams params;  // obstacle_margin_m 0.06
  const Eigen::Vector3d n = Eigen::Vector3d(1.0, 0.0, 0.01).normalized();
  RegionInput wall;
  wall.id = 5;
  for (const auto& [y, z] : {std::pair{-0.2, 0.1}, std::pair{0.2, 0.1}, std::pair{0.3, 0.5}, std::pair{-0.1, 0.5}})
    wall.polygon_W.emplace_back(1.0 - 0.01 * z, y, z);
  wall.plane_W << n, -n.dot(wall.polygon_W[0]);
  std::vector<std::string> notes;
  const auto regions = preprocess_regions({box_top(0, 0.5, 1.5, -0.3, 0.4, 0.0), box_top(1, 0.5, 1.5, 0.45, 2.0, 0.0),
                                           box_top(2, 0.5, 1.5, -2.0, -0.35, 0.0), wall},
                                          params, &notes);
  int beyond = 0;
  for (const Region& r : regions) {
    if (r.id == 0) continue;
    ++beyond;
    const Extent e = extent_of(r);
    EXPECT_NEAR(e.x_lo, 0.5, 1e-9) << r.id;
    EXPECT_NEAR(e.x_hi, 1.5, 1e-9) << r.id;
    EXPECT_NEAR(e.y_hi - e.y_lo, r.id == 1 ? 1.55 : 1.65, 1e-9) << r.id;
  }
  EXPECT_EQ(beyond, 2);
  auto free_at = [&](double x, double y) {
    for (const Region& r : regions)
      if (r.id == 0 && r.signed_distance(Eigen::Vector2d(x, y)) <= 0.0) return true;
    return false;
  };
  EXPECT_FALSE(free_at(0.995, 0.05));  // on the wall
  EXPECT_FALSE(free_at(1.04, 0.05));   // within the margin
  EXPECT_FALSE(free_at(0.995, 0.34));  // within the margin of its end
  EXPECT_TRUE(free_at(1.07, 0.05));
  EXPECT_TRUE(free_at(0.93, 0.05));
}

}  // namespace
}  // namespace foothold::footstep_planner
