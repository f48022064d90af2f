// atlas-sim and atlas-bridge as real processes, driven over LCM like the task executor
// would drive them. Runs in its own network namespace; steps are 0.2 s transfer + 0.6 s swing.
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bot_core/robot_state_t.hpp>
#include <drc/controller_status_t.hpp>
#include <drc/foot_contact_estimate_t.hpp>
#include <drc/footstep_plan_progress_t.hpp>
#include <drc/footstep_plan_t.hpp>
#include <drc/plan_control_t.hpp>
#include <drc/plan_status_t.hpp>
#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_robot_state_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>

#include <chrono>
#include <cmath>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "foothold/atlas_bridge/step_bridge.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"

extern char** environ;

namespace foothold {
namespace {

using atlas_bridge::Outcome;
using Feedback = foothold::atlas_step_feedback_t;

// A child process, stopped and reaped by its own pid when the test ends.
class Child {
 public:
  explicit Child(std::vector<std::string> argv) {
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    if (posix_spawn(&pid_, raw[0], nullptr, nullptr, raw.data(), environ) != 0) pid_ = -1;
  }
  ~Child() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGCONT);
    ::kill(pid_, SIGTERM);
    for (int i = 0; i < 200; ++i) {
      if (::waitpid(pid_, nullptr, WNOHANG) == pid_) return;
      ::usleep(10000);
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, nullptr, 0);
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  bool ok() const { return pid_ > 0; }
  void signal(int sig) { ::kill(pid_, sig); }

 private:
  pid_t pid_ = -1;
};

// One line per thing that happened, in the order the test process received it.
struct Event {
  std::string what;   // "liftoff", "touchdown", "rejected", "double_support"
  int step = -1;
  double t_s = 0.0;
};

class BridgeWithSim : public ::testing::Test {
 protected:
  void start(const std::string& course) {
    const std::string bin = FOOTHOLD_BINARY_DIR "/bin/";
    sim_ = std::make_unique<Child>(std::vector<std::string>{bin + "atlas-sim", "--terrain", course});
    bridge_ = std::make_unique<Child>(
        std::vector<std::string>{bin + "atlas-bridge", "--swing-s", "0.6", "--transfer-s", "0.2"});
    ASSERT_TRUE(sim_->ok() && bridge_->ok());
    node_.subscribe<Feedback>("ATLAS_STEP_FEEDBACK", [this](const Feedback& m, const Received&) {
      feedback = m;
      if (m.event == Feedback::EVENT_LIFTOFF) add("liftoff", m.event_step_index);
      if (m.event == Feedback::EVENT_TOUCHDOWN) add("touchdown", m.event_step_index);
      if (m.event == Feedback::EVENT_COMMAND_REJECTED) add("rejected", m.event_step_index);
    });
    node_.subscribe<drc::footstep_plan_t>(
        "NEXT_EXPECTED_DOUBLE_SUPPORT", [this](const drc::footstep_plan_t& m, const Received&) {
          // Standing announcements (LEAD_AUTO) carry the current stance, not a lift-off.
          if (m.params.leading_foot == drc::footstep_plan_params_t::LEAD_AUTO) {
            standing_announcements.push_back(m);
            return;
          }
          double_supports.push_back(m);
          add("double_support", m.footsteps.size() == 2 ? m.footsteps[1].id : -1);
        });
    node_.subscribe<drc::plan_status_t>("PLAN_EXECUTION_STATUS",
                                        [this](const drc::plan_status_t& m, const Received&) {
                                          statuses.push_back(m);
                                        });
    node_.subscribe<drc::controller_status_t>(
        "CONTROLLER_STATUS",
        [this](const drc::controller_status_t& m, const Received&) { controller = m.state; });
    node_.subscribe<drc::footstep_plan_progress_t>(
        "FOOTSTEP_PLAN_PROGRESS", [this](const drc::footstep_plan_progress_t& m, const Received&) {
          progress.push_back(m.current_step);
        });
    node_.subscribe<foothold::atlas_robot_state_t>(
        "ATLAS_STATE", [this](const foothold::atlas_robot_state_t& m, const Received&) { robot = m; });
    node_.subscribe<bot_core::robot_state_t>("EST_ROBOT_STATE",
                                             [this](const bot_core::robot_state_t& m, const Received&) {
                                               est = m;
                                               ++n_est;
                                             });
    node_.subscribe<drc::foot_contact_estimate_t>(
        "FOOT_CONTACT_ESTIMATE",
        [this](const drc::foot_contact_estimate_t& m, const Received&) { contact = m; });
    node_.subscribe<foothold::atlas_behavior_state_t>(
        "ATLAS_BEHAVIOR_STATE",
        [this](const foothold::atlas_behavior_state_t& m, const Received&) { behavior = m; });
    ASSERT_TRUE(wait_for([&] { return n_est > 0 && controller == drc::controller_status_t::STANDING; }, 5.0))
        << "atlas-sim and atlas-bridge did not come up";
  }

