// atlas-sim's stepping controller on constructed courses, driven by an explicit clock.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "foothold/atlas_sim/stepping_sim.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/terrain_course.hpp"

namespace foothold::atlas_sim {
namespace {

using Type = StepEvent::Type;

// A course starting at the origin heading +x; the left foot starts at (0, 0.13), the right
// at (0, -0.13).
std::unique_ptr<terrain::World> make_world(const std::string& boxes_yaml) {
  const std::string yaml = "name: test\nground_z: 0.0\nboxes:\n" +
                           (boxes_yaml.empty() ? std::string("  []\n") : boxes_yaml) +
                           "start: [0, 0, 0]\ngoal: [3, 0]\n";
  return std::make_unique<terrain::World>(terrain::parse_course(yaml, "test.yaml"));
}

SimOptions fast_options() {
  SimOptions o;
  o.default_swing_s = 0.6;
  o.default_transfer_s = 0.2;
  return o;
}

StepTarget step_at(int index, Foot foot, double x, double y, double z = 0.0, double yaw = 0.0) {
  StepTarget t;
  t.index = index;
  t.foot = foot;
  t.X_WF = make_isometry(x, y, z, 0.0, 0.0, yaw);
  return t;
}

// Alternating steps walking forward from the start stance, left foot first.
std::vector<StepTarget> walk_forward(int first_index, int n, double stride_m, double x0 = 0.0) {
  std::vector<StepTarget> steps;
  for (int k = 0; k < n; ++k) {
    const int index = first_index + k;
    const Foot foot = index % 2 == 0 ? Foot::kLeft : Foot::kRight;
    steps.push_back(step_at(index, foot, x0 + stride_m * (k + 1), foot == Foot::kLeft ? 0.13 : -0.13));
  }
  return steps;
}

// Runs the simulation for duration_s in 5 ms ticks, collecting events.
std::vector<StepEvent> run_for(SteppingSim* sim, double duration_s, double dt_s = 0.005) {
  std::vector<StepEvent> events;
  const int n = static_cast<int>(std::lround(duration_s / dt_s));
  for (int i = 0; i < n; ++i) {
    sim->step(dt_s);
    for (StepEvent& e : sim->take_events()) events.push_back(std::move(e));
  }
  return events;
}

// Runs until the first event of `type` (or the time limit); returns its time or -1.
double run_until(SteppingSim* sim, Type type, int step_index, double limit_s) {
  const double t_end = sim->time_s() + limit_s;
  while (sim->time_s() < t_end) {
    sim->step(0.005);
    for (const StepEvent& e : sim->take_events()) {
      if (e.type == type && e.step_index == step_index) return e.time_s;
    }
  }
  return -1.0;
}

TEST(SteppingSim, StartsStandingOnTheStartStance) {
  auto world = make_world("");
  SteppingSim sim(*world, SimOptions{});
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().y(), 0.13, 1e-9);
  EXPECT_NEAR(sim.true_foot(Foot::kRight).translation().y(), -0.13, 1e-9);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().z(), 0.0, 1e-9);
  EXPECT_EQ(sim.feedback().phase, Phase::kStanding);
  EXPECT_EQ(sim.feedback().next_step_index_needed, 0);
  EXPECT_NEAR(sim.state().X_WP.translation().z(), 0.85, 1e-9);
}

TEST(SteppingSim, StartStanceSettlesOnABoxTop) {
  auto world = make_world("  - {center: [0, 0, 0.07], size: [1.0, 1.0, 0.14]}\n");
  SteppingSim sim(*world, SimOptions{});
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().z(), 0.14, 1e-6);
  EXPECT_NEAR(sim.true_foot(Foot::kRight).translation().z(), 0.14, 1e-6);
}

TEST(SteppingSim, EveryShippedCourseStartsOnFirmGround) {
  for (const char* name : {"flat", "stairs", "drc_finals_like", "thesis_lab_course"}) {
    const terrain::World world(terrain::load_course(std::string(FOOTHOLD_SOURCE_DIR "/config/terrain/") + name + ".yaml"));
    const terrain::Course& c = world.course();
    SteppingSim sim(world, SimOptions{});
    for (Foot foot : {Foot::kLeft, Foot::kRight}) {
      const Eigen::Vector3d p = sim.true_foot(foot).translation();
      const Landing landing = settle_foot(world, ContactOptions{}, p.x(), p.y(), c.start_yaw_rad, p.z() + 1.0);
      EXPECT_GE(landing.support_fraction, 0.9) << name << " " << foot_name(foot);
      EXPECT_LE(landing.slope_deg, 25.0) << name << " " << foot_name(foot);
    }
    const Eigen::Vector3d between = sim.true_foot(Foot::kLeft).translation() - sim.true_foot(Foot::kRight).translation();
    EXPECT_NEAR(between.head<2>().norm(), 0.26, 1e-9) << name;
  }
}

