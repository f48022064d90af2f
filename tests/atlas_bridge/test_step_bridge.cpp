// StepBridge's decisions, fed with hand-made robot messages on an explicit clock.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "foothold/atlas_bridge/step_bridge.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/geometry.hpp"

namespace foothold::atlas_bridge {
namespace {

constexpr int64_t kT0 = 1'000'000'000;  // utime of the first message
constexpr int64_t kMs = 1000;

PlanStep plan_step(Foot foot, double x, double y, double z = 0.0, double yaw = 0.0,
                   bool in_contact = false) {
  PlanStep s;
  s.foot = foot;
  s.X_WF = make_isometry(x, y, z, 0.0, 0.0, yaw);
  s.in_contact = in_contact;
  return s;
}

// A plan in the DRC layout: the two stance feet, then n steps forward, left first.
Plan walk_plan(int n, double stride_m, double x0 = 0.0, Foot first = Foot::kLeft, int64_t utime = 42) {
  Plan plan;
  plan.utime = utime;
  plan.steps.push_back(plan_step(Foot::kLeft, x0, 0.13, 0.0, 0.0, true));
  plan.steps.push_back(plan_step(Foot::kRight, x0, -0.13, 0.0, 0.0, true));
  Foot foot = first;
  for (int k = 0; k < n; ++k) {
    plan.steps.push_back(plan_step(foot, x0 + stride_m * (k + 1), foot == Foot::kLeft ? 0.13 : -0.13));
    foot = other(foot);
  }
  return plan;
}

class BridgeTest : public ::testing::Test {
 protected:
  BridgeTest() : bridge(options()) {
    feet.X_WL = make_isometry(0.0, 0.13, 0.0, 0.0, 0.0, 0.0);
    feet.X_WR = make_isometry(0.0, -0.13, 0.0, 0.0, 0.0, 0.0);
    bridge.on_behavior(RobotBehavior{}, now);
    bridge.on_robot_state(feet, now);
    bridge.on_feedback(fb, now);
  }
  static BridgeOptions options() {
    BridgeOptions o;
    o.swing_s = 0.6;
    o.transfer_s = 0.2;
    return o;
  }
  // Advances the clock, with a fresh robot state.
  void tick(int64_t dt_us) {
    now += dt_us;
    bridge.on_robot_state(feet, now);
    bridge.on_tick(now);
  }
  Actions feedback(RobotPhase phase, int current, int last_completed, int n_queued,
                   int64_t command_id) {
    fb.phase = phase;
    fb.current_step_index = current;
    fb.last_completed_index = last_completed;
    fb.n_queued = n_queued;
    fb.command_id = command_id;
    fb.next_step_index_needed = phase == RobotPhase::kSwing      ? current + 1
                                : phase == RobotPhase::kTransfer ? current
                                                                 : last_completed + 1;
    fb.command_rejected = false;
    return bridge.on_feedback(fb, now);
  }
  Actions accept(const Plan& plan) {
    Actions a = bridge.on_plan(plan, now);
    EXPECT_TRUE(a.step_command.has_value()) << bridge.status().detail;
    EXPECT_EQ(bridge.status().outcome, Outcome::kAccepted) << bridge.status().detail;
    return a;
  }
  void expect_rejected(const Plan& plan, Outcome outcome, const std::string& words) {
    const Actions a = bridge.on_plan(plan, now);
    EXPECT_FALSE(a.step_command.has_value());
    EXPECT_TRUE(a.status_changed);
    EXPECT_EQ(bridge.status().outcome, outcome) << bridge.status().detail;
    EXPECT_NE(bridge.status().detail.find(words), std::string::npos) << bridge.status().detail;
    EXPECT_EQ(bridge.status().last_plan_msg_utime, plan.utime);
  }