  void add(const std::string& what, int step) { events.push_back({what, step, clock_.elapsed_s()}); }

  bool wait_for(const std::function<bool()>& done, double timeout_s) {
    Stopwatch watch;
    while (!done()) {
      if (watch.elapsed_s() > timeout_s) return false;
      node_.spin_once(0.01);
    }
    return true;
  }
  void spin_for(double duration_s) {
    Stopwatch watch;
    while (watch.elapsed_s() < duration_s) node_.spin_once(0.01);
  }

  // The plan status answering the plan published with `utime`, or nullptr.
  const drc::plan_status_t* status_for(int64_t utime) const {
    for (auto it = statuses.rbegin(); it != statuses.rend(); ++it) {
      if (it->last_plan_msg_utime == utime) return &*it;
    }
    return nullptr;
  }
  Outcome outcome_for(int64_t utime) {
    wait_for([&] { return status_for(utime) != nullptr; }, 2.0);
    const drc::plan_status_t* s = status_for(utime);
    return s ? static_cast<Outcome>(s->plan_type) : Outcome::kNone;
  }
  bool saw(const std::string& what, int step) const {
    for (const Event& e : events) {
      if (e.what == what && e.step == step) return true;
    }
    return false;
  }
  int position(const std::string& what, int step) const {
    for (std::size_t i = 0; i < events.size(); ++i) {
      if (events[i].what == what && events[i].step == step) return static_cast<int>(i);
    }
    return -1;
  }

  static drc::footstep_t footstep(bool right, double x, double y, double z = 0.0, bool contact = false) {
    drc::footstep_t f{};
    f.pos = to_position_3d(make_isometry(x, y, z, 0.0, 0.0, 0.0));
    f.is_right_foot = right;
    f.is_in_contact = contact;
    return f;
  }
  // A DRC-layout plan: the stance, then the steps.
  int64_t commit(const std::vector<drc::footstep_t>& stance, const std::vector<drc::footstep_t>& steps) {
    drc::footstep_plan_t plan{};
    plan.utime = now_utime();
    for (const auto& f : stance) plan.footsteps.push_back(f);
    for (const auto& f : steps) plan.footsteps.push_back(f);
    plan.num_steps = static_cast<int32_t>(plan.footsteps.size());
    for (int i = 0; i < plan.num_steps; ++i) {
      plan.footsteps[i].id = i;
      plan.iris_region_assignments.push_back(-1);
    }
    node_.publish("COMMITTED_FOOTSTEP_PLAN", plan);
    return plan.utime;
  }
  // n steps forward from x0 with the stance at x0 (left first).
  int64_t commit_walk(int n, double stride_m, double x0 = 0.0) {
    std::vector<drc::footstep_t> steps;
    for (int k = 0; k < n; ++k) {
      const bool right = k % 2 == 1;
      steps.push_back(footstep(right, x0 + stride_m * (k + 1), right ? -0.13 : 0.13));
    }
    return commit({footstep(false, x0, 0.13, 0.0, true), footstep(true, x0, -0.13, 0.0, true)}, steps);
  }
  void send_control(const std::string& channel, int16_t control) {
    drc::plan_control_t msg{};
    msg.utime = now_utime();
    msg.control = control;
    node_.publish(channel, msg);
  }
  // The executing plan finished (a rejected plan in between leaves it executing).
  bool finished() const {
    return !statuses.empty() && statuses.back().execution_status == drc::plan_status_t::FINISHED;
  }
  Eigen::Vector3d left_foot() const { return to_isometry(robot.left_foot).translation(); }
  Eigen::Vector3d right_foot() const { return to_isometry(robot.right_foot).translation(); }

