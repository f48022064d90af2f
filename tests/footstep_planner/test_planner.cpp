// The planner on synthetic terrain: every returned plan is checked by independent_check,
// which shares no code with the planner's own validator.
#include "foothold/common/config.hpp"
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/scenes.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

#include <string>

using namespace foothold::footstep_planner;

namespace {

PlannerParams test_params() {
  PlannerParams p;
  p.timeout_s = 3.0;  // generous for a loaded CI machine; the bench measures speed
  return p;
}

bool has_plan(const Plan& plan) {
  return plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible;
}

void expect_reaches_goal(const Problem& problem, const PlannerParams& params, const Plan& plan) {
  ASSERT_TRUE(has_plan(plan)) << status_name(plan.status) << ": " << plan.message;
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(independent_check(problem, params, plan.steps), "");
  EXPECT_EQ(validate_plan(problem, params, plan.steps), "");
  EXPECT_LT(goal_miss_m(problem, plan.steps), params.goal_tolerance_m);
  EXPECT_LE(static_cast<int>(plan.steps.size()), params.max_steps);
}

// Plans with no wall-clock limit that matters and checks that the search proved the optimum
// within `node_budget` nodes: the node count, not the time, is what the budget tests assert.
void expect_proven_within(const Problem& problem, long node_budget, const std::string& what) {
  PlannerParams params = test_params();
  params.timeout_s = 30.0;
  const Plan plan = plan_footsteps(problem, params);
  expect_reaches_goal(problem, params, plan);
  EXPECT_EQ(plan.status, PlanStatus::kOptimal) << what << ": " << plan.message;
  EXPECT_LE(plan.gap, params.relative_gap) << what;
  EXPECT_LE(plan.nodes, node_budget) << what;
}

}  // namespace

TEST(Planner, FlatStraight) {
  const Problem p = scenes::flat(2.0, 0.0, 0.0);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_EQ(plan.status, PlanStatus::kOptimal);
  // 2 m at about 0.3 m per step, plus squaring up: at least 7 steps, and no dawdling.
  EXPECT_GE(plan.steps.size(), 7u);
  EXPECT_LE(plan.steps.size(), 9u);
  for (const auto& s : plan.steps) EXPECT_NEAR(s.p_W.z(), 0.0, 1e-9);
  // Final stance square to the goal yaw.
  EXPECT_NEAR(plan.steps.back().rpy_rad.z(), 0.0, 0.02);
}

TEST(Planner, FirstFootIsHonoured) {
  // A re-plan while the left foot swings must start with the right foot, and vice versa.
  for (Foot first : {Foot::kLeft, Foot::kRight}) {
    Problem p = scenes::flat(1.5, 0.0, 0.0);
    p.first_foot = first;
    const PlannerParams params = test_params();
    const Plan plan = plan_footsteps(p, params);
    expect_reaches_goal(p, params, plan);
    ASSERT_FALSE(plan.steps.empty());
    EXPECT_EQ(plan.steps.front().foot, first);
  }
}

TEST(Planner, FlatTurningInPlaceAndWalking) {
  const Problem p = scenes::flat(1.0, 1.0, M_PI / 2);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_NEAR(std::remainder(plan.steps.back().rpy_rad.z() - M_PI / 2, 2 * M_PI), 0.0, 0.05);
  // A quarter turn needs several steps because each foot turns at most π/8.
  EXPECT_GE(plan.steps.size(), 4u);
}

TEST(Planner, StairsUp) {
  const Problem p = scenes::stairs(4, 0.15, false);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_NEAR(plan.steps.back().p_W.z(), 0.75, 1e-6);
  // Heights only rise, one tread (0.15 m) or less per step... at most max_step_up.
  double z = 0.0;
  for (const auto& s : plan.steps) {
    EXPECT_GE(s.p_W.z(), z - 0.15 - 1e-9);
    z = std::max(z, s.p_W.z());
  }
}

