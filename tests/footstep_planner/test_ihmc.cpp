// Every IHMC planning set (../shared/data/ihmc) with the Atlas defaults and 40 steps. Plans
// longer than one window are chained along a region corridor. IHMC built the sets for its
// own robot; with Atlas' limits, whole-foot containment and the planner's conservative
// model not every goal is reached yet (services/footstep_planner/README.md has the details):
//  - partial_gaps: the slab tops are 0.10 m wide, narrower than the 0.15 m sole, and no
//    two of them are coplanar, so no region holds a foot: provably unreachable.
//  - simple_gaps: 0.21 m gaps need a side step of 0.36 m (max width 0.38 m); the model
//    loses 1–2 cm of reach to the yaw chords, so it finds no crossing.
//  - stepping_stones, step_after_pitch_up, eod_cinders: the chained windows walk into
//    stances from which their search finds no way on within its time slice.
//  - jersey_barriers_55cm: the goal lies 0.13 m inside the ground cut out under a barrier
//    (its raised faces plus the obstacle margin), so it is approached, not reached.
// So each set must give a valid plan or an explicit infeasible / timeout status with a
// reason (and only valid steps, making progress); the sets the planner finishes are
// checked separately.
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

using namespace foothold::footstep_planner;

namespace {

Problem load(const std::string& set, const PlannerParams& params) {
  const RegionsFile f = read_regions(std::string(FOOTHOLD_TEST_DATA_DIR) + "/ihmc/" + set + ".json", params.nominal_width_m);
  Problem p;
  p.regions = f.regions;
  p.start_left = f.start_left.value();
  p.start_right = f.start_right.value();
  p.goal = f.goal.value();
  return p;
}

PlannerParams ihmc_params() {
  PlannerParams p;
  p.max_steps = 40;
  p.timeout_s = 2.0;
  return p;
}

class IhmcSet : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(IhmcSet, ValidPlanOrAnExplicitStatus) {
  const PlannerParams params = ihmc_params();
  const Problem p = load(GetParam(), params);
  const Plan plan = plan_footsteps(p, params);
  const double start_miss = goal_miss_m(p, {});
  const double miss = goal_miss_m(p, plan.steps);
  std::printf("%s: %s, %zu steps, %.0f ms, %ld nodes, goal %.2f m -> %.2f m; %s\n", GetParam(),
              status_name(plan.status), plan.steps.size(), plan.solve_ms, plan.nodes, start_miss, miss,
              plan.message.c_str());
  // Whatever the outcome, every step handed out is walkable.
  EXPECT_EQ(independent_check(p, params, plan.steps), "");
  EXPECT_EQ(validate_plan(p, params, plan.steps), "");
  const bool goal_off_regions = plan.message.find("goal is on no walkable region") != std::string::npos;
  if (goal_off_regions) {
    // Approached as closely as the regions allow (jersey_barriers' goal lies on no free
    // piece of ground once the regions are preprocessed).
    ASSERT_FALSE(plan.steps.empty());
    EXPECT_LT(miss, start_miss);
  } else if (plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible) {
    EXPECT_LT(miss, params.goal_tolerance_m);
  } else {
    // Not reached: the status says so, with the reason, and any partial plan is progress.
    EXPECT_NE(plan.message.find("goal not reach"), std::string::npos) << plan.message;
    if (!plan.steps.empty()) {
      EXPECT_LT(miss, start_miss);
    }
  }
  EXPECT_LE(plan.solve_ms, 1000 * params.timeout_s + 500);
}

INSTANTIATE_TEST_SUITE_P(AllSets, IhmcSet,
                         ::testing::Values("eod_cinders", "jersey_barriers_55cm", "partial_gaps", "simple_gaps",
                                           "staircase", "step_after_pitch_up", "step_ups_and_downs",
                                           "stepping_stones"));

TEST(Ihmc, StaircaseAndStepUpsReachTheGoalWithinTwoSeconds) {
  const PlannerParams params = ihmc_params();
  for (const char* set : {"staircase", "step_ups_and_downs"}) {
    const Problem p = load(set, params);
    const Plan plan = plan_footsteps(p, params);
    EXPECT_TRUE(plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible)
        << set << ": " << status_name(plan.status) << " " << plan.message;
    EXPECT_EQ(independent_check(p, params, plan.steps), "") << set;
    EXPECT_LT(goal_miss_m(p, plan.steps), params.goal_tolerance_m) << set;
    // The 2 s deadline is checked between nodes; the slack keeps a loaded machine from failing it.
    EXPECT_LE(plan.solve_ms, 2500.0) << set;
  }
}