  int64_t now = kT0;
  RobotFeet feet;
  RobotFeedback fb;
  StepBridge bridge;
};

TEST_F(BridgeTest, AcceptedPlanSkipsTheStanceAndFillsInTiming) {
  const Actions a = accept(walk_plan(4, 0.25));
  ASSERT_EQ(a.step_command->size(), 4u);
  const std::vector<RobotStep>& steps = *a.step_command;
  for (int k = 0; k < 4; ++k) {
    EXPECT_EQ(steps[k].index, k);
    EXPECT_DOUBLE_EQ(steps[k].swing_s, 0.6);
    EXPECT_DOUBLE_EQ(steps[k].transfer_s, 0.2);
    EXPECT_DOUBLE_EQ(steps[k].swing_height_m, 0.10);
  }
  EXPECT_EQ(steps[0].foot, Foot::kLeft);
  EXPECT_NEAR(steps[3].X_WF.translation().x(), 1.0, 1e-12);
  EXPECT_EQ(bridge.status().execution, Execution::kExecuting);
  EXPECT_EQ(bridge.status().last_plan_start_utime, now);
  EXPECT_EQ(bridge.progress_num_steps(), 4);
  EXPECT_EQ(bridge.progress_current_step(), 0);
}

TEST_F(BridgeTest, PlanTimingIsKeptWhenGiven) {
  Plan plan = walk_plan(2, 0.25);
  plan.steps[2].swing_s = 1.5;
  plan.steps[2].transfer_s = 0.5;
  plan.steps[2].swing_height_m = 0.2;
  const Actions a = accept(plan);
  EXPECT_DOUBLE_EQ((*a.step_command)[0].swing_s, 1.5);
  EXPECT_DOUBLE_EQ((*a.step_command)[0].transfer_s, 0.5);
  EXPECT_DOUBLE_EQ((*a.step_command)[0].swing_height_m, 0.2);
  EXPECT_DOUBLE_EQ((*a.step_command)[1].swing_s, 0.6);
}

TEST_F(BridgeTest, RejectsNaN) {
  Plan plan = walk_plan(3, 0.25);
  plan.steps[3].X_WF.translation().y() = std::nan("");
  expect_rejected(plan, Outcome::kRejectedNaN, "footsteps[3]");
  plan = walk_plan(3, 0.25);
  plan.steps[4].swing_s = std::nan("");
  expect_rejected(plan, Outcome::kRejectedNaN, "NaN");
  EXPECT_EQ(bridge.status().execution, Execution::kNoPlan);
}

TEST_F(BridgeTest, RejectsStepsOutOfReach) {
  expect_rejected(walk_plan(2, 0.6), Outcome::kRejectedReach, "forward 0.6");
  Plan wide = walk_plan(2, 0.2);
  wide.steps[3].X_WF.translation().y() = -0.7;
  expect_rejected(wide, Outcome::kRejectedReach, "width");
  Plan crossed = walk_plan(1, 0.2);
  crossed.steps[2].X_WF.translation().y() = -0.1;  // left foot across the right one
  expect_rejected(crossed, Outcome::kRejectedReach, "width");
  Plan turn = walk_plan(1, 0.2);
  turn.steps[2].X_WF.linear() = rotation_from_rpy(0.0, 0.0, 1.0);
  expect_rejected(turn, Outcome::kRejectedReach, "turns");
  // A later step is checked against the step before it, not against the start.
  Plan late = walk_plan(4, 0.25);
  late.steps[5].X_WF.translation().x() = 0.75 + 0.45;  // 0.45 m past the left step before it
  expect_rejected(late, Outcome::kRejectedReach, "footsteps[5]");
}

TEST_F(BridgeTest, RejectsStepsTooHighOrLow) {
  Plan up = walk_plan(2, 0.25);
  up.steps[2].X_WF.translation().z() = 0.35;
  expect_rejected(up, Outcome::kRejectedHeight, "steps up 0.35");
  Plan down = walk_plan(2, 0.25);
  down.steps[3].X_WF.translation().z() = -0.3;
  expect_rejected(down, Outcome::kRejectedHeight, "steps down 0.3");
}

TEST_F(BridgeTest, RejectsMalformedPlans) {
  Plan empty = walk_plan(0, 0.25);
  expect_rejected(empty, Outcome::kRejectedMalformed, "no steps");
  Plan same = walk_plan(3, 0.2);
  same.steps[3].foot = Foot::kLeft;
  expect_rejected(same, Outcome::kRejectedMalformed, "alternate");
  Plan fast = walk_plan(2, 0.2);
  fast.steps[2].swing_s = 0.3;
  expect_rejected(fast, Outcome::kRejectedMalformed, "faster");
  Plan skew = walk_plan(2, 0.2);
  skew.steps[2].X_WF.linear() *= 1.5;  // what a non-unit quaternion becomes
  expect_rejected(skew, Outcome::kRejectedMalformed, "unit quaternion");
  expect_rejected(walk_plan(41, 0.05), Outcome::kRejectedMalformed, "limit of 40");
}

TEST_F(BridgeTest, RejectsWithoutFreshRobotState) {
  StepBridge fresh(options());
  const Actions a = fresh.on_plan(walk_plan(2, 0.2), now);
  EXPECT_FALSE(a.step_command);
  EXPECT_EQ(fresh.status().outcome, Outcome::kRejectedNoState);
  now += 300 * kMs;  // the robot went quiet
  expect_rejected(walk_plan(2, 0.2), Outcome::kRejectedNoState, "stale");
}

TEST_F(BridgeTest, SplicesAfterTheStepInSwing) {
  const Actions a = accept(walk_plan(6, 0.25));
  feedback(RobotPhase::kTransfer, 0, -1, 6, a.command_id);
  feedback(RobotPhase::kSwing, 0, -1, 6, a.command_id);
  feet.X_WL.translation().x() = 0.25;
  feedback(RobotPhase::kSwing, 1, 0, 5, a.command_id);  // step 1 (right, to x = 0.5) in swing

  // Starting with the right foot, which is in the air, is refused and the old plan goes on.
  expect_rejected(walk_plan(2, 0.25, 0.5, Foot::kRight), Outcome::kRejectedWrongFirstFoot,
                  "in swing (step 1)");
  EXPECT_EQ(bridge.status().execution, Execution::kExecuting);

  // A left step 0.35 m ahead of where the right foot will land (0.6 m from where the right
  // foot is now) is within reach: the check starts from the landing, not the current pose.
  Plan next;
  next.utime = 77;
  next.steps = {plan_step(Foot::kRight, 0.5, -0.13, 0.0, 0.0, true),
                plan_step(Foot::kLeft, 0.85, 0.13), plan_step(Foot::kRight, 1.1, -0.13)};
  const Actions b = accept(next);
  ASSERT_EQ(b.step_command->size(), 2u);
  EXPECT_EQ((*b.step_command)[0].index, 2);
  EXPECT_EQ((*b.step_command)[1].index, 3);
  EXPECT_GT(b.command_id, a.command_id);
  EXPECT_EQ(bridge.progress_num_steps(), 2);
}

TEST_F(BridgeTest, DuringTransferTheStepInTransferIsReplaced) {
  const Actions a = accept(walk_plan(4, 0.25));
  feedback(RobotPhase::kTransfer, 0, -1, 4, a.command_id);
  expect_rejected(walk_plan(2, 0.2, 0.0, Foot::kRight), Outcome::kRejectedWrongFirstFoot,
                  "lift the left foot");
  const Actions b = accept(walk_plan(2, 0.1));
  EXPECT_EQ((*b.step_command)[0].index, 0);
  EXPECT_EQ((*b.step_command)[0].foot, Foot::kLeft);
}

TEST_F(BridgeTest, LiftoffAnnouncesTheNextDoubleSupportOnce) {
  const Actions a = accept(walk_plan(3, 0.25));
  EXPECT_FALSE(feedback(RobotPhase::kTransfer, 0, -1, 3, a.command_id).next_double_support);
  const Actions lift = feedback(RobotPhase::kSwing, 0, -1, 3, a.command_id);
  ASSERT_TRUE(lift.next_double_support);
  const DoubleSupport& ds = *lift.next_double_support;
  EXPECT_EQ(ds.swing_step_index, 0);
  EXPECT_EQ(ds.stance_foot, Foot::kRight);
  EXPECT_NEAR(ds.X_W_stance.translation().y(), -0.13, 1e-12);
  EXPECT_NEAR(ds.X_W_landing.translation().x(), 0.25, 1e-12);
  EXPECT_FALSE(feedback(RobotPhase::kSwing, 0, -1, 3, a.command_id).next_double_support);
  const Actions next = feedback(RobotPhase::kSwing, 1, 0, 2, a.command_id);
  ASSERT_TRUE(next.next_double_support);
  EXPECT_EQ(next.next_double_support->stance_foot, Foot::kLeft);
  EXPECT_EQ(bridge.progress_current_step(), 1);
}

TEST_F(BridgeTest, FinishesWhenTheLastStepLands) {
  const Actions a = accept(walk_plan(2, 0.25));
  feedback(RobotPhase::kSwing, 1, 0, 1, a.command_id);
  EXPECT_EQ(bridge.status().execution, Execution::kExecuting);
  EXPECT_EQ(bridge.controller(), Controller::kWalking);
  const Actions done = feedback(RobotPhase::kStanding, -1, 1, 0, a.command_id);
  EXPECT_TRUE(done.status_changed);
  EXPECT_EQ(bridge.status().execution, Execution::kFinished);
  EXPECT_EQ(bridge.controller(), Controller::kStanding);
  EXPECT_EQ(bridge.progress_current_step(), 2);
}

TEST_F(BridgeTest, FeedbackBeforeTheRobotTookTheCommandDoesNotEndThePlan) {
  accept(walk_plan(2, 0.25));
  feedback(RobotPhase::kStanding, -1, -1, 0, -1);  // still the old command id
  EXPECT_EQ(bridge.status().execution, Execution::kExecuting);
}

TEST_F(BridgeTest, RobotRejectionIsReported) {
  accept(walk_plan(2, 0.25));
  fb.command_rejected = true;
  const Actions a = bridge.on_feedback(fb, now);
  EXPECT_TRUE(a.status_changed);
  EXPECT_EQ(bridge.status().outcome, Outcome::kRejectedByRobot);
  EXPECT_EQ(bridge.status().execution, Execution::kNoPlan);
}

TEST_F(BridgeTest, StaleRobotStateStopsStepping) {
  const Actions a = accept(walk_plan(4, 0.25));
  feedback(RobotPhase::kSwing, 0, -1, 4, a.command_id);
  tick(20 * kMs);
  EXPECT_FALSE(bridge.on_tick(now + 240 * kMs).behavior);  // 240 ms: still fine
  const Actions stop = bridge.on_tick(now + 260 * kMs);
  ASSERT_TRUE(stop.behavior);
  EXPECT_EQ(*stop.behavior, BehaviorRequest::kStop);
  EXPECT_EQ(bridge.status().outcome, Outcome::kStoppedStaleState);
  EXPECT_EQ(bridge.status().execution, Execution::kNoPlan);
  EXPECT_FALSE(bridge.on_tick(now + 300 * kMs).behavior);  // reported once
  // Standing still, a quiet robot is no emergency.
  StepBridge idle(options());
  idle.on_robot_state(feet, now);
  idle.on_feedback(RobotFeedback{}, now);
  EXPECT_FALSE(idle.on_tick(now + 1000 * kMs).behavior);
}

TEST_F(BridgeTest, StopWalkingStopsAtTheNextDoubleSupport) {
  const Actions a = accept(walk_plan(6, 0.25));
  feedback(RobotPhase::kSwing, 1, 0, 5, a.command_id);
  const Actions stop = bridge.on_stop(now);
  ASSERT_TRUE(stop.behavior);
  EXPECT_EQ(*stop.behavior, BehaviorRequest::kStop);
  EXPECT_EQ(bridge.status().outcome, Outcome::kStoppedByRequest);
  EXPECT_EQ(bridge.status().execution, Execution::kExecuting);  // step 1 still lands
  feedback(RobotPhase::kStanding, -1, 1, 0, a.command_id);
  EXPECT_EQ(bridge.status().execution, Execution::kNoPlan);
  EXPECT_EQ(bridge.status().outcome, Outcome::kStoppedByRequest);
  // A new plan walks again, from the next index.
  feet.X_WL.translation().x() = 0.25;
  feet.X_WR.translation().x() = 0.5;
  bridge.on_robot_state(feet, now);
  const Actions b = accept(walk_plan(2, 0.25, 0.5));
  EXPECT_EQ((*b.step_command)[0].index, 2);
}

TEST_F(BridgeTest, FallLatchesUntilReset) {
  const Actions a = accept(walk_plan(4, 0.25));
  feedback(RobotPhase::kSwing, 0, -1, 4, a.command_id);
  RobotBehavior fallen;
  fallen.fallen = true;
  fallen.fall_count = 1;
  fallen.fall_reason = "step 0 (left) has 54 % of the sole on one face";
  EXPECT_TRUE(bridge.on_behavior(fallen, now).status_changed);
  EXPECT_TRUE(bridge.fall_latched());
  EXPECT_EQ(bridge.status().outcome, Outcome::kFallen);
  EXPECT_EQ(bridge.controller(), Controller::kUnknown);
  feedback(RobotPhase::kStanding, -1, -1, 0, a.command_id);
  expect_rejected(walk_plan(2, 0.2), Outcome::kRejectedFallen, "54 %");

  const Actions reset = bridge.on_reset(now);
  ASSERT_TRUE(reset.behavior);
  EXPECT_EQ(*reset.behavior, BehaviorRequest::kReset);
  EXPECT_FALSE(bridge.fall_latched());
  bridge.on_behavior(fallen, now);  // a report sent before the robot saw the reset
  EXPECT_FALSE(bridge.fall_latched());
  bridge.on_behavior(RobotBehavior{false, 1, fallen.fall_reason}, now);
  accept(walk_plan(2, 0.2));
  fallen.fall_count = 2;
  bridge.on_behavior(fallen, now);
  EXPECT_TRUE(bridge.fall_latched());
}

TEST(StepBridge, RobotAlreadyFallenAtStartLatches) {
  StepBridge bridge(BridgeOptions{});
  RobotBehavior fallen;
  fallen.fallen = true;
  fallen.fall_count = 3;
  EXPECT_TRUE(bridge.on_behavior(fallen, kT0).status_changed);
  EXPECT_TRUE(bridge.fall_latched());
  EXPECT_NE(bridge.status().detail.find("no reason given"), std::string::npos);
}

TEST(BridgeOptions, ShippedConfigAndErrors) {
  const BridgeOptions o = load_bridge_options(Config::load(FOOTHOLD_SOURCE_DIR "/config/atlas_bridge.yaml"));
  EXPECT_DOUBLE_EQ(o.state_timeout_s, 0.25);
  EXPECT_DOUBLE_EQ(o.swing_s + o.transfer_s, 4.0);
  EXPECT_NEAR(o.limits.max_yaw_change_rad, 34.0 * M_PI / 180.0, 1e-12);
  try {
    load_bridge_options(Config::parse("limits: {max_forward_m: -1}\n", "x.yaml"));
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("limits.max_forward_m"), std::string::npos) << e.what();
  }
}

// The shipped limits nest: whatever the planner may plan (its own config, or the recovery
// widths the executor asks for when standing stuck) the bridge passes, and whatever the
// bridge passes atlas-sim can step without toppling. A lab walk stood stuck for 20 re-plans
// because the recovery widths reached 0.48 m and the bridge rejected every plan above 0.45.
TEST(BridgeOptions, ShippedLimitsNestBetweenPlannerAndRobot) {
  const std::string dir = FOOTHOLD_SOURCE_DIR "/config/";
  const StepLimits bridge = load_bridge_options(Config::load(dir + "atlas_bridge.yaml")).limits;
  const Config planner = Config::load(dir + "footstep_planner.yaml");
  const Config executor = Config::load(dir + "task_executor.yaml");
  const Config sim = Config::load(dir + "atlas_sim.yaml");
  const double planner_yaw = planner.get<double>("yaw_outward_rad", 0.0);
  const double recovery_min = executor.get<double>("planning.recovery_min_step_width_m", 0.0);
  const double recovery_max = executor.get<double>("planning.recovery_max_step_width_m", 1.0);

  EXPECT_LE(planner.get<double>("max_forward_m", 1.0), bridge.max_forward_m);
  EXPECT_LE(planner.get<double>("max_backward_m", 1.0), bridge.max_backward_m);
  EXPECT_GE(planner.get<double>("min_width_m", 0.0), bridge.min_width_m);
  EXPECT_LE(planner.get<double>("max_width_m", 1.0), bridge.max_width_m);
  EXPECT_LE(planner.get<double>("max_step_up_m", 1.0), bridge.max_step_up_m);
  EXPECT_LE(planner.get<double>("max_step_down_m", 1.0), bridge.max_step_down_m);
  EXPECT_LE(planner_yaw, bridge.max_yaw_change_rad);
  EXPECT_GE(recovery_min, bridge.min_width_m);
  EXPECT_LE(recovery_max, bridge.max_width_m);
  EXPECT_GE(executor.get<double>("planning.recovery_max_forward_step_m", 0.0), planner.get<double>("max_forward_m", 1.0));
  EXPECT_LE(executor.get<double>("planning.recovery_max_forward_step_m", 1.0), bridge.max_forward_m);
  EXPECT_LE(executor.get<double>("planning.max_step_dz_m", 1.0), bridge.max_step_up_m);

  EXPECT_LE(bridge.max_forward_m, sim.get<double>("reach.max_forward_m", 0.0));
  EXPECT_LE(bridge.max_backward_m, sim.get<double>("reach.max_backward_m", 0.0));
  EXPECT_GE(bridge.min_width_m, sim.get<double>("reach.min_width_m", 1.0));
  EXPECT_LE(bridge.max_width_m, sim.get<double>("reach.max_width_m", 0.0));
  EXPECT_LE(bridge.max_step_up_m, sim.get<double>("reach.max_step_up_m", 0.0));
  EXPECT_LE(bridge.max_step_down_m, sim.get<double>("reach.max_step_down_m", 0.0));
  EXPECT_LE(bridge.max_yaw_change_rad, sim.get<double>("reach.max_yaw_change_deg", 0.0) * M_PI / 180.0);
}

}  // namespace
}  // namespace foothold::atlas_bridge