  LcmNode node_;
  std::unique_ptr<Child> sim_, bridge_;
  Stopwatch clock_;
  std::vector<Event> events;
  std::vector<drc::footstep_plan_t> double_supports;
  std::vector<drc::footstep_plan_t> standing_announcements;
  std::vector<drc::plan_status_t> statuses;
  std::vector<int> progress;
  Feedback feedback{};
  foothold::atlas_robot_state_t robot{};
  bot_core::robot_state_t est{};
  int n_est = 0;
  drc::foot_contact_estimate_t contact{};
  foothold::atlas_behavior_state_t behavior{};
  int controller = -1;
};

const std::string kFlat = FOOTHOLD_SOURCE_DIR "/config/terrain/flat.yaml";

TEST_F(BridgeWithSim, PlanExecutedStepByStepWithEventsInOrder) {
  start(kFlat);
  // The robot state is forwarded at the robot's rate (>= 100 Hz).
  const int n0 = n_est;
  spin_for(1.0);
  EXPECT_GE(n_est - n0, 100);
  EXPECT_FLOAT_EQ(contact.left_contact, 1.0f);
  EXPECT_NEAR(est.pose.translation.z, 0.85, 1e-6);

  const int64_t plan = commit_walk(4, 0.25);
  EXPECT_EQ(outcome_for(plan), Outcome::kAccepted);
  bool saw_walking = false, saw_swing_contact = false;
  ASSERT_TRUE(wait_for([&] {
    saw_walking |= controller == drc::controller_status_t::WALKING;
    saw_swing_contact |= contact.left_contact == 0.0f || contact.right_contact == 0.0f;
    return finished();
  }, 8.0)) << "the plan did not finish";
  EXPECT_TRUE(saw_walking);
  EXPECT_TRUE(saw_swing_contact);

  // liftoff(k) < double support(k) < touchdown(k) < liftoff(k + 1)
  int last = -1;
  for (int k = 0; k < 4; ++k) {
    const int lift = position("liftoff", k), ds = position("double_support", k),
              touch = position("touchdown", k);
    ASSERT_GE(lift, 0) << "no liftoff of step " << k;
    ASSERT_GE(ds, 0) << "no NEXT_EXPECTED_DOUBLE_SUPPORT for step " << k;
    ASSERT_GE(touch, 0) << "no touchdown of step " << k;
    EXPECT_LT(last, lift);
    EXPECT_LT(lift, ds);
    EXPECT_LT(ds, touch);
    last = touch;
    // Step timing as commanded: 0.6 s from liftoff to touchdown.
    EXPECT_NEAR(events[touch].t_s - events[lift].t_s, 0.6, 0.1) << "step " << k;
  }
  // Each double support names the stance foot, then where the swing foot lands.
  ASSERT_EQ(double_supports.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    const drc::footstep_plan_t& ds = double_supports[k];
    ASSERT_EQ(ds.num_steps, 2);
    const bool swing_right = k % 2 == 1;
    EXPECT_EQ(ds.footsteps[1].is_right_foot, swing_right);
    EXPECT_EQ(ds.footsteps[0].is_right_foot, !swing_right);
    EXPECT_NEAR(ds.footsteps[1].pos.translation.x, 0.25 * (k + 1), 1e-6);
    EXPECT_NEAR(ds.footsteps[0].pos.translation.x, 0.25 * k, 1e-6);
    EXPECT_TRUE(ds.footsteps[0].is_in_contact && ds.footsteps[1].is_in_contact);
    EXPECT_EQ(ds.params.leading_foot, swing_right ? 0 : 1);  // LEAD_LEFT : LEAD_RIGHT
    EXPECT_NEAR(ds.footsteps[1].params.bdi_step_duration, 0.6, 1e-6);  // the re-plan deadline
  }
  // At rest again, the bridge announces the stance it stands in (left, right; LEAD_AUTO).
  const std::size_t announced_before_end = standing_announcements.size();
  ASSERT_TRUE(wait_for([&] { return standing_announcements.size() > announced_before_end; }, 2.0));
  const drc::footstep_plan_t& rest = standing_announcements.back();
  ASSERT_EQ(rest.num_steps, 2);
  EXPECT_FALSE(rest.footsteps[0].is_right_foot);
  EXPECT_NEAR(rest.footsteps[0].pos.translation.x, 0.75, 1e-6);
  EXPECT_NEAR(rest.footsteps[1].pos.translation.x, 1.0, 1e-6);
  spin_for(0.1);
  for (std::size_t i = 1; i < progress.size(); ++i) EXPECT_LE(progress[i - 1], progress[i]);
  ASSERT_FALSE(progress.empty());
  EXPECT_EQ(progress.back(), 4);
  EXPECT_LT((left_foot() - Eigen::Vector3d(0.75, 0.13, 0.0)).norm(), 1e-6);
  EXPECT_LT((right_foot() - Eigen::Vector3d(1.0, -0.13, 0.0)).norm(), 1e-6);
  EXPECT_EQ(controller, drc::controller_status_t::STANDING);
  EXPECT_NEAR(est.pose.translation.x, 0.875, 1e-6);
}

TEST_F(BridgeWithSim, NewPlanSplicedMidWalk) {
  start(kFlat);
  const int64_t first = commit_walk(6, 0.25);
  ASSERT_EQ(outcome_for(first), Outcome::kAccepted);
  // Re-plan at the liftoff of step 1, from the stance it announces: veer left.
  ASSERT_TRUE(wait_for([&] { return double_supports.size() >= 2; }, 4.0));
  const drc::footstep_plan_t ds = double_supports[1];
  ASSERT_TRUE(ds.footsteps[1].is_right_foot);
  const double x = ds.footsteps[1].pos.translation.x;  // 0.5: where step 1 lands
  const int64_t second = commit({ds.footsteps[0], ds.footsteps[1]},
                                {footstep(false, x + 0.2, 0.23), footstep(true, x + 0.4, -0.03)});
  ASSERT_EQ(outcome_for(second), Outcome::kAccepted);
  ASSERT_TRUE(wait_for([&] { return finished(); }, 6.0));
  spin_for(0.5);
  EXPECT_TRUE(saw("touchdown", 1));
  EXPECT_TRUE(saw("touchdown", 3));
  EXPECT_FALSE(saw("liftoff", 4)) << "steps of the first plan ran after the splice";
  // Step 1 (in swing at the splice) landed where the first plan sent it; 2 and 3 are the new plan's.
  EXPECT_LT((left_foot() - Eigen::Vector3d(0.7, 0.23, 0.0)).norm(), 1e-6);
  EXPECT_LT((right_foot() - Eigen::Vector3d(0.9, -0.03, 0.0)).norm(), 1e-6);
  EXPECT_EQ(behavior.fall_count, 0);
}

TEST_F(BridgeWithSim, UnsafePlansAreRejectedWithTheReason) {
  start(kFlat);
  std::vector<drc::footstep_t> stance = {footstep(false, 0, 0.13, 0, true), footstep(true, 0, -0.13, 0, true)};

  drc::footstep_t nan_step = footstep(false, 0.2, 0.13);
  nan_step.pos.translation.z = std::nan("");
  EXPECT_EQ(outcome_for(commit(stance, {nan_step})), Outcome::kRejectedNaN);

  EXPECT_EQ(outcome_for(commit(stance, {footstep(false, 0.7, 0.13)})), Outcome::kRejectedReach);
  EXPECT_EQ(outcome_for(commit(stance, {footstep(false, 0.2, 0.13, 0.4)})), Outcome::kRejectedHeight);
  EXPECT_EQ(outcome_for(commit(stance, {footstep(false, 0.2, 0.13), footstep(false, 0.4, 0.13)})),
            Outcome::kRejectedMalformed);
  spin_for(0.5);
  EXPECT_TRUE(events.empty()) << "the robot moved after a rejected plan";

  // Mid-walk, a plan that starts with the foot in swing is refused and the walk goes on.
  const int64_t walk = commit_walk(4, 0.2);
  ASSERT_EQ(outcome_for(walk), Outcome::kAccepted);
  ASSERT_TRUE(wait_for([&] { return double_supports.size() >= 2; }, 4.0));  // step 1 (right) in swing
  const drc::footstep_plan_t ds = double_supports[1];
  const double x = ds.footsteps[1].pos.translation.x;
  EXPECT_EQ(outcome_for(commit({ds.footsteps[0], ds.footsteps[1]}, {footstep(true, x + 0.2, -0.13)})),
            Outcome::kRejectedWrongFirstFoot);
  ASSERT_TRUE(wait_for([&] { return finished(); }, 6.0));
  EXPECT_TRUE(saw("touchdown", 3));
}

TEST_F(BridgeWithSim, StaleRobotStateStopsTheWalk) {
  start(kFlat);
  const int64_t walk = commit_walk(8, 0.2);
  ASSERT_EQ(outcome_for(walk), Outcome::kAccepted);
  ASSERT_TRUE(wait_for([&] { return saw("liftoff", 1); }, 4.0));
  sim_->signal(SIGSTOP);  // the robot's state stream stops
  Stopwatch since_freeze;
  auto stale = [&] {
    return !statuses.empty() &&
           static_cast<Outcome>(statuses.back().plan_type) == Outcome::kStoppedStaleState;
  };
  ASSERT_TRUE(wait_for(stale, 2.0)) << "no stale-state stop";
  EXPECT_LT(since_freeze.elapsed_s(), 0.25 + 0.2);
  EXPECT_GE(since_freeze.elapsed_s(), 0.2);
  EXPECT_EQ(statuses.back().execution_status, drc::plan_status_t::NO_PLAN);
  sim_->signal(SIGCONT);
  // The robot stops at its next double support instead of walking the plan to its end.
  ASSERT_TRUE(wait_for([&] { return feedback.step_phase == Feedback::PHASE_STANDING && feedback.n_queued == 0; }, 4.0));
  spin_for(1.0);
  EXPECT_FALSE(saw("touchdown", 7));
  EXPECT_LE(feedback.last_completed_index, 3);
  // Once the state flows again, a new plan is accepted.
  const double x = to_isometry(robot.left_foot).translation().x();
  const double xr = to_isometry(robot.right_foot).translation().x();
  const bool left_ahead = x > xr;
  const int64_t again =
      commit({footstep(false, x, 0.13, 0, true), footstep(true, xr, -0.13, 0, true)},
             {footstep(left_ahead, std::max(x, xr) + 0.2, left_ahead ? -0.13 : 0.13)});
  EXPECT_EQ(outcome_for(again), Outcome::kAccepted);
}

TEST_F(BridgeWithSim, StopWalkingStopsAtTheNextDoubleSupport) {
  start(kFlat);
  const int64_t walk = commit_walk(6, 0.2);
  ASSERT_EQ(outcome_for(walk), Outcome::kAccepted);
  ASSERT_TRUE(wait_for([&] { return saw("liftoff", 1); }, 4.0));
  send_control("STOP_WALKING", drc::plan_control_t::TERMINATE);
  ASSERT_TRUE(wait_for([&] { return saw("touchdown", 1); }, 2.0));
  spin_for(1.0);
  EXPECT_FALSE(saw("liftoff", 2));
  EXPECT_EQ(feedback.step_phase, Feedback::PHASE_STANDING);
  ASSERT_FALSE(statuses.empty());
  EXPECT_EQ(static_cast<Outcome>(statuses.back().plan_type), Outcome::kStoppedByRequest);
  EXPECT_EQ(statuses.back().execution_status, drc::plan_status_t::NO_PLAN);
}

TEST_F(BridgeWithSim, FallLatchesUntilReset) {
  // A block whose edge the first step lands on: half the sole hangs off.
  const std::string course = ::testing::TempDir() + "/edge_course.yaml";
  std::ofstream(course) << "name: edge\nground_z: 0.0\nboxes:\n"
                           "  - {center: [0.35, 0.2, 0.05], size: [0.4, 0.4, 0.1]}\n"
                           "start: [0, 0, 0]\ngoal: [2, 0]\n";
  start(course);
  std::vector<drc::footstep_t> stance = {footstep(false, 0, 0.13, 0, true), footstep(true, 0, -0.13, 0, true)};
  const int64_t bad = commit(stance, {footstep(false, 0.15, 0.13, 0.1), footstep(true, 0.3, -0.13)});
  ASSERT_EQ(outcome_for(bad), Outcome::kAccepted);
  auto fallen = [&] {
    return !statuses.empty() && static_cast<Outcome>(statuses.back().plan_type) == Outcome::kFallen;
  };
  ASSERT_TRUE(wait_for(fallen, 3.0));
  EXPECT_EQ(behavior.fall_count, 1);
  EXPECT_EQ(behavior.fall_code, foothold::atlas_behavior_state_t::FALL_SUPPORT);
  EXPECT_NE(behavior.fall_reason.find("% of the sole"), std::string::npos) << behavior.fall_reason;
  spin_for(0.2);
  EXPECT_EQ(controller, drc::controller_status_t::UNKNOWN);

  EXPECT_EQ(outcome_for(commit(stance, {footstep(true, 0.2, -0.13)})), Outcome::kRejectedFallen);
  spin_for(0.5);  // still latched a while later
  EXPECT_EQ(outcome_for(commit(stance, {footstep(true, 0.2, -0.13)})), Outcome::kRejectedFallen);

  send_control("ATLAS_BRIDGE_RESET", drc::plan_control_t::REVERT);
  ASSERT_TRUE(wait_for([&] { return behavior.behavior != foothold::atlas_behavior_state_t::BEHAVIOR_FALLEN; }, 2.0));
  spin_for(0.2);
  const int64_t good = commit(stance, {footstep(true, 0.2, -0.13)});
  ASSERT_EQ(outcome_for(good), Outcome::kAccepted);
  ASSERT_TRUE(wait_for([&] { return finished(); }, 3.0));
  EXPECT_EQ(behavior.fall_count, 1);
}

}  // namespace
}  // namespace foothold