TEST(Planner, StairsDown) {
  const Problem p = scenes::stairs(4, 0.15, true);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_NEAR(plan.steps.back().p_W.z(), 0.0, 1e-6);
  // Heights on the relaxed steps follow the stairs (hull cuts), so the bound is close
  // (proven in about 0.9 s of CPU here; gap 5 % at 1 s before).
  EXPECT_LT(plan.gap, 0.05);
}

TEST(Planner, SteppingStones) {
  const Problem p = scenes::stepping_stones(4, 3, 0.3, 0.2, 0.34, 0.28, 0.05);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  // It has to use the stones: some step lands on a stone region (ids 1..12).
  int on_stones = 0;
  for (const auto& s : plan.steps) on_stones += (s.region_id >= 1 && s.region_id <= 12);
  EXPECT_GE(on_stones, 4);
  // Proven, not just found: the last two steps' regions are branched on first, so the
  // bound sees where the goal stance can stand (about 0.9 s of CPU here; gap 0.66 before).
  EXPECT_EQ(plan.status, PlanStatus::kOptimal) << "gap " << plan.gap;
}

TEST(Planner, TiltedBlocks) {
  const Problem p = scenes::tilted_blocks(10 * M_PI / 180);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  bool tilted = false;
  for (const auto& s : plan.steps) {
    if (std::abs(s.rpy_rad.x()) > 0.05 || std::abs(s.rpy_rad.y()) > 0.05) tilted = true;
    // The sole lies on the plane: roll/pitch match the block's normal.
    EXPECT_LT(std::abs(s.rpy_rad.x()), 0.25);
    EXPECT_LT(std::abs(s.rpy_rad.y()), 0.25);
  }
  EXPECT_TRUE(tilted) << "the blocks span the whole way: some step must stand on a tilted top";
  // The bound closes in on the plan (1.5 % at 3 s here; it stayed near 77 % while the
  // last steps were relaxed until the end of each dive).
  EXPECT_LT(plan.gap, 0.1);
}

TEST(Planner, StepsOverAGap) {
  const Problem p = scenes::gap(0.05);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  // No foot may touch the gap: checked by independent_check; and both sides are used.
  bool near = false, far = false;
  for (const auto& s : plan.steps) (s.region_id == 0 ? near : far) = true;
  EXPECT_TRUE(near);
  EXPECT_TRUE(far);
}

TEST(Planner, GapTooWideIsInfeasible) {
  // 0.5 m of gap: farther than any Atlas step. The goal lies on the far floor.
  const Problem p = scenes::gap(0.5);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible) << plan.message;
  EXPECT_NE(plan.message.find("goal not reachable"), std::string::npos) << plan.message;
  EXPECT_TRUE(plan.steps.empty());
  EXPECT_LT(plan.solve_ms, 100.0);  // proven from the region graph, not by search
}

TEST(Planner, AnUnreachableGoalIsApproachedWhenAsked) {
  // The walking service's setting: the same gap, and the plan walks to its edge.
  const Problem p = scenes::gap(0.5);
  PlannerParams params = test_params();
  params.approach_unreachable_goal = true;
  const Plan plan = plan_footsteps(p, params);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible) << plan.message;
  EXPECT_EQ(plan.message.find("goal not reachable"), 0u) << plan.message;
  EXPECT_NE(plan.message.find("the plan approaches it"), std::string::npos) << plan.message;
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(validate_plan(p, params, plan.steps), "");
  const Eigen::Vector3d start = 0.5 * (p.start_left.p_W + p.start_right.p_W);
  Eigen::Vector3d last[2] = {p.start_left.p_W, p.start_right.p_W};
  for (const auto& s : plan.steps) last[s.foot == Foot::kLeft ? 0 : 1] = s.p_W;
  const Eigen::Vector3d end = 0.5 * (last[0] + last[1]);
  EXPECT_LT((end - p.goal.p_W).head<2>().norm(), (start - p.goal.p_W).head<2>().norm() - 0.2);
}

