#include <gtest/gtest.h>

#include <string>

#include "fake_stack.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/task_executor/continuous_walking.hpp"

namespace foothold::task_executor {
namespace {

using testing::FakeStack;

Stance stance_at(double x) {
  Stance s;
  s.left_W = make_isometry(x, 0.13, 0, 0, 0, 0);
  s.right_W = make_isometry(x, -0.13, 0, 0, 0, 0);
  return s;
}

foothold::planar_region_list_t flat_ground() {
  foothold::planar_region_list_t list{};
  foothold::planar_region_t r{};
  r.normal[2] = 1.0;
  r.n_hull = 4;
  r.hull = {{-1, -2, 0}, {5, -2, 0}, {5, 2, 0}, {-1, 2, 0}};
  list.regions = {r};
  list.n_regions = 1;
  return list;
}

PlanReply two_step_plan(double x, bool first_right) {
  PlanReply reply{};
  reply.status.status = foothold::footstep_plan_status_t::STATUS_OPTIMAL;
  reply.status.num_steps = 2;
  for (int i = 0; i < 2; ++i) {
    const bool right = (i == 0) == first_right;
    drc::footstep_t s{};
    s.pos = to_position_3d(make_isometry(x + 0.25 * (i + 1), right ? -0.13 : 0.13, 0, 0, 0, 0));
    s.is_right_foot = right;
    reply.plan.footsteps.push_back(s);
  }
  reply.plan.num_steps = 2;
  return reply;
}

// Walking options that plan with the recovery widths after `failures` failed re-plans.
WalkingOptions recovering_after(int failures) {
  WalkingOptions walking;
  walking.recovery_after_failures = failures;
  return walking;
}

// A walk to x = 3 started with the robot standing at 0.
void start_standing(ContinuousWalkTask& task, FakeStack& stack) {
  task.start(stack);
  stack.event = StanceEvent{stack.now, stance_at(0.0), true, false, -1, 0.0};
}

PlanReply infeasible(const std::string& message) {
  PlanReply reply{};
  reply.status.status = foothold::footstep_plan_status_t::STATUS_INFEASIBLE;
  reply.status.message = message;
  return reply;
}

void tick(ContinuousWalkTask& task, FakeStack& stack, int n = 1) {
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(task.tick(stack).kind, TaskResult::Kind::kRunning);
    stack.now += 10'000;
  }
}

// Standing at 0 on flat ground: the walk starts, and flat ground answers its first request
// for regions, so it asks for its first plan.
void request_first_plan(ContinuousWalkTask& task, FakeStack& stack) {
  task.start(stack);
  stack.event = StanceEvent{stack.now, stance_at(0.0), true, false, -1, 0.0};
  tick(task, stack);
  stack.regions_by_id[1] = flat_ground();
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 1u);
}

// ... and the first plan (left to 0.25, right to 0.5) committed.
void commit_first_plan(ContinuousWalkTask& task, FakeStack& stack) {
  request_first_plan(task, stack);
  if (::testing::Test::HasFatalFailure()) return;
  EXPECT_TRUE(stack.prepared.empty()) << "nothing to prepare before a plan is committed";
  stack.replies[stack.plan_requests[0].utime] = two_step_plan(0.0, false);
  tick(task, stack);
  ASSERT_EQ(stack.committed.size(), 1u);
}

// A step of the committed plan lifts off while the bridge expects the left foot at 0.25 beside
// the right at 0: step 0 with the left foot swinging there, or step 1 with the right foot
// swinging after the left landed there.
Stance lifts_off(ContinuousWalkTask& task, FakeStack& stack, bool right_swings, int step) {
  drc::plan_status_t executing{};
  executing.execution_status = drc::plan_status_t::EXECUTING;
  stack.status = executing;
  Stance expected = stance_at(0.0);
  expected.left_W = make_isometry(0.25, 0.13, 0, 0, 0, 0);
  stack.event = StanceEvent{stack.now, expected, false, right_swings, step, 3.0};
  tick(task, stack);
  return expected;
}

// Its first step lifts off: the left foot swings to 0.25.
Stance left_lifts_off(ContinuousWalkTask& task, FakeStack& stack) { return lifts_off(task, stack, false, 0); }

