// A kinematic model of Atlas's stepping controller (the BDI "step" behaviour) on a terrain
// course: a queue of steps, each a weight transfer then a swing; a queue that can be replaced
// while walking; a robot that falls, and says why, when a foot lands badly.
//
// The core is driven by an explicit clock (step(dt_s)) so tests run faster than real time;
// atlas-sim's main runs it against the wall clock and speaks LCM.
//
// Frames: world W is the course frame, z up. Commands and reported state are in the robot's
// estimated world frame, which equals W unless pose drift is enabled.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "foothold/atlas_sim/foot_contact.hpp"
#include "foothold/common/terrain_course.hpp"

namespace foothold {
class Config;
}

namespace foothold::atlas_sim {

enum class Foot { kLeft = 0, kRight = 1 };
inline Foot other(Foot foot) { return foot == Foot::kLeft ? Foot::kRight : Foot::kLeft; }
const char* foot_name(Foot foot);

/// What the robot can physically do in one step, measured from the stance foot (the one that
/// stays down) in its heading frame. Looser than the planner's limits: these are where the
/// real robot would topple, not where it is comfortable.
struct ReachLimits {
  double max_forward_m = 0.45;
  double max_backward_m = 0.30;
  double min_width_m = 0.10;        // lateral, towards the stepping foot's own side
  double max_width_m = 0.50;
  double max_step_up_m = 0.30;
  double max_step_down_m = 0.30;
  double max_yaw_change_rad = 0.70; // |heading of new foot - heading of stance foot|
};

struct SimOptions {
  ContactOptions contact;
  ReachLimits reach;
  double min_support_fraction = 0.90;  // of the sole on one planar face, else a fall
  double max_slope_deg = 25.0;         // landing face steeper than this: a fall
  // Timing. A step that asks for 0 gets the defaults (the thesis' 4 s per step); shorter
  // than the minimum is refused.
  double default_swing_s = 3.0;
  double default_transfer_s = 1.0;
  double min_swing_s = 0.6;
  double min_transfer_s = 0.2;
  double default_swing_height_m = 0.10;
  double max_swing_height_m = 0.50;
  int max_queue = 100;                 // steps one command may carry
  // Body model.
  double stance_width_m = 0.26;        // start stance, between sole centres
  double pelvis_height_m = 0.85;       // above the mean sole height
  double weight_shift = 0.6;           // how far the pelvis moves over the stance foot, 0..1
  // Estimated-pose drift (off by default): after every step the estimate's error grows by
  // drift_per_m of the distance the foot moved (a scale error along the motion) and by
  // drift_yaw_rad_per_m of it in heading.
  bool drift_enabled = false;
  double drift_per_m = 0.01;
  double drift_yaw_rad_per_m = 0.005;
};

/// Reads SimOptions from a config (keys as in config/atlas_sim.yaml); absent keys keep their
/// defaults; invalid values throw ConfigError naming the key.
SimOptions load_sim_options(const Config& config);

/// One step for the controller (the robot-level atlas_step_t).
struct StepTarget {
  int index = 0;                       // consecutive, 0-based since start
  Foot foot = Foot::kLeft;
  Eigen::Isometry3d X_WF = Eigen::Isometry3d::Identity();  // target sole frame (estimated W)
  double swing_height_m = 0.0;         // 0: default
  double swing_s = 0.0;                // 0: default
  double transfer_s = 0.0;             // 0: default
};

enum class Phase { kStanding = 0, kTransfer = 1, kSwing = 2 };
enum class Behavior { kStand = 0, kStep = 1, kStopping = 2, kFallen = 3 };
enum class BehaviorRequest { kStand, kStep, kStop, kReset };
enum class FallReason { kNone = 0, kSupport = 1, kReach = 2, kSwingCollision = 3, kSlope = 4,
                        kNoGround = 5 };

struct StepEvent {
  enum class Type { kLiftoff, kTouchdown, kCommandRejected, kFall };
  Type type;
  int step_index = -1;
  double time_s = 0.0;                 // simulation time of the event
  std::string detail;                  // rejection or fall reason, plain words
};

/// The controller's stepping progress (atlas_step_feedback_t without the event).
struct Feedback {
  int64_t command_id = -1;             // last accepted command, -1 none
  int current_step_index = -1;         // in transfer or swing, -1 standing
  int next_step_index_needed = 0;      // first index a new command must start with
  int last_completed_index = -1;
  Phase phase = Phase::kStanding;
  int n_queued = 0;                    // accepted, not yet touched down (includes current)
};

struct BehaviorState {
  Behavior behavior = Behavior::kStand;
  int fall_count = 0;
  FallReason fall_reason = FallReason::kNone;
  std::string fall_detail;             // last fall in plain words, empty when none
};

/// The robot as its own state estimator reports it (estimated W).
struct RobotState {
  double time_s = 0.0;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();  // pelvis
  Eigen::Vector3d v_WP = Eigen::Vector3d::Zero();          // pelvis velocity, m/s
  Eigen::Vector3d w_WP = Eigen::Vector3d::Zero();          // pelvis angular rate, rad/s
  Eigen::Isometry3d X_WL = Eigen::Isometry3d::Identity();  // left sole
  Eigen::Isometry3d X_WR = Eigen::Isometry3d::Identity();  // right sole
  bool left_contact = true;
  bool right_contact = true;
};

class SteppingSim {
 public:
  /// Stands the robot on the course's start stance, each foot settled on what is under it.
  /// `world` must outlive the simulator.
  SteppingSim(const terrain::World& world, SimOptions options);