TEST(Planner, GoalBeyondMaxStepsIsNotReached) {
  Problem p = scenes::flat(5.5, 0.0, 0.0);
  PlannerParams params = test_params();
  params.max_steps = 4;
  const Plan plan = plan_footsteps(p, params);
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible) << status_name(plan.status);
  EXPECT_NE(plan.message.find("within max_steps"), std::string::npos) << plan.message;
}

TEST(Planner, WarmStartAfterOneStepIsAsGoodAsCold) {
  const Problem p = scenes::stepping_stones(4, 3, 0.3, 0.2, 0.34, 0.28, 0.05);
  const PlannerParams params = test_params();
  const Plan first = plan_footsteps(p, params);
  ASSERT_TRUE(has_plan(first));
  Problem next = p;
  const PlannedStep& s = first.steps.front();
  (s.foot == Foot::kLeft ? next.start_left : next.start_right) = FootPose{s.p_W, s.rpy_rad.z()};
  const Plan warm = plan_footsteps(next, params, &first.steps);
  const Plan cold = plan_footsteps(next, params);
  expect_reaches_goal(next, params, warm);
  ASSERT_TRUE(has_plan(cold));
  // Bellman: the rest of the first plan is feasible, so the re-plan is no worse than it
  // minus its first step's share, and warm and cold agree within the optimality gap.
  EXPECT_NEAR(warm.cost, cold.cost, 2 * params.relative_gap * cold.cost + 1e-6);
  EXPECT_LT(warm.cost, first.cost);
}

TEST(Planner, EmptyRegionListIsInfeasible) {
  Problem p = scenes::flat(1, 0, 0);
  p.regions.clear();
  const Plan plan = plan_footsteps(p, test_params());
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_NE(plan.message.find("empty region list"), std::string::npos);
  EXPECT_TRUE(plan.steps.empty());
}

TEST(Planner, BadPolygonsAreIgnoredWithAReason) {
  Problem p = scenes::flat(1.0, 0, 0);
  RegionInput bowtie;  // a pentagram: every turn to the left, yet it winds twice
  bowtie.id = 7;
  for (int k = 0; k < 5; ++k) bowtie.polygon_W.emplace_back(3 + std::cos(k * 4 * M_PI / 5), std::sin(k * 4 * M_PI / 5), 0);
  RegionInput line;  // zero area
  line.id = 8;
  line.polygon_W = {{3, 0, 0}, {4, 0, 0}, {5, 0, 0}};
  RegionInput nan_region;
  nan_region.id = 9;
  nan_region.polygon_W = {{3, 0, 0}, {4, 0, std::nan("")}, {4, 1, 0}};
  const RegionInput wall = scenes::rectangle(10, {3, 0, 0.5}, 1.0, 1.0, 60 * M_PI / 180);  // too steep
  RegionInput l_shape;  // concave
  l_shape.id = 11;
  l_shape.polygon_W = {{0, 0, 0}, {2, 0, 0}, {2, 1, 0}, {1, 1, 0}, {1, 2, 0}, {0, 2, 0}};
  std::vector<std::string> notes;
  const auto regions = preprocess_regions({bowtie, line, nan_region, wall, l_shape}, test_params(), &notes);
  EXPECT_TRUE(regions.empty());
  ASSERT_EQ(notes.size(), 5u);
  EXPECT_NE(notes[0].find("not convex"), std::string::npos) << notes[0];
  EXPECT_NE(notes[1].find("degenerate"), std::string::npos) << notes[1];
  EXPECT_NE(notes[2].find("non-finite"), std::string::npos) << notes[2];
  EXPECT_NE(notes[3].find("steeper"), std::string::npos) << notes[3];
  EXPECT_NE(notes[4].find("not convex"), std::string::npos) << notes[4];
  // Mixed into a good problem they do not stop the plan.
  for (const auto& r : {bowtie, line, nan_region, wall, l_shape}) p.regions.push_back(r);
  const Plan plan = plan_footsteps(p, test_params());
  EXPECT_TRUE(has_plan(plan)) << plan.message;
  EXPECT_NE(plan.message.find("ignored"), std::string::npos);
}