TEST(ContinuousWalking, ReplansAtLiftoffAndLetsTheQueuedPlanRunWhenLate) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  task.start(stack);
  tick(task, stack);  // nothing known about the robot yet
  EXPECT_EQ(stack.segmentation_requests, 0);

  // Standing at the start: the first plan.
  stack.event = StanceEvent{stack.now, stance_at(0.0), true, false, -1, 0.0};
  tick(task, stack);
  ASSERT_EQ(stack.segmentation_requests, 1);
  stack.regions_by_id[1] = flat_ground();
  const int64_t regions_utime = stack.now;
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 1u);
  const auto& request = stack.plan_requests[0];
  EXPECT_EQ(request.params.leading_foot, drc::footstep_plan_params_t::LEAD_AUTO);
  // Standing, the planner's deadline starts with the request (nothing is in swing).
  EXPECT_EQ(request.utime, regions_utime);
  EXPECT_NEAR(request.goal_pos.translation.x, 1.0, 1e-9);  // the carrot, 1 m ahead
  stack.replies[request.utime] = two_step_plan(0.0, false);
  tick(task, stack);
  ASSERT_EQ(stack.committed.size(), 1u);
  ASSERT_EQ(stack.latencies.size(), 1u);
  EXPECT_EQ(stack.latencies[0].outcome, foothold::replan_latency_t::OUTCOME_COMMITTED);
  EXPECT_GT(stack.latencies[0].commit_utime, stack.latencies[0].liftoff_utime);

  // Lift-off of the right foot (0.6 s swing): the re-plan must lead with the left foot.
  drc::plan_status_t executing{};
  executing.execution_status = drc::plan_status_t::EXECUTING;
  stack.status = executing;
  stack.event = StanceEvent{stack.now, stance_at(0.25), false, true, 1, 0.6};
  const int64_t liftoff_utime = stack.now;
  tick(task, stack);
  ASSERT_EQ(stack.segmentation_requests, 2);
  stack.regions_by_id[2] = flat_ground();
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 2u);
  EXPECT_EQ(stack.plan_requests[1].params.leading_foot, drc::footstep_plan_params_t::LEAD_LEFT);
  // At lift-off it starts when the re-plan asked for regions: what segmentation took comes
  // off the planner's time (request.budget_s).
  EXPECT_EQ(stack.plan_requests[1].utime, liftoff_utime);
  // The planner answers with a plan for the wrong foot: rejected, nothing committed.
  stack.replies[stack.plan_requests[1].utime] = two_step_plan(0.25, true);
  tick(task, stack);
  EXPECT_EQ(stack.committed.size(), 1u);
  EXPECT_EQ(stack.latencies.back().outcome, foothold::replan_latency_t::OUTCOME_INVALID_PLAN);

  // Next lift-off: the planner never answers before the foot lands: a missed re-plan, and
  // the queued plan is left to run.
  stack.event = StanceEvent{stack.now, stance_at(0.5), false, false, 2, 0.6};
  tick(task, stack);
  stack.regions_by_id[3] = flat_ground();
  tick(task, stack, 70);  // 0.7 s
  EXPECT_EQ(stack.committed.size(), 1u);
  EXPECT_EQ(stack.latencies.back().outcome, foothold::replan_latency_t::OUTCOME_MISSED_DEADLINE);
  EXPECT_EQ(task.missed_replans(), 1);

  // Standing at the goal with the plan finished: done.
  drc::plan_status_t finished{};
  finished.execution_status = drc::plan_status_t::FINISHED;
  stack.status = finished;
  stack.event = StanceEvent{stack.now, stance_at(2.9), true, false, -1, 0.0};
  const TaskResult result = task.tick(stack);
  EXPECT_EQ(result.kind, TaskResult::Kind::kSucceeded) << result.message;
  EXPECT_EQ(task.stats().total.size(), 1u);
  // The first plan was from a standstill, the others at lift-off.
  ASSERT_EQ(stack.moments.size(), 3u);
  EXPECT_EQ(stack.moments[0], Stack::Moment::kStandstill);
  EXPECT_EQ(stack.moments[1], Stack::Moment::kWalking);
  EXPECT_EQ(stack.moments[2], Stack::Moment::kWalking);
}