// The DRC course's 10 deg ramp is three rows of pitched blocks with 1 cm cracks between
// them; a sole sample in a crack can hit the next block's back face, leaning 10 deg off
// vertical, just under its edge. Wherever a sole stands on the ramp it must land on the
// ramp's plane (a landing 0.8 m up was once reported as an impossible step up).
TEST(SteppingSim, ASoleOverACrackLandsOnTheRampNotOnTheCracksFace) {
  const terrain::World world(terrain::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/drc_finals_like.yaml"));
  const double slope = std::tan(10.0 * M_PI / 180.0);
  int landings = 0;
  for (double x = 1.75; x <= 2.65; x += 0.0025) {
    for (const double yaw_deg : {-6.0, 0.0, 4.0}) {
      const Landing landing = settle_foot(world, ContactOptions{}, x, -0.06, yaw_deg * M_PI / 180.0, 1.5);
      ASSERT_TRUE(landing.found) << "x " << x;
      const double ramp_z = 0.146 + (x - 1.601) * slope;
      EXPECT_NEAR(landing.X_WF.translation().z(), ramp_z, 0.03) << "sole at x " << x << ", yaw " << yaw_deg << " deg";
      ++landings;
    }
  }
  EXPECT_GT(landings, 1000);
}

TEST(SteppingSim, StepTimingIsTransferThenSwing) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 3, 0.25), &why)) << why;
  const std::vector<StepEvent> events = run_for(&sim, 3.0);
  std::vector<Type> types;
  for (const StepEvent& e : events) types.push_back(e.type);
  ASSERT_EQ(types, (std::vector<Type>{Type::kLiftoff, Type::kTouchdown, Type::kLiftoff,
                                      Type::kTouchdown, Type::kLiftoff, Type::kTouchdown}));
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(events[2 * k].step_index, k);
    EXPECT_NEAR(events[2 * k].time_s, 0.8 * k + 0.2, 1e-9) << "liftoff of step " << k;
    EXPECT_NEAR(events[2 * k + 1].time_s, 0.8 * (k + 1), 1e-9) << "touchdown of step " << k;
  }
  EXPECT_EQ(sim.feedback().phase, Phase::kStanding);
  EXPECT_EQ(sim.feedback().last_completed_index, 2);
  EXPECT_EQ(sim.feedback().next_step_index_needed, 3);
  EXPECT_EQ(sim.feedback().n_queued, 0);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().x(), 0.75, 1e-9);
  EXPECT_NEAR(sim.true_foot(Foot::kRight).translation().x(), 0.50, 1e-9);
  EXPECT_EQ(sim.behavior().fall_count, 0);
}

TEST(SteppingSim, DefaultStepTakesFourSeconds) {
  auto world = make_world("");
  SteppingSim sim(*world, SimOptions{});
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 1, 0.25), &why)) << why;
  EXPECT_NEAR(run_until(&sim, Type::kLiftoff, 0, 10.0), 1.0, 1e-9);
  EXPECT_NEAR(run_until(&sim, Type::kTouchdown, 0, 10.0), 4.0, 1e-9);
}

TEST(SteppingSim, LargeClockStepsKeepExactEventTimes) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 2, 0.25), &why)) << why;
  sim.step(10.0);
  const std::vector<StepEvent> events = sim.take_events();
  ASSERT_EQ(events.size(), 4u);
  EXPECT_NEAR(events[3].time_s, 1.6, 1e-9);
}

