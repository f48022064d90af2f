// The decisions of atlas-bridge, the one process between the walking stack and the robot:
// which committed plans reach the robot and how they are spliced into what it is doing,
// when stepping must stop, and what the stack is told. Plain C++ (no LCM): main.cpp decodes
// messages into these types, calls StepBridge and publishes what it returns.
//
// Splicing follows the Atlas stepping behaviour: a new plan replaces the robot's queued
// steps after the one in swing (the step in swing is never changed) and must start with the
// other foot. While a step is still in weight transfer it is replaced too, so the new plan
// must then start with that step's foot.
//
// Frames: everything is in the robot's estimated world frame (what ATLAS_STATE reports).
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace foothold {
class Config;
}

namespace foothold::atlas_bridge {

enum class Foot { kLeft = 0, kRight = 1 };
inline Foot other(Foot foot) { return foot == Foot::kLeft ? Foot::kRight : Foot::kLeft; }
const char* foot_name(Foot foot);

/// Safety limits on a plan, each step measured from the previous step of the other foot
/// (the first from the robot's current stance) in that foot's heading frame.
struct StepLimits {
  double max_forward_m = 0.40;
  double max_backward_m = 0.25;
  double min_width_m = 0.14;           // lateral, towards the stepping foot's own side
  double max_width_m = 0.48;
  double max_step_up_m = 0.28;
  double max_step_down_m = 0.28;
  double max_yaw_change_rad = 0.60;
};

struct BridgeOptions {
  StepLimits limits;
  int max_plan_steps = 40;
  double state_timeout_s = 0.25;       // robot state older than this stops stepping
  double standing_announce_period_s = 1.0;  // NEXT_EXPECTED_DOUBLE_SUPPORT while standing
  // Timing for plan steps whose params leave it at 0 (the thesis' 4 s step), and the
  // fastest the robot accepts.
  double swing_s = 3.0;
  double transfer_s = 1.0;
  double swing_height_m = 0.10;
  double min_swing_s = 0.6;
  double min_transfer_s = 0.2;
};

/// Reads BridgeOptions (keys as in config/atlas_bridge.yaml); absent keys keep the defaults.
BridgeOptions load_bridge_options(const Config& config);

/// One footstep of a committed plan (drc.footstep_t).
struct PlanStep {
  Foot foot = Foot::kLeft;
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();  // sole frame
  bool in_contact = false;             // a stance foot the plan starts from, not a step to take
  double swing_height_m = 0.0;         // 0: BridgeOptions default
  double swing_s = 0.0;
  double transfer_s = 0.0;
};

struct Plan {
  int64_t utime = 0;
  std::vector<PlanStep> steps;         // leading in_contact steps are the starting stance
};

/// One step for the robot (foothold.atlas_step_t).
struct RobotStep {
  int index = 0;
  Foot foot = Foot::kLeft;
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();
  double swing_height_m = 0.0;
  double swing_s = 0.0;
  double transfer_s = 0.0;
};

enum class RobotPhase { kStanding = 0, kTransfer = 1, kSwing = 2 };

/// foothold.atlas_step_feedback_t.
struct RobotFeedback {
  int64_t command_id = -1;
  int current_step_index = -1;
  int next_step_index_needed = 0;
  int last_completed_index = -1;
  RobotPhase phase = RobotPhase::kStanding;
  int n_queued = 0;
  bool command_rejected = false;       // this message reports a rejected command
};

/// The feet from foothold.atlas_robot_state_t.
struct RobotFeet {
  Eigen::Isometry3d X_WL = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();
  bool left_contact = true;
  bool right_contact = true;
};

/// foothold.atlas_behavior_state_t.
struct RobotBehavior {
  bool fallen = false;
  int fall_count = 0;
  std::string fall_reason;
};

/// Why the bridge is in its state; published as plan_status_t.plan_type.
enum class Outcome : int8_t {
  kNone = 0,                // no plan yet, or reset
  kAccepted = 1,
  kRejectedNaN = 2,
  kRejectedReach = 3,
  kRejectedHeight = 4,
  kRejectedWrongFirstFoot = 5,
  kRejectedMalformed = 6,   // no steps, too many, not alternating, bad timing
  kRejectedNoState = 7,     // no robot state, or it is stale
  kRejectedFallen = 8,
  kRejectedByRobot = 9,
  kStoppedByRequest = 10,
  kStoppedStaleState = 11,
  kFallen = 12,
};
const char* outcome_name(Outcome outcome);

enum class Execution : int8_t { kExecuting = 0, kFinished = 1, kNoPlan = 2 };
enum class Controller : int8_t { kUnknown = 0, kStanding = 1, kWalking = 2 };

struct Status {
  Execution execution = Execution::kNoPlan;
  Outcome outcome = Outcome::kNone;
  std::string detail;                  // plain words, for the log
  int64_t last_plan_msg_utime = 0;     // utime of the last plan handled (accepted or not)
  int64_t last_plan_start_utime = 0;   // when the last accepted plan was sent to the robot
};

/// The stance expected once the step now in swing lands (NEXT_EXPECTED_DOUBLE_SUPPORT), or,
/// when `standing`, the stance the robot stands in (announced on coming to rest and then
/// periodically, so a planner can start from it).
struct DoubleSupport {
  bool standing = false;
  int swing_step_index = 0;
  Foot stance_foot = Foot::kLeft;      // the foot that stays down (standing: the left foot)
  Eigen::Isometry3d X_W_stance = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d X_W_landing = Eigen::Isometry3d::Identity();  // the swing foot's target
                                                                  // (standing: the right foot)
  double swing_s = 0.0;                // swing duration of the step in swing, seconds
};

enum class BehaviorRequest { kStop, kReset };

/// What the caller must send after an input.
struct Actions {
  std::optional<std::vector<RobotStep>> step_command;  // ATLAS_STEP_COMMAND
  int64_t command_id = 0;
  std::optional<BehaviorRequest> behavior;             // ATLAS_BEHAVIOR_COMMAND
  std::optional<DoubleSupport> next_double_support;
  bool status_changed = false;                         // publish status and progress now
};

class StepBridge {
 public:
  explicit StepBridge(BridgeOptions options);