TEST(ContinuousWalking, TheRegionAFootWasPlannedOnGoesWithTheNextRequest) {
  // The legs hide the ground around the feet; the region each foothold was planned on is
  // offered again once the foot stands there.
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  request_first_plan(task, stack);
  if (HasFatalFailure()) return;
  const size_t first_count = stack.plan_requests[0].iris_regions.size();  // the ground and the two soles
  PlanReply reply = two_step_plan(0.0, false);  // left to 0.25, right to 0.5
  reply.plan.iris_regions = stack.plan_requests[0].iris_regions;
  reply.plan.num_iris_regions = static_cast<int32_t>(reply.plan.iris_regions.size());
  reply.plan.iris_region_assignments = {0, 0};
  reply.plan.iris_regions[0].seed_pose.translation.z = 0.125;  // tell it apart from the new ground
  stack.replies[stack.plan_requests[0].utime] = reply;
  tick(task, stack);
  ASSERT_EQ(stack.committed.size(), 1u);

  // The left foot has landed at 0.25 and the right one swings to 0.5: the next request
  // carries the region the left foothold was planned on, and nothing for the right foot
  // still on its start sole.
  lifts_off(task, stack, /*right_swings=*/true, /*step=*/1);
  stack.regions_by_id[2] = flat_ground();
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 2u);
  const auto& second = stack.plan_requests[1].iris_regions;
  ASSERT_EQ(second.size(), first_count + 1);
  EXPECT_NEAR(second.back().seed_pose.translation.z, 0.125, 1e-9);
}

// Segmentation gets the stance of the next re-plan when a plan is committed, a step before
// that re-plan asks for regions: exactly the stance it will ask them for.
TEST(ContinuousWalking, EachCommitPreparesTheStanceOfTheNextLiftoff) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  commit_first_plan(task, stack);
  ASSERT_EQ(stack.prepared.size(), 1u) << "one PREPARE per commit";

  // The left foot lifts off: its re-plan asks for the stance prepared.
  Stance expected = left_lifts_off(task, stack);
  ASSERT_EQ(stack.requested.size(), 2u);
  EXPECT_TRUE(stack.requested[1].isApprox(stack.prepared[0], 1e-9))
      << "prepared at " << stack.prepared[0].translation().transpose() << ", asked at "
      << stack.requested[1].translation().transpose();
  EXPECT_NEAR(stack.prepared[0].translation().x(), 0.125, 1e-9);

  // Its re-plan leads with the right foot, to 0.5: the next lift-off's stance is prepared.
  stack.regions_by_id[2] = flat_ground();
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 2u);
  PlanReply second = two_step_plan(0.25, true);
  second.plan.footsteps[0].pos = to_position_3d(make_isometry(0.5, -0.13, 0, 0, 0, 0.1));
  stack.replies[stack.plan_requests[1].utime] = second;
  tick(task, stack);
  ASSERT_EQ(stack.committed.size(), 2u);
  ASSERT_EQ(stack.prepared.size(), 2u);
  expected.right_W = make_isometry(0.5, -0.13, 0, 0, 0, 0.1);
  EXPECT_TRUE(stack.prepared[1].isApprox(expected.frame_W(), 1e-9));
  EXPECT_NEAR(yaw_of(stack.prepared[1].linear()), 0.05, 1e-6) << "the mean heading of the feet";
  EXPECT_EQ(stack.prepared_for_utime[1], 0) << "one lift-off says nothing about the step period";

  // The right foot lifts off 0.8 s after the left: the next lift-off is expected 0.8 s on.
  const int64_t left_liftoff = stack.event->utime;
  stack.now = left_liftoff + 800'000;
  stack.event = StanceEvent{stack.now, expected, false, true, 1, 0.6};
  tick(task, stack);
  stack.regions_by_id[3] = foothold::planar_region_list_t{};  // this re-plan fails
  tick(task, stack);
  ASSERT_EQ(stack.prepared.size(), 3u);
  EXPECT_EQ(stack.prepared_for_utime[2], left_liftoff + 1'600'000);
}