TEST(SteppingSim, PhasesAndFeedbackDuringAStep) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(7, walk_forward(0, 2, 0.25), &why)) << why;
  sim.step(0.1);
  EXPECT_EQ(sim.feedback().phase, Phase::kTransfer);
  EXPECT_EQ(sim.feedback().current_step_index, 0);
  EXPECT_EQ(sim.feedback().next_step_index_needed, 0);  // the step in transfer can still change
  EXPECT_EQ(sim.feedback().command_id, 7);
  EXPECT_TRUE(sim.state().left_contact);
  sim.step(0.4);  // t = 0.5: mid-swing
  EXPECT_EQ(sim.feedback().phase, Phase::kSwing);
  EXPECT_EQ(sim.feedback().next_step_index_needed, 1);
  EXPECT_EQ(sim.feedback().n_queued, 2);
  EXPECT_FALSE(sim.state().left_contact);
  EXPECT_TRUE(sim.state().right_contact);
  EXPECT_GT(sim.true_foot(Foot::kLeft).translation().z(), 0.05);  // the foot is up
  // The pelvis has moved over the stance (right) foot.
  EXPECT_LT(sim.state().X_WP.translation().y(), -0.03);
}

TEST(SteppingSim, RejectsStepsShorterThanTheMinimum) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::vector<StepTarget> steps = walk_forward(0, 2, 0.25);
  steps[1].swing_s = 0.5;
  std::string why;
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("swing"), std::string::npos) << why;
  const std::vector<StepEvent> events = sim.take_events();
  ASSERT_EQ(events.size(), 1u);
  EXPECT_EQ(events[0].type, Type::kCommandRejected);
  steps[1].swing_s = 0.6;
  steps[1].transfer_s = 0.1;
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("transfer"), std::string::npos) << why;
}

TEST(SteppingSim, RejectsMalformedQueues) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  std::vector<StepTarget> steps = walk_forward(0, 3, 0.25);
  steps[2].index = 5;
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("consecutive"), std::string::npos) << why;
  steps = walk_forward(0, 3, 0.25);
  steps[1].foot = Foot::kLeft;
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("alternate"), std::string::npos) << why;
  steps = walk_forward(0, 3, 0.25);
  steps[1].X_WF.translation().x() = std::nan("");
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("not finite"), std::string::npos) << why;
  steps = walk_forward(4, 2, 0.25);
  EXPECT_FALSE(sim.submit(1, steps, &why));
  EXPECT_NE(why.find("needs 0"), std::string::npos) << why;
  run_for(&sim, 1.0);
  EXPECT_EQ(sim.feedback().last_completed_index, -1);  // nothing was executed
}

TEST(SteppingSim, NewQueueReplacesTheStepsAfterTheSwing) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 4, 0.25), &why)) << why;
  ASSERT_GT(run_until(&sim, Type::kLiftoff, 1, 5.0), 0.0);  // step 1 (right) in swing

  // Changing the step in swing or starting with the swinging foot is refused.
  EXPECT_FALSE(sim.submit(2, {step_at(1, Foot::kRight, 0.3, -0.13)}, &why));
  EXPECT_NE(why.find("needs 2"), std::string::npos) << why;
  EXPECT_FALSE(sim.submit(2, {step_at(2, Foot::kRight, 0.6, -0.13)}, &why));
  EXPECT_NE(why.find("other foot"), std::string::npos) << why;

  // A new queue turning left replaces steps 2 and 3.
  const std::vector<StepTarget> turn = {step_at(2, Foot::kLeft, 0.70, 0.25, 0.0, 0.3),
                                        step_at(3, Foot::kRight, 0.75, 0.0, 0.0, 0.3)};
  ASSERT_TRUE(sim.submit(3, turn, &why)) << why;
  EXPECT_EQ(sim.feedback().n_queued, 3);
  EXPECT_EQ(sim.feedback().command_id, 3);
  const std::vector<StepEvent> events = run_for(&sim, 3.0);
  std::vector<int> touchdowns;
  for (const StepEvent& e : events) {
    if (e.type == Type::kTouchdown) touchdowns.push_back(e.step_index);
  }
  EXPECT_EQ(touchdowns, (std::vector<int>{1, 2, 3}));
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
  EXPECT_EQ(sim.feedback().last_completed_index, 3);
  // The step that was in swing kept its target; the rest are the new plan's.
  EXPECT_LT((sim.true_foot(Foot::kRight).translation() - Eigen::Vector3d(0.75, 0.0, 0.0)).norm(), 1e-9);
  EXPECT_LT((sim.true_foot(Foot::kLeft).translation() - Eigen::Vector3d(0.70, 0.25, 0.0)).norm(), 1e-9);
  EXPECT_NEAR(yaw_of(sim.true_foot(Foot::kLeft).rotation()), 0.3, 1e-9);
}