TEST(Planner, NanStartIsInfeasibleNotACrash) {
  Problem p = scenes::flat(1, 0, 0);
  p.start_left.p_W.x() = std::nan("");
  const Plan plan = plan_footsteps(p, test_params());
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_NE(plan.message.find("not finite"), std::string::npos);
}

TEST(Planner, StartOnNoRegionIsInfeasible) {
  Problem p = scenes::flat(1, 0, 0);
  p.start_right.p_W = Eigen::Vector3d(20, 20, 0);
  const Plan plan = plan_footsteps(p, test_params());
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_NE(plan.message.find("start right foot"), std::string::npos) << plan.message;
}

TEST(Planner, GoalOnNoRegionIsApproached) {
  // The goal is beyond the floor's end (x = 6): the plan walks to the edge and says why.
  Problem p = scenes::flat(1.0, 0, 0);
  p.regions[0] = scenes::rectangle(0, {0.5, 0, 0}, 2.0, 2.0);  // floor x in [-0.5, 1.5]
  p.goal.p_W = Eigen::Vector3d(2.5, 0, 0);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  ASSERT_TRUE(has_plan(plan)) << plan.message;
  EXPECT_NE(plan.message.find("goal is on no walkable region"), std::string::npos);
  EXPECT_EQ(independent_check(p, params, plan.steps), "");
  EXPECT_GT(plan.steps.back().p_W.x(), 1.0);  // got to the far part of the floor
}

TEST(Planner, ValidatorRejectsBrokenPlans) {
  const Problem p = scenes::flat(1.0, 0, 0);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  ASSERT_TRUE(has_plan(plan));
  auto broken = plan.steps;
  broken[0].p_W.x() += 0.5;  // beyond reach
  EXPECT_NE(validate_plan(p, params, broken), "");
  broken = plan.steps;
  broken[1].foot = broken[0].foot;  // no alternation
  EXPECT_NE(validate_plan(p, params, broken), "");
  broken = plan.steps;
  broken.back().p_W.y() += 2.5;  // off the floor
  EXPECT_NE(validate_plan(p, params, broken), "");
}

TEST(Planner, PeakPalletStepsUpAndDownWithinTheHeightLimits) {
  // The live walk's peak pallet: a flat top above the ends of 10° ramps, tilted blocks
  // beside. Up from the floor and down off the top are both possible within 0.25 m.
  const PlannerParams params = test_params();
  for (double top : {0.2, 0.3}) {
    for (bool on_top : {false, true}) {
      const Problem p = scenes::peak_pallet(top, on_top);
      const Plan plan = plan_footsteps(p, params);
      SCOPED_TRACE(testing::Message() << "top " << top << (on_top ? " down" : " up"));
      expect_reaches_goal(p, params, plan);
      EXPECT_EQ(plan.qp_failures, 0);
      EXPECT_EQ(plan.message.find("numerical"), std::string::npos) << plan.message;
      // Every height change is within the limits (independent_check checks the rest).
      double z = p.start_left.p_W.z();
      for (const auto& s : plan.steps) {
        EXPECT_LE(std::abs(s.p_W.z() - z), params.max_step_up_m + 0.25);
        z = s.p_W.z();
      }
    }
  }
}

TEST(Planner, PeakPalletTooHighIsNotClimbed) {
  // A top 0.4 m up stands 0.26 m above the ramp's end and 0.18 m above the highest block
  // corner: only the blocks lead up, and no step may exceed max_step_up.
  const PlannerParams params = test_params();
  const Problem p = scenes::peak_pallet(0.4, false);
  const Plan plan = plan_footsteps(p, params);
  EXPECT_EQ(independent_check(p, params, plan.steps), "");
  EXPECT_EQ(validate_plan(p, params, plan.steps), "");
  for (size_t j = 1; j < plan.steps.size(); ++j) {
    if (plan.steps[j].region_id == 2) {
      EXPECT_NE(plan.steps[j - 1].region_id, 1) << "stepped from the ramp straight onto the top";
    }
  }
}

