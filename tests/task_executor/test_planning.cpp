#include <gtest/gtest.h>

#include <random>

#include "foothold/common/geometry.hpp"
#include "foothold/task_executor/planning.hpp"

namespace foothold::task_executor {
namespace {

foothold::planar_region_t square_region(int id, double x0, double y0, double x1, double y1, double z,
                                        Eigen::Vector3d normal = Eigen::Vector3d::UnitZ()) {
  foothold::planar_region_t r{};
  r.id = id;
  normal.normalize();
  for (int i = 0; i < 3; ++i) r.normal[i] = normal[i];
  r.offset = -normal.z() * z;
  r.n_hull = 4;
  r.hull = {{float(x0), float(y0), float(z)}, {float(x1), float(y0), float(z)},
            {float(x1), float(y1), float(z)}, {float(x0), float(y1), float(z)}};
  r.n_outline = 0;
  r.n_convex_pieces = 0;
  return r;
}

foothold::planar_region_list_t list_of(std::vector<foothold::planar_region_t> regions) {
  foothold::planar_region_list_t list{};
  list.n_regions = static_cast<int32_t>(regions.size());
  list.regions = std::move(regions);
  return list;
}

bool satisfies(const drc::iris_region_t& r, const Eigen::Vector3d& q) {
  const int m = r.lin_con.m;
  for (int row = 0; row < m; ++row) {
    double lhs = 0;
    for (int col = 0; col < 3; ++col) lhs += r.lin_con.A[col * m + row] * q[col];
    if (lhs > r.lin_con.b[row] + 1e-12) return false;
  }
  return true;
}

TEST(IrisRegions, EveryFootInsideTheRegionFitsOnTheBlock) {
  // A cinder block top, 0.40 x 0.39 m, at 0.14 m.
  const auto list = list_of({square_region(0, 1.0, -0.2, 1.4, 0.19, 0.14)});
  PlanningOptions options;
  options.shrink_for_foot = true;
  const auto iris = make_iris_regions(list, 0.1, options);
  ASSERT_EQ(iris.size(), 1u);
  EXPECT_NEAR(iris[0].seed_pose.translation.z, 0.14, 1e-6);
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(0.9, 1.5), uy(-0.3, 0.3), uyaw(-0.5, 0.7);
  int inside = 0;
  for (int i = 0; i < 20000; ++i) {
    const Eigen::Vector3d q(ux(rng), uy(rng), uyaw(rng));
    if (!satisfies(iris[0], q)) continue;
    ++inside;
    const Eigen::Rotation2Dd R(q.z());
    for (double sx : {-1.0, 1.0}) {
      for (double sy : {-1.0, 1.0}) {
        const Eigen::Vector2d corner = q.head<2>() + R * Eigen::Vector2d(sx * 0.125, sy * 0.075);
        EXPECT_GE(corner.x(), 1.0 - 1e-9);
        EXPECT_LE(corner.x(), 1.4 + 1e-9);
        EXPECT_GE(corner.y(), -0.2 - 1e-9);
        EXPECT_LE(corner.y(), 0.19 + 1e-9);
      }
    }
  }
  EXPECT_GT(inside, 100);  // the region is not empty
}

TEST(IrisRegions, UnshrunkRegionsAreThePieceItself) {
  const auto list = list_of({square_region(0, 1.0, -0.2, 1.4, 0.19, 0.14)});
  const auto iris = make_iris_regions(list, 0.1, PlanningOptions{});
  ASSERT_EQ(iris.size(), 1u);
  EXPECT_EQ(iris[0].lin_con.m, 4);  // four edges, no yaw rows
  EXPECT_TRUE(satisfies(iris[0], Eigen::Vector3d(1.03, 0.16, 2.0)));   // near a corner, any yaw
  EXPECT_FALSE(satisfies(iris[0], Eigen::Vector3d(1.01, 0.0, 0.0)));   // inside the edge margin
  EXPECT_FALSE(satisfies(iris[0], Eigen::Vector3d(0.99, 0.0, 0.0)));
}

TEST(IrisRegions, SteepPiecesAreLeftOutAndShrunkOnesMustHoldAFoot) {
  PlanningOptions options;
  const auto steep = square_region(0, 0, 0, 1, 1, 0, Eigen::Vector3d(std::sin(0.6), 0, std::cos(0.6)));
  const auto small = square_region(1, 0, 0, 0.1, 0.1, 0);
  const auto narrow = square_region(2, 0, 0, 2.0, 0.12, 0);  // a crack: no foot fits across
  const auto tilted_ok = square_region(3, 0, 0, 1, 1, 0, Eigen::Vector3d(std::sin(0.26), 0, std::cos(0.26)));
  EXPECT_TRUE(make_iris_regions(list_of({steep}), 0.0, options).empty());
  EXPECT_EQ(make_iris_regions(list_of({tilted_ok}), 0.0, options).size(), 1u);
  // Unshrunk, the small and the narrow piece go to the planner as they are (it drops them as
  // footholds but keeps the ground beneath them clear); shrunk for the foot they vanish.
  const auto unshrunk = make_iris_regions(list_of({small, narrow}), 0.0, options);
  ASSERT_EQ(unshrunk.size(), 2u);
  EXPECT_TRUE(satisfies(unshrunk[0], Eigen::Vector3d(0.05, 0.05, 0.0)));
  options.shrink_for_foot = true;
  EXPECT_TRUE(make_iris_regions(list_of({steep, small, narrow}), 0.0, options).empty());
}

TEST(IrisRegions, TheEdgeMarginLeavesAStairTreadWalkable) {
  // A 30 cm tread under a 25 cm sole: the 4 cm margin would leave no room at all, so across
  // the tread it gives way to 2 cm, leaving the foot centre 5 mm either side of the middle.
  PlanningOptions options;
  options.edge_margin_m = 0.04;
  const auto iris = make_iris_regions(list_of({square_region(0, 1.0, -0.6, 1.3, 0.6, 0.15)}), 0.0, options);
  ASSERT_EQ(iris.size(), 1u);
  for (double x : {1.021, 1.279}) EXPECT_TRUE(satisfies(iris[0], Eigen::Vector3d(x, 0.0, 0.0))) << x;
  for (double x : {1.019, 1.281}) EXPECT_FALSE(satisfies(iris[0], Eigen::Vector3d(x, 0.0, 0.0))) << x;
  // Along the 1.2 m tread the whole margin stays.
  EXPECT_TRUE(satisfies(iris[0], Eigen::Vector3d(1.15, 0.559, 0.0)));
  EXPECT_FALSE(satisfies(iris[0], Eigen::Vector3d(1.15, 0.561, 0.0)));
}

TEST(Planning, StanceSolesBecomeRegionsExactlyUnderTheFeet) {
  Stance stance;
  stance.left_W = make_isometry(1.0, 0.13, 0.2, 0, 0.1, 0.3);
  stance.right_W = make_isometry(1.0, -0.13, 0.2, 0, 0, 0);
  PlanningOptions options;
  const auto iris = stance_iris_regions(stance, 0.0, options);
  ASSERT_EQ(iris.size(), 2u);
  // After the edge margin, each region is the sole and 1 cm: its centre is in, 14 cm ahead out.
  const Eigen::Vector3d centre(1.0, -0.13, 0.0), ahead(1.14, -0.13, 0.0);
  EXPECT_TRUE(satisfies(iris[1], centre));
  EXPECT_FALSE(satisfies(iris[1], ahead));
  EXPECT_NEAR(iris[1].seed_pose.translation.z, 0.2, 1e-6);
}

// A lab walk stepped its left foot in place ten times; each time the planner moved it to the
// edge of its sole region (the sole plus 1 cm) toward the nominal stance width, 7 cm in all,
// until it stood half on the next block. Anchored, the regions stay where the foot first
// landed: a foot that used up the slack gets no more.
TEST(Planning, StanceSolesAnchoredWhereTheFootLandedDoNotCreep) {
  PlanningOptions options;
  const double hw = 0.5 * options.foot_width_m;
  Stance stance;
  stance.left_W = make_isometry(4.67, 0.53, 0.47, 0, 0, -0.3);
  stance.right_W = make_isometry(4.70, 0.18, 0.46, 0, 0, -0.3);
  SoleAnchors anchors;
  anchors.regions(stance, 0.0, options);
  const Eigen::Isometry3d anchor_W = stance.left_W;
  // Landed again 8 mm to the right (the sole frame's -y), turned 0.3 degrees: inside its region.
  stance.left_W = anchor_W * make_isometry(0.0, -0.008, 0.0, 0, 0, 0.005);
  const auto anchored = anchors.regions(stance, 0.0, options);
  const auto free = stance_iris_regions(stance, 0.0, options);
  ASSERT_EQ(anchored.size(), 2u);
  auto world = [&](double u, double v) {
    const Eigen::Vector3d p = anchor_W * Eigen::Vector3d(u, v, 0.0);
    return Eigen::Vector3d(p.x(), p.y(), 0.0);
  };
  // The anchor's region ends 1 cm past its sole; the free region 8 mm further on.
  EXPECT_TRUE(satisfies(anchored[0], world(0.0, -hw - 0.008)));
  EXPECT_FALSE(satisfies(anchored[0], world(0.0, -hw - 0.012)));
  EXPECT_TRUE(satisfies(free[0], world(0.0, -hw - 0.015)));
  // It still holds the foot where it stands.
  for (const double u : {-0.125, 0.125})
    for (const double v : {-hw, hw}) {
      const Eigen::Vector3d p = stance.left_W * Eigen::Vector3d(u, v, 0.0);
      EXPECT_TRUE(satisfies(anchored[0], Eigen::Vector3d(p.x(), p.y(), 0.0))) << u << " " << v;
    }
  // The right foot did not move: its region is the whole sole region.
  const Eigen::Vector3d right_edge = stance.right_W * Eigen::Vector3d(0.0, -hw - 0.009, 0.0);
  EXPECT_TRUE(satisfies(anchored[1], Eigen::Vector3d(right_edge.x(), right_edge.y(), 0.0)));

  // A real step re-anchors: the region is the whole sole region around the new foothold.
  stance.left_W = make_isometry(5.09, 0.29, 0.28, 0, 0, 0.0);
  const auto stepped = anchors.regions(stance, 0.0, options);
  EXPECT_TRUE(satisfies(stepped[0], Eigen::Vector3d(5.09, 0.29 - hw - 0.009, 0.0)));
  EXPECT_TRUE(satisfies(stepped[0], Eigen::Vector3d(5.09, 0.29 + hw + 0.009, 0.0)));
}

// Steps in place re-land on a foothold already remembered: the memory keeps the region the
// foot was first planned onto, not the in-place step's sole region.
TEST(Planning, FootholdMemoryKeepsTheFootholdUnderInPlaceSteps) {
  auto plan_with = [](const Eigen::Isometry3d& X_WF, bool right, const drc::iris_region_t& region) {
    drc::footstep_plan_t plan{};
    drc::footstep_t step{};
    step.pos = to_position_3d(X_WF);
    step.is_right_foot = right;
    plan.footsteps = {step};
    plan.num_steps = 1;
    plan.iris_regions = {region};
    plan.num_iris_regions = 1;
    plan.iris_region_assignments = {0};
    return plan;
  };
  PlanningOptions options;
  const auto block = make_iris_regions(list_of({square_region(3, 0.8, -0.2, 1.2, 0.4, 0.14)}), 0.0, options);
  ASSERT_EQ(block.size(), 1u);
  Stance stance;
  stance.left_W = make_isometry(0.75, 0.13, 0.0, 0, 0, 0);
  stance.right_W = make_isometry(0.75, -0.13, 0.0, 0, 0, 0);
  FootholdMemory memory;
  memory.on_commit(plan_with(make_isometry(1.0, 0.13, 0.14, 0, 0, 0), false, block[0]), stance);
  stance.left_W = make_isometry(1.0, 0.13, 0.14, 0, 0, 0);
  const auto sole = stance_iris_regions(stance, 0.0, options);
  memory.on_commit(plan_with(make_isometry(1.0, 0.122, 0.14, 0, 0, 0), false, sole[0]), stance);
  stance.left_W = make_isometry(1.0, 0.122, 0.14, 0, 0, 0);
  const auto held = memory.under(stance);
  ASSERT_EQ(held.size(), 1u);
  EXPECT_EQ(held[0].lin_con.b, block[0].lin_con.b) << "the in-place step's sole region replaced the block";
}

TEST(Planning, APlanGoesNowhereUnlessItNearsTheGoalTurnsOrArrives) {
  Stance stance;
  stance.left_W = make_isometry(1.0, 0.13, 0, 0, 0, 0);
  stance.right_W = make_isometry(1.0, -0.13, 0, 0, 0, 0);
  auto plan_to = [](double left_x, double right_x, double yaw) {
    drc::footstep_plan_t plan{};
    for (const bool right : {true, false}) {
      drc::footstep_t s{};
      s.pos = to_position_3d(make_isometry(right ? right_x : left_x, right ? -0.13 : 0.13, 0, 0, 0, yaw));
      s.is_right_foot = right;
      plan.footsteps.push_back(s);
    }
    plan.num_steps = 2;
    return plan;
  };
  const Eigen::Vector2d goal(3.0, 0.0);
  EXPECT_TRUE(goes_nowhere(plan_to(1.0, 1.02, 0.0), stance, goal, 0.05, 0.3));   // 1 cm on
  EXPECT_FALSE(goes_nowhere(plan_to(1.25, 1.0, 0.0), stance, goal, 0.05, 0.3));  // a step: 12.5 cm
  EXPECT_TRUE(goes_nowhere(plan_to(0.8, 0.8, 0.0), stance, goal, 0.05, 0.3));    // back
  EXPECT_FALSE(goes_nowhere(plan_to(1.0, 1.0, 0.3), stance, goal, 0.05, 0.3));   // a turn
  // 4 cm closer, but within the goal's tolerance: it arrives.
  EXPECT_FALSE(goes_nowhere(plan_to(1.04, 1.04, 0.0), stance, {1.32, 0.0}, 0.05, 0.3));
}

TEST(Planning, CarrotGoalIsOneMetreAheadOrTheGoal) {
  const Eigen::Isometry3d stance = make_isometry(0, 0, 0.1, 0, 0, 0);
  const Eigen::Isometry3d far = carrot_goal(stance, {3.0, 3.0}, 1.0);
  EXPECT_NEAR(far.translation().head<2>().norm(), 1.0, 1e-12);
  EXPECT_NEAR(yaw_of(far.linear()), M_PI / 4, 1e-12);
  EXPECT_NEAR(far.translation().z(), 0.1, 1e-12);
  const Eigen::Isometry3d near = carrot_goal(stance, {0.5, 0.0}, 1.0);
  EXPECT_NEAR(near.translation().x(), 0.5, 1e-12);
}

// The DRC entry pallet ends at x 1.60 and the ramp's region starts at 1.63: a carrot at
// 1.62 in between, where no stance can centre, moves to the nearest point along its heading
// where a sole (grown by the edge margin) fits: 0.145 m onto the ramp ahead, at the ramp's
// height, nearer than the pallet behind.
TEST(Planning, ACarrotInAGapMovesWhereAStanceFits) {
  PlanningOptions options;  // sole 0.25 x 0.15 m, edge margin 0.02 m
  const double tilt = 10.0 * M_PI / 180.0;
  auto ramp = square_region(1, 1.63, -1.2, 2.69, 1.2, 0.0, Eigen::Vector3d(-std::sin(tilt), 0, std::cos(tilt)));
  ramp.offset = -(-std::sin(tilt) * 1.6 + std::cos(tilt) * 0.146);  // through (1.6, 0, 0.146)
  const auto regions = list_of({square_region(0, 0.40, -1.2, 1.60, 1.2, 0.2), ramp});
  const Eigen::Isometry3d snapped = snap_carrot(make_isometry(1.62, 0.02, 0.2, 0, 0, 0), regions, options);
  EXPECT_NEAR(snapped.translation().x(), 1.78, 1e-9);
  EXPECT_NEAR(snapped.translation().y(), 0.02, 1e-9);
  EXPECT_NEAR(snapped.translation().z(), 0.146 + std::tan(tilt) * 0.18, 1e-6);
  // Facing the pallet, the pallet is ahead: 1.44 ahead is 0.18 away, the ramp's 1.78 0.16
  // behind, so the ramp still wins; from 1.50 the pallet ahead (1.44) is nearer.
  EXPECT_NEAR(snap_carrot(make_isometry(1.62, 0.0, 0.2, 0, 0, M_PI), regions, options).translation().x(), 1.78, 1e-9);
  const Eigen::Isometry3d back = snap_carrot(make_isometry(1.50, 0.0, 0.2, 0, 0, M_PI), regions, options);
  EXPECT_NEAR(back.translation().x(), 1.44, 1e-9);
  EXPECT_NEAR(back.translation().z(), 0.2, 1e-6);
  // Where a stance fits already: unchanged; over open space beyond the search: unchanged.
  const Eigen::Isometry3d on_pallet = make_isometry(1.2, 0.0, 0.2, 0, 0, 0);
  EXPECT_TRUE(snap_carrot(on_pallet, regions, options).isApprox(on_pallet));
  const Eigen::Isometry3d lost = make_isometry(5.0, 0.0, 0.2, 0, 0, 0);
  EXPECT_TRUE(snap_carrot(lost, regions, options).isApprox(lost));
}

drc::footstep_t step(double x, double y, bool right) {
  drc::footstep_t s{};
  s.pos = to_position_3d(make_isometry(x, y, 0, 0, 0, 0));
  s.is_right_foot = right;
  return s;
}

TEST(Planning, CheckPlanCatchesBadPlans) {
  Stance start;
  start.left_W = make_isometry(0, 0.13, 0, 0, 0, 0);
  start.right_W = make_isometry(0, -0.13, 0, 0, 0, 0);
  PlanningOptions options;
  drc::footstep_plan_t plan{};
  plan.footsteps = {step(0.25, 0.13, false), step(0.5, -0.13, true)};
  plan.num_steps = 2;
  EXPECT_EQ(check_plan(plan, start, -1, options), "");
  EXPECT_EQ(check_plan(plan, start, 0, options), "");
  EXPECT_NE(check_plan(plan, start, 1, options).find("in swing"), std::string::npos);
  plan.footsteps[1].is_right_foot = false;
  EXPECT_NE(check_plan(plan, start, -1, options).find("same foot"), std::string::npos);
  plan.footsteps[1] = step(1.5, -0.13, true);
  EXPECT_NE(check_plan(plan, start, -1, options).find("from the other foot"), std::string::npos);
  plan.footsteps[1] = step(0.5, -0.13, true);
  plan.footsteps[1].pos.translation.x = std::nan("");
  EXPECT_NE(check_plan(plan, start, -1, options).find("not finite"), std::string::npos);
  plan.num_steps = 0;
  EXPECT_NE(check_plan(plan, start, -1, options).find("no steps"), std::string::npos);
}

TEST(Planning, RequestCarriesStartFeetRegionsAndLead) {
  Stance start;
  start.left_W = make_isometry(0, 0.13, 0, 0, 0, 0);
  start.right_W = make_isometry(0, -0.13, 0, 0, 0, 0);
  PlanningOptions options;
  auto iris = make_iris_regions(list_of({square_region(0, -1, -1, 2, 1, 0)}), 0, options);
  const auto request = make_plan_request(start, 1, make_isometry(1, 0, 0, 0, 0, 0), iris, options, 77);
  EXPECT_EQ(request.utime, 77);
  ASSERT_EQ(request.num_existing_steps, 2);
  EXPECT_FALSE(request.existing_steps[0].is_right_foot);
  EXPECT_TRUE(request.existing_steps[1].is_right_foot);
  EXPECT_EQ(request.num_iris_regions, 1);
  EXPECT_EQ(request.params.leading_foot, drc::footstep_plan_params_t::LEAD_RIGHT);
  EXPECT_EQ(request.params.max_num_steps, options.max_num_steps);
}

}  // namespace
}  // namespace foothold::task_executor