// A re-plan that commits nothing leaves the robot on the queued plan: its next step's
// stance is prepared all the same. A lift-off the queued plan does not explain (a plan sent
// from elsewhere) ends the predictions.
TEST(ContinuousWalking, AFailedReplanPreparesTheQueuedPlansNextStance) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  commit_first_plan(task, stack);
  ASSERT_EQ(stack.prepared.size(), 1u);

  const Stance expected = left_lifts_off(task, stack);
  stack.regions_by_id[2] = flat_ground();
  tick(task, stack);
  stack.replies[stack.plan_requests[1].utime] = two_step_plan(0.25, false);  // the wrong foot: rejected
  tick(task, stack);
  ASSERT_EQ(stack.committed.size(), 1u);
  ASSERT_EQ(stack.prepared.size(), 2u);
  Stance after = expected;
  after.right_W = make_isometry(0.5, -0.13, 0, 0, 0, 0);
  EXPECT_TRUE(stack.prepared[1].isApprox(after.frame_W(), 1e-9))
      << "prepared at " << stack.prepared[1].translation().transpose();

  // The right foot lifts off toward a place the queued plan never had.
  Stance elsewhere = expected;
  elsewhere.right_W = make_isometry(0.45, -0.2, 0, 0, 0, 0);
  stack.event = StanceEvent{stack.now, elsewhere, false, true, 1, 3.0};
  tick(task, stack);
  stack.regions_by_id[3] = foothold::planar_region_list_t{};  // and this re-plan fails too
  tick(task, stack);
  EXPECT_EQ(stack.prepared.size(), 2u) << "prepared a stance the robot is not walking to";
}

TEST(ContinuousWalking, NoRegionsMeansNoCommitAndARetryWhileStanding) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  task.start(stack);
  stack.event = StanceEvent{stack.now, stance_at(0.0), true, false, -1, 0.0};
  tick(task, stack);
  stack.regions_by_id[1] = foothold::planar_region_list_t{};  // segmentation found nothing
  tick(task, stack);
  EXPECT_TRUE(stack.plan_requests.empty());
  EXPECT_EQ(stack.latencies.back().outcome, foothold::replan_latency_t::OUTCOME_NO_REGIONS);
  tick(task, stack, 60);  // 0.6 s later it tries again
  EXPECT_EQ(stack.segmentation_requests, 2);
}

// Stepping in place, each landing a few millimetres on (the stereo stairs' feet before they
// crept off a tread): after max_replans_without_progress re-plans that bring the stance no
// progress_m nearer the goal the walk fails, saying why; a walk that advances goes on.
TEST(ContinuousWalking, SteppingInPlaceEndsTheWalkWhenItMakesNoProgress) {
  for (const double advance_m : {0.004, 0.06}) {
    SCOPED_TRACE(advance_m);
    FakeStack stack;
    WalkingOptions walking;
    walking.max_replans_without_progress = 5;
    ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, walking);
    task.start(stack);
    TaskResult result;
    for (int k = 0; k < 7 && result.kind == TaskResult::Kind::kRunning; ++k) {
      stack.event = StanceEvent{stack.now, stance_at(advance_m * k), false, k % 2 == 1, k, 3.0};
      result = task.tick(stack);  // the lift-off: a re-plan
      stack.now += 10'000;
      stack.regions_by_id[stack.segmentation_requests] = foothold::planar_region_list_t{};
      if (result.kind == TaskResult::Kind::kRunning) result = task.tick(stack);  // nothing seen: the queue goes on
      stack.now += 10'000;
    }
    if (advance_m < 0.05) {
      EXPECT_EQ(result.kind, TaskResult::Kind::kFailed);
      EXPECT_NE(result.message.find("no progress: 5 re-plans"), std::string::npos) << result.message;
      EXPECT_EQ(stack.segmentation_requests, 6) << "it stopped late or early";
    } else {
      EXPECT_EQ(result.kind, TaskResult::Kind::kRunning) << result.message;
    }
  }
}