TEST(Planner, LongWalkIsChainedToTheGoal) {
  // 5.5 m of floor needs about 20 steps: more than one window (horizon_steps = 10), so
  // the plan follows the guide with windows along it, valid end to end.
  const Problem p = scenes::flat(5.5, 0.0, 0.0);
  PlannerParams params = test_params();
  params.max_steps = 40;
  params.timeout_s = 2.0;
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_GT(static_cast<int>(plan.steps.size()), params.horizon_steps);
  EXPECT_LE(plan.solve_ms, 2000.0 + 500.0);  // the deadline, checked between nodes
}

TEST(Planner, LongRowOfAlternatingStonesFollowsTheGuide) {
  // 14 stones 0.28 × 0.18 m, 0.3 m apart, alternately left (y = +0.13) and right of the
  // line: each holds one foot, and only the foot of its side (the other would have to
  // cross over). About 16 steps: longer than one window, so the plan follows the guide;
  // the first stone is 0.3 m ahead of the start feet, at the edge of the windows' reach
  // lens but inside the validator's reach box.
  Problem p;
  p.regions.push_back(scenes::rectangle(0, {-0.15, 0.0, 0.0}, 0.5, 1.0));
  for (int k = 0; k < 14; ++k)
    p.regions.push_back(scenes::rectangle(1 + k, {0.3 + 0.3 * k, k % 2 == 0 ? 0.13 : -0.13, 0.0}, 0.28, 0.18));
  p.regions.push_back(scenes::rectangle(15, {4.675, 0.0, 0.0}, 0.55, 1.0));
  scenes::stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(4.6, 0.0, 0.0);
  PlannerParams params = test_params();
  params.max_steps = 40;
  params.timeout_s = 2.0;
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
  EXPECT_EQ(plan.status, PlanStatus::kFeasible);  // stitched: nothing proven overall
  EXPECT_DOUBLE_EQ(plan.gap, 1.0);
  // Every stone is used, each by the foot of its side.
  std::vector<int> used(16, 0);
  for (const PlannedStep& st : plan.steps) {
    ++used[st.region_id];
    if (st.region_id >= 1 && st.region_id <= 14) {
      EXPECT_EQ(st.foot, (st.region_id - 1) % 2 == 0 ? Foot::kLeft : Foot::kRight);
    }
  }
  for (int k = 1; k <= 14; ++k) EXPECT_GE(used[k], 1) << "stone " << k;
  EXPECT_LE(plan.solve_ms, 2000.0 + 500.0);
}

TEST(Planner, PiecesOfOneRegionHoldAFootAcrossTheirCut) {
  // A floor given as its convex decomposition: strips 0.12 m wide, narrower than the
  // 0.15 m sole, all with the same id and plane (IHMC's ground regions look like this).
  // No single strip holds a foot; the region does, and the planner must use it.
  Problem p;
  for (int k = 0; k < 8; ++k) p.regions.push_back(scenes::rectangle(0, {1.0, -0.42 + 0.12 * k, 0.0}, 3.0, 0.12));
  scenes::stand_at_origin(&p);
  p.start_left.p_W.y() = 0.12;
  p.start_right.p_W.y() = -0.12;
  p.goal.p_W = Eigen::Vector3d(1.5, 0.0, 0.0);
  const PlannerParams params = test_params();
  const Plan plan = plan_footsteps(p, params);
  expect_reaches_goal(p, params, plan);
}

TEST(Planner, SevenByFourStonesAreProvenWithinANodeBudget) {
  // 30 stones crossed diagonally: counting the region-graph steps between stones (not only
  // their distance) keeps each step's candidates few enough for the goal stance's regions
  // to be chosen first; proven in ~730 nodes (3 200 before).
  expect_proven_within(scenes::stepping_stones(7, 4, 0.3, 0.2, 0.34, 0.28, 0.05), 1500, "7 x 4 stones");
}