  // Robot side. now_utime is the bridge's clock when the message arrived.
  Actions on_robot_state(const RobotFeet& feet, int64_t now_utime);
  Actions on_feedback(const RobotFeedback& feedback, int64_t now_utime);
  Actions on_behavior(const RobotBehavior& behavior, int64_t now_utime);

  // Stack side.
  /// Validates and splices a committed plan; a rejection leaves what the robot is doing
  /// untouched and says why in status().
  Actions on_plan(const Plan& plan, int64_t now_utime);
  /// STOP_WALKING: the robot finishes the step in swing and stands (next double support).
  Actions on_stop(int64_t now_utime);
  /// Clears a latched fall or stale-state stop and stands the robot up again.
  Actions on_reset(int64_t now_utime);
  /// Watchdogs and the standing announcement; call at >= 20 Hz.
  Actions on_tick(int64_t now_utime);

  const Status& status() const { return status_; }
  /// FOOTSTEP_PLAN_PROGRESS: steps in the executing plan and the index in it of the step
  /// being executed (steps completed when standing).
  int progress_num_steps() const;
  int progress_current_step() const;
  Controller controller() const;
  bool fall_latched() const { return fall_latched_; }

 private:
  struct ActivePlan {
    bool active = false;
    bool acknowledged = false;         // the robot reported our command id
    int64_t command_id = 0;
    int first_index = 0;
    int last_index = -1;
  };
  struct Splice {
    int first_index = 0;
    std::optional<Foot> required_foot; // the first step's foot, when it is forced
    std::optional<Foot> forbidden_foot;
    Eigen::Isometry3d X_W_left = Eigen::Isometry3d::Identity();   // stance the plan starts from
    Eigen::Isometry3d X_W_right = Eigen::Isometry3d::Identity();
  };
  bool state_fresh(int64_t now_utime) const;
  bool splice_point(Splice* splice, std::string* why) const;
  Outcome check_step(const PlanStep& step, const Eigen::Isometry3d& X_W_stance, int k,
                     std::string* why) const;
  Actions reject(const Plan& plan, Outcome outcome, const std::string& why);
  void set_status(Execution execution, Outcome outcome, const std::string& detail);
  void end_plan_if_robot_stopped();

  BridgeOptions options_;
  Status status_;
  ActivePlan plan_;
  std::map<int, RobotStep> sent_;      // steps sent to the robot, by index
  int64_t next_command_id_ = 1;
  bool have_state_ = false;
  int64_t state_utime_ = 0;            // when the last robot state arrived
  RobotFeet feet_;
  bool have_feedback_ = false;
  RobotFeedback feedback_;
  int last_liftoff_index_ = -1;
  int64_t last_standing_announce_utime_ = 0;  // 0: not standing since the last announcement
  bool have_behavior_ = false;
  int robot_falls_ = 0;               // the robot's fall count, last reported
  int acknowledged_falls_ = 0;        // falls that were reset
  bool fall_latched_ = false;
  bool reset_pending_ = false;         // reset sent, the robot has not stood up yet
  std::string fall_reason_;
  bool stale_stop_ = false;            // the watchdog stopped the robot
};

}  // namespace foothold::atlas_bridge