TEST(SteppingSim, StepInSwingLandsWhereItWasSent) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 4, 0.25), &why)) << why;
  ASSERT_GT(run_until(&sim, Type::kLiftoff, 1, 5.0), 0.0);
  ASSERT_TRUE(sim.submit(2, {step_at(2, Foot::kLeft, 0.45, 0.13)}, &why)) << why;
  ASSERT_GT(run_until(&sim, Type::kTouchdown, 1, 5.0), 0.0);
  EXPECT_LT((sim.true_foot(Foot::kRight).translation() - Eigen::Vector3d(0.5, -0.13, 0.0)).norm(), 1e-9);
  run_for(&sim, 2.0);
  EXPECT_EQ(sim.feedback().last_completed_index, 2);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().x(), 0.45, 1e-9);
}

TEST(SteppingSim, NewQueueDuringTransferReplacesTheStepInTransfer) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 2, 0.25), &why)) << why;
  sim.step(0.1);
  ASSERT_EQ(sim.feedback().phase, Phase::kTransfer);
  ASSERT_TRUE(sim.submit(2, {step_at(0, Foot::kLeft, 0.1, 0.13)}, &why)) << why;
  run_for(&sim, 2.0);
  EXPECT_EQ(sim.feedback().last_completed_index, 0);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().x(), 0.1, 1e-9);
  EXPECT_NEAR(sim.true_foot(Foot::kRight).translation().x(), 0.0, 1e-9);
}

TEST(SteppingSim, EmptyQueueAndStopFinishTheSwingThenStand) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, walk_forward(0, 6, 0.2), &why)) << why;
  ASSERT_GT(run_until(&sim, Type::kLiftoff, 1, 5.0), 0.0);
  sim.request(BehaviorRequest::kStop);
  EXPECT_EQ(sim.behavior().behavior, Behavior::kStopping);
  run_for(&sim, 3.0);
  EXPECT_EQ(sim.feedback().last_completed_index, 1);
  EXPECT_EQ(sim.behavior().behavior, Behavior::kStand);
  EXPECT_EQ(sim.feedback().phase, Phase::kStanding);

  ASSERT_TRUE(sim.submit(2, walk_forward(2, 4, 0.2, 0.2), &why)) << why;
  ASSERT_GT(run_until(&sim, Type::kLiftoff, 3, 5.0), 0.0);
  ASSERT_TRUE(sim.submit(3, {}, &why)) << why;
  run_for(&sim, 3.0);
  EXPECT_EQ(sim.feedback().last_completed_index, 3);
  EXPECT_EQ(sim.feedback().n_queued, 0);
}

// --- Falls, one constructed case each ----------------------------------------------------

struct FallCase {
  FallReason reason;
  double time_s;
  std::string detail;
};

FallCase run_to_fall(SteppingSim* sim, double limit_s) {
  const double t_end = sim->time_s() + limit_s;
  while (sim->time_s() < t_end) {
    sim->step(0.005);
    for (const StepEvent& e : sim->take_events()) {
      if (e.type == Type::kFall) return {sim->behavior().fall_reason, e.time_s, e.detail};
    }
  }
  return {FallReason::kNone, -1.0, ""};
}