TEST(Planner, StairsAreProvenWithinANodeBudget) {
  // Every tread is flat, so while a step's region is open its height-change cost is bounded
  // over the sequences of treads the steps can use (a step climbs at most one 0.15 m tread)
  // instead of by the QP's ramp between them: proven in about 3 000 nodes each way (5 252 up
  // and 4 969 down before). Bonmin checks the same bound on a smaller staircase.
  for (bool down : {false, true}) expect_proven_within(scenes::stairs(4, 0.15, down), 3600, down ? "down" : "up");
}

TEST(Planner, TiltedBlocksAndStonesAreProvenWithinANodeBudget) {
  // Steps with more than three candidate regions (blocks, stones) are branched on their
  // region before their yaw sector, so a block or stone that cannot win is pruned once
  // rather than once per sector: the tilted blocks proven in about 2 250 nodes (4 247 at
  // the start of this pass), the 4 × 3 stones in about 530 (998).
  expect_proven_within(scenes::tilted_blocks(10 * M_PI / 180), 3000, "tilted blocks");
  expect_proven_within(scenes::stepping_stones(4, 3, 0.3, 0.2, 0.34, 0.28, 0.05), 700, "4 x 3 stones");
}

TEST(Planner, StairsAndBlocksAreProvenWithinAnIterationBudget) {
  // Per-node speed: a child's QP starts from its parent's steps and multipliers, an inner
  // node's QP stops once its bound is proven within 1e-5 and takes fewer reach rows, and
  // the dual bound is taken at the full Newton step. Interior-point iterations over the
  // whole search, before: stairs up / down 28 400 / 28 700 (9.4 / 9.1 per node QP), tilted
  // blocks 23 100 (10.3); now about 16 900 / 17 500 / 14 100 (5.4-5.9 per node QP), with
  // 3-6 % more nodes (inner nodes are looser relaxations).
  struct Case {
    const char* what;
    Problem problem;
    long node_budget, iteration_budget;
  };
  const Case cases[] = {{"stairs up", scenes::stairs(4, 0.15, false), 3600, 21000},
                        {"stairs down", scenes::stairs(4, 0.15, true), 3600, 21000},
                        {"tilted blocks", scenes::tilted_blocks(10 * M_PI / 180), 3000, 18000}};
  for (const Case& c : cases) {
    PlannerParams params = test_params();
    params.timeout_s = 30.0;
    const Plan plan = plan_footsteps(c.problem, params);
    expect_reaches_goal(c.problem, params, plan);
    EXPECT_EQ(plan.status, PlanStatus::kOptimal) << c.what << ": " << plan.message;
    EXPECT_LE(plan.nodes, c.node_budget) << c.what;
    EXPECT_LE(plan.qp_iterations, c.iteration_budget) << c.what;
    EXPECT_LE(plan.qp_iterations, 7 * plan.nodes) << c.what;
  }
}