// A plan whose stance ends where the robot stands (steps in place, the last one 3.6 cm on:
// a fast lab walk shuffled on a tilted block that way) is not committed: standing, it counts
// as a failed re-plan, so the recovery widths come after a few of them.
TEST(ContinuousWalking, PlansThatGoNowhereAreNotCommitted) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, recovering_after(2));
  start_standing(task, stack);
  PlanReply shuffle = infeasible("goal not reached");
  for (int i = 0; i < 4; ++i) {
    const bool right = i % 2 == 0;
    drc::footstep_t s{};
    s.pos = to_position_3d(make_isometry(i == 3 ? 0.036 : 0.01 * (i % 2), right ? -0.13 : 0.125, 0, 0, 0, 0.02));
    s.is_right_foot = right;
    shuffle.plan.footsteps.push_back(s);
  }
  shuffle.plan.num_steps = 4;
  auto answer = [&](const PlanReply& reply, int wait_ticks) {
    tick(task, stack, wait_ticks);
    stack.regions_by_id[stack.segmentation_requests] = flat_ground();
    tick(task, stack);
    stack.replies[stack.plan_requests.back().utime] = reply;
    tick(task, stack);
  };
  for (int attempt = 0; attempt < 3; ++attempt) {
    SCOPED_TRACE(attempt);
    answer(shuffle, attempt == 0 ? 1 : 60);
    ASSERT_EQ(stack.plan_requests.size(), static_cast<size_t>(attempt + 1));
    EXPECT_NEAR(stack.plan_requests.back().params.max_step_width, attempt >= 2 ? 0.47 : 0.38, 1e-6);
    EXPECT_TRUE(stack.committed.empty()) << "a plan going nowhere was committed";
  }
  // Turning on the spot goes somewhere.
  PlanReply turn = shuffle;
  for (int i = 2; i < 4; ++i)
    turn.plan.footsteps[i].pos = to_position_3d(make_isometry(0.0, i == 2 ? -0.13 : 0.13, 0, 0, 0, 0.3));
  answer(turn, 60);
  EXPECT_EQ(stack.committed.size(), 1u);
}

// Standing where no plan fits the nominal step widths (one foot 0.34 m ahead beside a
// crack on the lab course): after recovery_after_failures failed re-plans in a row the
// requests ask for more of the legs' reach; a committed plan brings the nominal widths back.
TEST(ContinuousWalking, StandingStuckPlansWithTheRecoveryStepLimits) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, recovering_after(3));
  start_standing(task, stack);
  const PlanReply no_plan = infeasible("no plan reaches any region within the step limits");
  for (int attempt = 0; attempt < 6; ++attempt) {
    SCOPED_TRACE(attempt);
    tick(task, stack, attempt == 0 ? 1 : 60);  // standing: a retry every 0.5 s
    stack.regions_by_id[stack.segmentation_requests] = flat_ground();
    tick(task, stack);
    ASSERT_EQ(stack.plan_requests.size(), static_cast<size_t>(attempt + 1));
    const auto& params = stack.plan_requests.back().params;
    const bool recovering = attempt >= 3;
    EXPECT_NEAR(params.min_step_width, recovering ? 0.16 : 0.18, 1e-6);
    EXPECT_NEAR(params.max_step_width, recovering ? 0.47 : 0.38, 1e-6);
    EXPECT_NEAR(params.max_forward_step, recovering ? 0.38 : 0.35, 1e-6);
    stack.replies[stack.plan_requests.back().utime] = attempt < 5 ? no_plan : two_step_plan(0.0, false);
    tick(task, stack);
  }
  ASSERT_EQ(stack.committed.size(), 1u);
  left_lifts_off(task, stack);
  stack.regions_by_id[stack.segmentation_requests] = flat_ground();
  tick(task, stack);
  ASSERT_EQ(stack.plan_requests.size(), 7u);
  EXPECT_NEAR(stack.plan_requests.back().params.max_step_width, 0.38, 1e-6) << "walking again: nominal widths";
  EXPECT_NEAR(stack.plan_requests.back().params.max_forward_step, 0.35, 1e-6) << "walking again: nominal reach";
}

TEST(ContinuousWalking, AFallEndsTheWalkWithItsReason) {
  FakeStack stack;
  ContinuousWalkTask task("walk", {3.0, 0.0}, 0.3, PlanningOptions{}, WalkingOptions{});
  task.start(stack);
  stack.event = StanceEvent{stack.now, stance_at(0.0), true, false, -1, 0.0};
  tick(task, stack);
  stack.fall = "step 3 (left) has 40 % of the sole on one face < 90 %";
  const TaskResult result = task.tick(stack);
  EXPECT_EQ(result.kind, TaskResult::Kind::kFailed);
  EXPECT_NE(result.message.find("the robot fell: step 3 (left)"), std::string::npos) << result.message;
}

}  // namespace
}  // namespace foothold::task_executor