TEST(SteppingSimFalls, HalfTheSoleOverABoxEdge) {
  // Box top at z = 0.1 starting at x = 0.15; the left foot's centre on the edge.
  auto world = make_world("  - {center: [0.35, 0.13, 0.05], size: [0.4, 0.4, 0.1]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.15, 0.13, 0.1)}, &why)) << why;
  const FallCase fall = run_to_fall(&sim, 2.0);
  EXPECT_EQ(fall.reason, FallReason::kSupport) << fall.detail;
  EXPECT_NEAR(fall.time_s, 0.8, 1e-9);  // at touchdown
  EXPECT_NE(fall.detail.find("% of the sole"), std::string::npos) << fall.detail;
  EXPECT_EQ(sim.behavior().behavior, Behavior::kFallen);
  EXPECT_EQ(sim.behavior().fall_count, 1);
}

TEST(SteppingSimFalls, NinetyPercentSupportIsEnough) {
  // 2 cm of a 25 cm sole over the edge: 92 % on the box top.
  auto world = make_world("  - {center: [0.35, 0.13, 0.05], size: [0.4, 0.4, 0.1]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.255, 0.13, 0.1)}, &why)) << why;
  run_for(&sim, 1.5);
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
}

TEST(SteppingSimFalls, CoplanarBlocksEitherSideOfACrackCarryTheFoot) {
  // Two blocks of the same height with a 1 cm crack (x 0.295..0.305) under the middle of
  // the sole; the left foot starts on the first.
  auto world = make_world("  - {center: [0.1, 0.13, 0.07], size: [0.39, 0.2, 0.14]}\n"
                          "  - {center: [0.5, 0.13, 0.07], size: [0.39, 0.2, 0.14]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.3, 0.13, 0.14)}, &why)) << why;
  run_for(&sim, 1.5);
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
}

TEST(SteppingSimFalls, ACrackDiagonallyUnderATurnedSoleStillCarriesIt) {
  auto world = make_world("  - {center: [0.1, 0.15, 0.07], size: [0.39, 0.25, 0.14]}\n"
                          "  - {center: [0.5, 0.15, 0.07], size: [0.39, 0.25, 0.14]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.3, 0.15, 0.14, 0.3)}, &why)) << why;
  run_for(&sim, 1.5);
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
}

TEST(SteppingSimFalls, BlocksOfDifferentHeightUnderOneSoleFall) {
  // The same crack, but the second block is 2 cm higher: the sole rests on its edge.
  auto world = make_world("  - {center: [0.1, 0.13, 0.07], size: [0.39, 0.2, 0.14]}\n"
                          "  - {center: [0.5, 0.13, 0.08], size: [0.39, 0.2, 0.16]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.3, 0.13, 0.16)}, &why)) << why;
  EXPECT_EQ(run_to_fall(&sim, 2.0).reason, FallReason::kSupport);
}

TEST(SteppingSimFalls, SettlesOnABoxTopWhateverTheCommandedHeight) {
  auto world = make_world("  - {center: [0.35, 0.13, 0.07], size: [0.4, 0.4, 0.14]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  // The plan believes the block is 4 cm lower than it is.
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.35, 0.13, 0.10)}, &why)) << why;
  run_for(&sim, 1.5);
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().z(), 0.14, 1e-6);
  EXPECT_NEAR(sim.state().X_WL.translation().z(), 0.14, 1e-6);  // no drift: estimate = truth
}

TEST(SteppingSimFalls, StepBeyondReach) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.6, 0.13)}, &why)) << why;
  const FallCase fall = run_to_fall(&sim, 2.0);
  EXPECT_EQ(fall.reason, FallReason::kReach) << fall.detail;
  EXPECT_NEAR(fall.time_s, 0.2, 1e-9);  // when it tries to lift off
  EXPECT_NE(fall.detail.find("forward"), std::string::npos) << fall.detail;
}

TEST(SteppingSimFalls, StepTooHighOrCrossingTheLegs) {
  {
    auto world = make_world("  - {center: [0.4, 0.13, 0.2], size: [0.3, 0.2, 0.4]}\n");
    SteppingSim sim(*world, fast_options());
    std::string why;
    StepTarget up = step_at(0, Foot::kLeft, 0.4, 0.13, 0.4);
    up.swing_height_m = 0.1;
    ASSERT_TRUE(sim.submit(1, {up}, &why)) << why;
    const FallCase fall = run_to_fall(&sim, 2.0);
    EXPECT_EQ(fall.reason, FallReason::kReach) << fall.detail;
    EXPECT_NE(fall.detail.find("step up"), std::string::npos) << fall.detail;
  }
  {
    auto world = make_world("");
    SteppingSim sim(*world, fast_options());
    std::string why;
    ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.1, -0.2)}, &why)) << why;
    const FallCase fall = run_to_fall(&sim, 2.0);
    EXPECT_EQ(fall.reason, FallReason::kReach) << fall.detail;
    EXPECT_NE(fall.detail.find("width"), std::string::npos) << fall.detail;
  }
}