TEST(Planner, SideStepAndStairsAreProvenWithinTighterNodeBudgets) {
  // A plan cheaper than the incumbent ends within sqrt(slack / w_goal_yaw) of the goal yaw,
  // and the yaw-change limits carry that back to every step (tighten_yaw_to_goal); the
  // chord cuts that tie (c, s) to the yaw include the two directions farthest from the
  // interval. Nodes to prove, before: side step 401, its warm re-plan after the first step
  // 227, stairs up 3 128; now 144, 68 and 2 654. The optima are the ones before (side step
  // 1.0825 in 7 steps, which Bonmin proved within 0.1 %, README; stairs 1.1091 in 9).
  PlannerParams params = test_params();
  params.timeout_s = 30.0;
  // Plans `problem`, which must end optimal at `cost`, and returns the plan.
  auto proven = [&](const Problem& problem, double cost, const std::vector<PlannedStep>* previous) {
    const Plan plan = plan_footsteps(problem, params, previous);
    expect_reaches_goal(problem, params, plan);
    EXPECT_EQ(plan.status, PlanStatus::kOptimal) << plan.message;
    EXPECT_NEAR(plan.cost, cost, cost * params.relative_gap);
    return plan;
  };
  const Problem side = scenes::flat(0.0, -0.5, 0.0);
  const Plan plan = proven(side, 1.0825, nullptr);
  ASSERT_EQ(plan.steps.size(), 7u);
  EXPECT_LE(plan.nodes, 200);

  Problem next = side;
  const PlannedStep& first = plan.steps.front();
  FootPose& moved = first.foot == Foot::kLeft ? next.start_left : next.start_right;
  moved.p_W = first.p_W;
  moved.yaw_rad = first.rpy_rad.z();
  // Taking the first step costs it; the rest of the plan is still the optimum.
  EXPECT_LE(proven(next, 0.9248, &plan.steps).nodes, 110);

  const Plan up = proven(scenes::stairs(4, 0.15, false), 1.1091, nullptr);
  EXPECT_EQ(up.steps.size(), 9u);
  EXPECT_LE(up.nodes, 2900);
}

TEST(Planner, TwoThreadsProveTheSameOptimaAsOneAndAlwaysTheSamePlan) {
  // The best-first phase on two (or more) threads runs in rounds whose dives prune against
  // the incumbent as the round began, and their plans and open nodes are merged in the
  // nodes' order: the plan, cost and node count must not depend on which thread solved
  // what, nor on how many threads there are, and the optimum must be one thread's (within
  // the 0.1 % gap both prove) within a few per cent more nodes.
  struct Case {
    const char* what;
    Problem problem;
  };
  const Case cases[] = {{"stairs up", scenes::stairs(4, 0.15, false)},
                        {"stairs down", scenes::stairs(4, 0.15, true)},
                        {"tilted blocks", scenes::tilted_blocks(10 * M_PI / 180)}};
  for (const Case& c : cases) {
    PlannerParams params = test_params();
    params.timeout_s = 30.0;
    params.threads = 1;
    const Plan one = plan_footsteps(c.problem, params);
    ASSERT_EQ(one.status, PlanStatus::kOptimal) << c.what << ": " << one.message;
    EXPECT_EQ(one.helper_nodes, 0) << c.what;
    std::vector<Plan> many;
    for (int threads : {2, 2, 3}) {
      params.threads = threads;
      many.push_back(plan_footsteps(c.problem, params));
      const Plan& plan = many.back();
      expect_reaches_goal(c.problem, params, plan);
      EXPECT_EQ(plan.status, PlanStatus::kOptimal) << c.what << ": " << plan.message;
      EXPECT_NEAR(plan.cost, one.cost, one.cost * params.relative_gap) << c.what;
      EXPECT_LE(plan.nodes, one.nodes * 105 / 100) << c.what;
      // The helper threads did part of the work (how much depends on the machine's load).
      EXPECT_GT(plan.helper_nodes, 0) << c.what << ", " << threads << " threads";
    }
    for (const Plan& plan : many) {
      EXPECT_EQ(plan.cost, many[0].cost) << c.what;
      EXPECT_EQ(plan.nodes, many[0].nodes) << c.what;
      EXPECT_EQ(plan.qp_iterations, many[0].qp_iterations) << c.what;
      ASSERT_EQ(plan.steps.size(), many[0].steps.size()) << c.what;
      for (size_t i = 0; i < plan.steps.size(); ++i) {
        EXPECT_EQ(plan.steps[i].region_index, many[0].steps[i].region_index) << c.what << ", step " << i;
        EXPECT_EQ(plan.steps[i].p_W, many[0].steps[i].p_W) << c.what << ", step " << i;
        EXPECT_EQ(plan.steps[i].rpy_rad, many[0].steps[i].rpy_rad) << c.what << ", step " << i;
      }
    }
  }
}

