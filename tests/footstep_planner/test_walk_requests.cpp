// Plan requests recorded in a DRC LIDAR walk (data/walk_lidar, see its README), re-planned
// as the service plans them: config/footstep_planner.yaml, 6 steps, the request's first
// foot. These are the requests where the service sat at its 150 ms deadline with a gap of
// 99 %: a goal the crease and edge margins leave on no region, where the relaxation let the
// last two feet stand at the goal anywhere in the hull of their candidate regions. The
// budgets are node counts, not wall times (the bench measures the time).
#include "foothold/common/config.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <string>

using namespace foothold::footstep_planner;

namespace {

const std::string kData = std::string(FOOTHOLD_SOURCE_DIR) + "/tests/footstep_planner/data/walk_lidar/";

PlannerParams walk_params() {
  PlannerParams p = params_from_config(foothold::Config::load(std::string(FOOTHOLD_SOURCE_DIR) + "/config/footstep_planner.yaml"));
  p.max_steps = 6;
  p.timeout_s = 60.0;  // never reached: the node budgets below are what is asserted
  return p;
}

Problem load(const std::string& name) {
  const PlannerParams params = walk_params();
  Problem p;
  p.regions = read_regions(kData + name + "/regions.json", params.nominal_width_m).regions;
  read_start(kData + name + "/start.json", &p.start_left, &p.start_right, &p.first_foot);
  p.goal = read_goal(kData + name + "/goal.json");
  return p;
}

void expect_proven_within(const std::string& name, long node_budget) {
  const Problem problem = load(name);
  const PlannerParams params = walk_params();
  ASSERT_TRUE(problem.first_foot.has_value()) << name << ": the live request named its first foot";
  const Plan plan = plan_footsteps(problem, params);
  ASSERT_EQ(plan.status, PlanStatus::kOptimal) << name << ": " << plan.message;
  EXPECT_LE(plan.gap, params.relative_gap) << name;
  EXPECT_LE(plan.nodes, node_budget) << name;
  ASSERT_FALSE(plan.steps.empty());
  EXPECT_EQ(plan.steps.front().foot, *problem.first_foot) << name;
  EXPECT_EQ(validate_plan(problem, params, plan.steps), "") << name;
  EXPECT_EQ(independent_check(problem, params, plan.steps), "") << name;
}

}  // namespace

// The carrot 0.2 m past the end of the ramp onto the peak pallet, in the gap its crease cut
// leaves: the best plan stops at the ramp's end (3 steps, cost 94.30, proven by the code
// before the goal bound in 17 357 nodes). Proven with it in about 1 600, since the ninth
// pass's sole corners and region-first branching in about 1 000.
TEST(WalkRequests, GoalPastTheRampsEndIsProvenWithinANodeBudget) { expect_proven_within("request_07", 1400); }

// The carrot on the peak's ridge band (no region under the stance centre, one foot on each
// half reachable): 6 steps, cost 95.01, proven before the goal bound in 6 310 nodes, with it
// in 1 573; now, its many candidate regions branched on before their sectors, in about 1 050.
TEST(WalkRequests, GoalOnThePeaksRidgeIsProvenWithinANodeBudget) { expect_proven_within("request_11", 1300); }

// Before the ramp (goal on no region after the margins): 8 927 nodes before, about 580, now
// about 550.
TEST(WalkRequests, GoalBeforeTheRampIsProvenWithinANodeBudget) { expect_proven_within("request_03", 800); }

// The last request (goal reachable, optimum 0.888): its flat regions' height changes are
// bounded over the sequences of regions the open steps can use: 794 nodes before, about 460;
// with the sole corners of steps whose sector is open (ninth pass) about 35.
TEST(WalkRequests, LastRequestIsProvenWithinANodeBudget) { expect_proven_within("request_26", 120); }

// A carrot on a region the stance cannot be centred on (optimum 20.66): 2 144 nodes before,
// about 1 350, since the ninth pass about 680.
TEST(WalkRequests, GoalOffTheStanceCentreIsProvenWithinANodeBudget) { expect_proven_within("request_20", 950); }

// Two requests of a 0.8 s-step LIDAR walk over the DRC course (session 10), both typical
// of that walk: the service's 150 ms deadline ended half its re-plans `feasible` (gap 12 %
// and 26 % here) with a plan that was already the optimum. Goal on no walkable region
// (carrot past the mapped ground): 5 261 nodes, 3 595 with the sole corners of steps whose
// sector is open; the right goal foot beside a region's edge: 9 259, then 7 717. The budgets
// leave about a third for the search to take other paths.
TEST(WalkRequests, FastDrcCarrotOnNoRegionIsProvenWithinANodeBudget) { expect_proven_within("fast_drc_15", 4800); }
TEST(WalkRequests, FastDrcGoalFootBesideAnEdgeIsProvenWithinANodeBudget) { expect_proven_within("fast_drc_25", 10000); }

// Each step budget's plans include the smaller budgets' plans, so the optimum can only fall
// as the budget grows; each budget prunes with bounds of its own, so this also checks that
// they agree (Bonmin cannot prove these 13-30 region requests within a minute; the same
// bound on small scenes is checked against it in test_footstep_planner_bonmin).
TEST(WalkRequests, MoreStepsNeverCostMore) {
  const Problem problem = load("request_26");
  PlannerParams params = walk_params();
  double previous = 1e300;
  for (int steps = 4; steps <= 6; ++steps) {
    params.max_steps = steps;
    const Plan plan = plan_footsteps(problem, params);
    ASSERT_EQ(plan.status, PlanStatus::kOptimal) << steps << " steps: " << plan.message;
    EXPECT_LE(plan.cost, previous * (1.0 + params.relative_gap)) << steps << " steps";
    previous = plan.cost;
  }
}

TEST(WalkRequests, StartFileNamesABadFirstFoot) {
  const std::string path = testing::TempDir() + "/start_bad_first_foot.json";
  {
    std::ofstream out(path);
    out << R"({"left":[0,0.13,0,0],"right":[0,-0.13,0,0],"first_foot":"middle"})";
  }
  FootPose left, right;
  std::optional<Foot> first;
  try {
    read_start(path, &left, &right, &first);
    FAIL() << "accepted first_foot \"middle\"";
  } catch (const foothold::InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("first_foot"), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
}