TEST(SteppingSimFalls, SwingPathThroughAWall) {
  // A 30 cm wall between the left foot and its target; a 10 cm swing cannot clear it.
  auto world = make_world("  - {center: [0.2, 0.13, 0.15], size: [0.05, 0.6, 0.3]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  StepTarget over = step_at(0, Foot::kLeft, 0.4, 0.13);
  over.swing_height_m = 0.1;
  ASSERT_TRUE(sim.submit(1, {over}, &why)) << why;
  const FallCase fall = run_to_fall(&sim, 2.0);
  EXPECT_EQ(fall.reason, FallReason::kSwingCollision) << fall.detail;
  EXPECT_GT(fall.time_s, 0.2);  // during the swing, not at its ends
  EXPECT_LT(fall.time_s, 0.8);

  // The same step with a swing high enough to clear the wall succeeds.
  auto world2 = make_world("  - {center: [0.2, 0.13, 0.15], size: [0.05, 0.6, 0.3]}\n");
  SteppingSim sim2(*world2, fast_options());
  over.swing_height_m = 0.35;
  ASSERT_TRUE(sim2.submit(1, {over}, &why)) << why;
  run_for(&sim2, 1.5);
  EXPECT_EQ(sim2.behavior().fall_count, 0) << sim2.behavior().fall_detail;
}

TEST(SteppingSimFalls, LandingFaceTooSteep) {
  auto world = make_world("  - {center: [0.3, 0.13, 0.0], size: [0.6, 0.6, 0.1], rpy_deg: [0, -30, 0]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  StepTarget step = step_at(0, Foot::kLeft, 0.3, 0.13, 0.06);
  step.swing_height_m = 0.3;
  ASSERT_TRUE(sim.submit(1, {step}, &why)) << why;
  const FallCase fall = run_to_fall(&sim, 2.0);
  EXPECT_EQ(fall.reason, FallReason::kSlope) << fall.detail;
  EXPECT_NE(fall.detail.find("sloped 30"), std::string::npos) << fall.detail;
}

TEST(SteppingSimFalls, FifteenDegreeBlockIsWalkableAndTiltsTheFoot) {
  auto world = make_world("  - {center: [0.3, 0.13, 0.0], size: [0.6, 0.6, 0.1], rpy_deg: [0, -15, 0]}\n");
  SteppingSim sim(*world, fast_options());
  std::string why;
  StepTarget step = step_at(0, Foot::kLeft, 0.3, 0.13, 0.06);
  step.swing_height_m = 0.2;
  ASSERT_TRUE(sim.submit(1, {step}, &why)) << why;
  run_for(&sim, 1.5);
  ASSERT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
  const Eigen::Vector3d z_F = sim.true_foot(Foot::kLeft).rotation().col(2);
  EXPECT_NEAR(std::acos(z_F.z()) * 180.0 / M_PI, 15.0, 1e-6);
  // The sole lies on the face: centre height = top of the tilted box above x = 0.3.
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().z(), 0.05 / std::cos(15.0 * M_PI / 180.0), 1e-6);
}

TEST(SteppingSimFalls, FallLatchesUntilReset) {
  auto world = make_world("");
  SteppingSim sim(*world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, {step_at(0, Foot::kLeft, 0.7, 0.13), step_at(1, Foot::kRight, 0.9, -0.13)}, &why));
  ASSERT_EQ(run_to_fall(&sim, 2.0).reason, FallReason::kReach);
  EXPECT_EQ(sim.feedback().n_queued, 0);
  EXPECT_FALSE(sim.submit(2, walk_forward(0, 2, 0.2), &why));
  EXPECT_NE(why.find("fallen"), std::string::npos) << why;
  sim.request(BehaviorRequest::kReset);
  EXPECT_EQ(sim.behavior().behavior, Behavior::kStand);
  EXPECT_EQ(sim.behavior().fall_count, 1);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().x(), 0.0, 1e-9);
  ASSERT_TRUE(sim.submit(3, walk_forward(0, 2, 0.2), &why)) << why;
  run_for(&sim, 2.0);
  EXPECT_EQ(sim.feedback().last_completed_index, 1);
  EXPECT_EQ(sim.behavior().fall_count, 1);
}