  /// Advances the simulation by dt_s >= 0 seconds; phase changes inside the interval happen
  /// at their exact times.
  void step(double dt_s);

  /// Offers a new queue. Accepted when the steps are finite, consecutive, alternating, within
  /// the timing limits, start at next_step_index_needed and (while walking) with the foot
  /// other than the step in swing or the one that just landed. An accepted command replaces
  /// every queued step from next_step_index_needed on (an empty one just drops them) and puts
  /// the robot in the step behaviour. Returns false with `why` and a kCommandRejected event
  /// otherwise.
  bool submit(int64_t command_id, const std::vector<StepTarget>& steps, std::string* why);

  /// kStop and kStand finish a step in swing, drop the queue and stand (a transfer is undone
  /// at once); kStep resumes executing the queue; kReset clears a fall and stands the robot up
  /// at the stance it had before the failed step.
  void request(BehaviorRequest request);

  double time_s() const { return time_s_; }
  const Feedback& feedback() const { return feedback_; }
  const BehaviorState& behavior() const { return behavior_; }
  /// The state in the estimated world frame (what the robot publishes).
  RobotState state() const;
  /// The true sole poses (for tests and ground truth).
  const Eigen::Isometry3d& true_foot(Foot foot) const { return X_W_foot_[index(foot)]; }
  /// Events since the last call, oldest first.
  std::vector<StepEvent> take_events();

 private:
  static int index(Foot foot) { return foot == Foot::kLeft ? 0 : 1; }
  double swing_s(const StepTarget& step) const;
  double transfer_s(const StepTarget& step) const;
  void start_next_step_or_stand();
  void begin_swing();
  void finish_swing();
  void fall(FallReason reason, const std::string& detail);
  bool check_reach(const StepTarget& step, const Eigen::Isometry3d& X_W_target,
                   std::string* why) const;
  void update_body(double dt_s);
  void add_event(StepEvent::Type type, int step_index, std::string detail = {});
  Eigen::Isometry3d to_true(const Eigen::Isometry3d& X_est) const { return X_true_est_ * X_est; }
  void sync_feedback();

  const terrain::World* world_;
  SimOptions options_;
  double time_s_ = 0.0;
  Eigen::Isometry3d X_W_foot_[2];          // true sole poses
  bool contact_[2] = {true, true};
  std::vector<StepTarget> queue_;          // front is the current step when walking
  Phase phase_ = Phase::kStanding;
  double phase_start_s_ = 0.0;
  double phase_duration_s_ = 0.0;
  std::optional<Foot> locked_foot_;        // foot of the step in swing or the one just landed
  // The step in swing: where it started, where it will land (true W), its apex.
  Eigen::Isometry3d X_W_liftoff_ = Eigen::Isometry3d::Identity();
  Landing landing_;
  double apex_z_m_ = 0.0;
  double collision_s_ = -1.0;              // swing phase at which the path hits a box
  Eigen::Isometry3d X_W_stance_before_[2]; // feet before the current step, for reset
  Eigen::Isometry3d X_est_true_ = Eigen::Isometry3d::Identity();  // true W -> estimated W
  Eigen::Isometry3d X_true_est_ = Eigen::Isometry3d::Identity();  // its inverse
  Feedback feedback_;
  BehaviorState behavior_;
  std::vector<StepEvent> events_;
  // Pelvis, true W.
  Eigen::Isometry3d X_WP_ = Eigen::Isometry3d::Identity();
  Eigen::Vector3d v_WP_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_WP_ = Eigen::Vector3d::Zero();
};

}  // namespace foothold::atlas_sim