TEST(Planner, WarmReplansAreTheSameOnAnyNumberOfThreads) {
  // A warm re-plan starts with an incumbent, so its root bounds and phase 1 run in rounds
  // on the helper threads too (two roots per round): what each round does is a function of
  // the incumbent as it began, so the plan and the node count must not depend on the
  // threads, and the helpers must have done part of it.
  struct Case {
    const char* what;
    Problem problem;
  };
  const Case cases[] = {{"7 x 4 stones", scenes::stepping_stones(7, 4, 0.3, 0.2, 0.34, 0.28, 0.05)},
                        {"stairs up", scenes::stairs(4, 0.15, false)}};
  for (const Case& c : cases) {
    PlannerParams params = test_params();
    params.timeout_s = 30.0;
    const Plan first = plan_footsteps(c.problem, params);
    ASSERT_TRUE(has_plan(first)) << c.what;
    Problem next = c.problem;
    const PlannedStep& s = first.steps.front();
    (s.foot == Foot::kLeft ? next.start_left : next.start_right) = FootPose{s.p_W, s.rpy_rad.z()};
    next.first_foot = other(s.foot);  // as the executor asks while walking
    std::vector<Plan> plans;
    for (int threads : {2, 3, 2}) {
      params.threads = threads;
      plans.push_back(plan_footsteps(next, params, &first.steps));
      const Plan& plan = plans.back();
      expect_reaches_goal(next, params, plan);
      EXPECT_EQ(plan.status, PlanStatus::kOptimal) << c.what << ": " << plan.message;
      EXPECT_EQ(plan.steps.front().foot, other(s.foot)) << c.what;
      EXPECT_GT(plan.helper_nodes, 0) << c.what << ", " << threads << " threads";
      EXPECT_EQ(plan.nodes, plans.front().nodes) << c.what << ", " << threads << " threads";
      EXPECT_EQ(plan.cost, plans.front().cost) << c.what << ", " << threads << " threads";
      ASSERT_EQ(plan.steps.size(), plans.front().steps.size()) << c.what;
      for (size_t i = 0; i < plan.steps.size(); ++i) EXPECT_EQ(plan.steps[i].p_W, plans.front().steps[i].p_W) << c.what;
    }
    params.threads = 1;
    const Plan one = plan_footsteps(next, params, &first.steps);
    EXPECT_EQ(one.status, PlanStatus::kOptimal) << c.what;
    EXPECT_NEAR(one.cost, plans.front().cost, params.relative_gap * one.cost) << c.what;
  }
}

TEST(Planner, ADeadlineBeforeTheRootsAreBoundedIsNoProof) {
  // With the deadline already past when the root bounds are taken, sub-problems are left
  // unsearched: the answer must say so (timeout, or a plan that is only feasible), never
  // "optimal" or "infeasible".
  for (int threads : {1, 2}) {
    PlannerParams params = test_params();
    params.timeout_s = 1e-9;
    params.threads = threads;
    const Plan plan = plan_footsteps(scenes::stairs(4, 0.15, false), params);
    EXPECT_NE(plan.status, PlanStatus::kOptimal) << threads << " threads: " << plan.message;
    EXPECT_NE(plan.status, PlanStatus::kInfeasible) << threads << " threads: " << plan.message;
  }
}

TEST(Planner, ThreadsComeFromTheConfigAndAreChecked) {
  EXPECT_EQ(PlannerParams().threads, 2);
  EXPECT_EQ(params_from_config(foothold::Config::parse("threads: 1\n", "planner.yaml")).threads, 1);
  for (const char* bad : {"threads: 0\n", "threads: 17\n"}) {
    try {
      params_from_config(foothold::Config::parse(bad, "planner.yaml"));
      ADD_FAILURE() << bad << " was accepted";
    } catch (const foothold::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("threads"), std::string::npos) << e.what();
    }
  }
}