// The shipped stairs course climbed one foot per tread, as a planner would place the feet.
std::vector<StepTarget> stairs_climb() {
  const double x[] = {0.3, 0.6, 0.85, 1.15, 1.45, 1.75, 2.05, 2.35, 2.75, 2.75};
  const double z[] = {0.0, 0.0, 0.0, 0.15, 0.32, 0.52, 0.70, 0.86, 0.86, 0.86};
  std::vector<StepTarget> steps;
  for (int k = 0; k < 10; ++k) {
    const Foot foot = k % 2 == 0 ? Foot::kLeft : Foot::kRight;
    steps.push_back(step_at(k, foot, x[k], foot == Foot::kLeft ? 0.13 : -0.13, z[k]));
  }
  return steps;
}

TEST(SteppingSim, ClimbsTheShippedStairs) {
  const terrain::World world(terrain::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/stairs.yaml"));
  SteppingSim sim(world, fast_options());
  std::string why;
  ASSERT_TRUE(sim.submit(1, stairs_climb(), &why)) << why;
  run_for(&sim, 9.0);
  EXPECT_EQ(sim.behavior().fall_count, 0) << sim.behavior().fall_detail;
  EXPECT_EQ(sim.feedback().last_completed_index, 9);
  EXPECT_NEAR(sim.true_foot(Foot::kLeft).translation().z(), 0.86, 1e-6);
  EXPECT_NEAR(sim.true_foot(Foot::kRight).translation().z(), 0.86, 1e-6);
  EXPECT_NEAR(sim.state().X_WP.translation().z(), 0.86 + 0.85, 1e-6);
}

TEST(SteppingSim, StairsStepOnATreadEdgeFalls) {
  const terrain::World world(terrain::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/stairs.yaml"));
  SteppingSim sim(world, fast_options());
  std::vector<StepTarget> steps = stairs_climb();
  steps[4].X_WF.translation().x() = 1.36;  // 6.5 cm of the heel over the tread below
  std::string why;
  ASSERT_TRUE(sim.submit(1, steps, &why)) << why;
  const FallCase fall = run_to_fall(&sim, 9.0);
  EXPECT_EQ(fall.reason, FallReason::kSupport) << fall.detail;
  EXPECT_NE(fall.detail.find("step 4"), std::string::npos) << fall.detail;
  EXPECT_EQ(sim.feedback().last_completed_index, 3);
}

TEST(SteppingSim, DriftMovesTheEstimateAwayFromTruthOnlyWhenEnabled) {
  auto world = make_world("");
  for (bool drift : {false, true}) {
    SimOptions options = fast_options();
    options.drift_enabled = drift;
    options.drift_per_m = 0.05;
    SteppingSim sim(*world, options);
    std::string why;
    ASSERT_TRUE(sim.submit(1, walk_forward(0, 6, 0.25), &why)) << why;
    run_for(&sim, 6.0);
    ASSERT_EQ(sim.feedback().last_completed_index, 5);
    const double error =
        (sim.state().X_WL.translation() - sim.true_foot(Foot::kLeft).translation()).norm();
    if (drift) {
      EXPECT_GT(error, 0.02);
    } else {
      EXPECT_LT(error, 1e-12);
    }
  }
}

TEST(SimOptions, ShippedConfigHoldsTheDefaults) {
  const SimOptions o = load_sim_options(Config::load(FOOTHOLD_SOURCE_DIR "/config/atlas_sim.yaml"));
  const SimOptions d;
  EXPECT_DOUBLE_EQ(o.default_swing_s + o.default_transfer_s, 4.0);
  EXPECT_DOUBLE_EQ(o.min_support_fraction, d.min_support_fraction);
  EXPECT_DOUBLE_EQ(o.max_slope_deg, d.max_slope_deg);
  EXPECT_DOUBLE_EQ(o.contact.sole_length_m, 0.25);
  EXPECT_DOUBLE_EQ(o.contact.sole_width_m, 0.15);
  EXPECT_FALSE(o.drift_enabled);
}

TEST(SimOptions, ConfigErrorsNameTheKey) {
  const Config good = Config::parse("timing: {default_swing_s: 0.6, default_transfer_s: 0.2}\n", "a.yaml");
  const SimOptions o = load_sim_options(good);
  EXPECT_DOUBLE_EQ(o.default_swing_s, 0.6);
  EXPECT_DOUBLE_EQ(o.min_support_fraction, 0.9);
  const Config bad = Config::parse("timing: {default_swing_s: 0.3}\n", "b.yaml");
  try {
    load_sim_options(bad);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("timing.default_swing_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace foothold::atlas_sim
