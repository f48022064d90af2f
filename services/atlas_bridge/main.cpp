// atlas-bridge: LCM glue around StepBridge (see README.md for every channel).
//   stack in:  COMMITTED_FOOTSTEP_PLAN, STOP_WALKING, ATLAS_BRIDGE_RESET
//   stack out: EST_ROBOT_STATE, POSE_BODY, FOOT_CONTACT_ESTIMATE, NEXT_EXPECTED_DOUBLE_SUPPORT,
//              FOOTSTEP_PLAN_PROGRESS, PLAN_EXECUTION_STATUS, CONTROLLER_STATUS
//   robot:     ATLAS_STATE, ATLAS_STEP_FEEDBACK, ATLAS_BEHAVIOR_STATE in;
//              ATLAS_STEP_COMMAND, ATLAS_BEHAVIOR_COMMAND out
#include <bot_core/pose_t.hpp>
#include <bot_core/robot_state_t.hpp>
#include <drc/controller_status_t.hpp>
#include <drc/foot_contact_estimate_t.hpp>
#include <drc/footstep_plan_progress_t.hpp>
#include <drc/footstep_plan_t.hpp>
#include <drc/plan_control_t.hpp>
#include <drc/plan_status_t.hpp>
#include <foothold/atlas_behavior_command_t.hpp>
#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_robot_state_t.hpp>
#include <foothold/atlas_step_command_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>

#include <exception>
#include <string>

#include "foothold/atlas_bridge/step_bridge.hpp"
#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace {

using namespace foothold;
using namespace foothold::atlas_bridge;

const char* kUsage =
    "usage: atlas-bridge [--config atlas_bridge.yaml] [--swing-s S] [--transfer-s S]\n"
    "  Runs the bridge between the walking stack and the robot over LCM.\n"
    "  --swing-s / --transfer-s override the step timing used when a plan leaves it at 0.\n";

// Atlas's mass, for the foot force estimate a controller-less robot state lacks.
constexpr double kRobotWeight_N = 155.0 * 9.81;


class BridgeNode {
 public:
  BridgeNode(const BridgeOptions& options, double status_rate_hz) : bridge_(options) {
    node_.subscribe<drc::footstep_plan_t>(
        "COMMITTED_FOOTSTEP_PLAN",
        [this](const drc::footstep_plan_t& msg, const Received&) { on_plan(msg); });
    node_.subscribe<drc::plan_control_t>("STOP_WALKING", [this](const drc::plan_control_t& msg,
                                                                const Received&) {
      require_in_range(msg.control, drc::plan_control_t::PAUSE, drc::plan_control_t::REVERT, "control");
      apply(bridge_.on_stop(now_utime()));
    });
    node_.subscribe<drc::plan_control_t>(
        "ATLAS_BRIDGE_RESET",
        [this](const drc::plan_control_t&, const Received&) { apply(bridge_.on_reset(now_utime())); });
    node_.subscribe<foothold::atlas_robot_state_t>(
        "ATLAS_STATE",
        [this](const foothold::atlas_robot_state_t& msg, const Received&) { on_robot_state(msg); });
    node_.subscribe<foothold::atlas_step_feedback_t>(
        "ATLAS_STEP_FEEDBACK",
        [this](const foothold::atlas_step_feedback_t& msg, const Received&) { on_feedback(msg); });
    node_.subscribe<foothold::atlas_behavior_state_t>(
        "ATLAS_BEHAVIOR_STATE", [this](const foothold::atlas_behavior_state_t& msg, const Received&) {
          RobotBehavior b;
          b.fallen = msg.behavior == foothold::atlas_behavior_state_t::BEHAVIOR_FALLEN;
          b.fall_count = msg.fall_count;
          b.fall_reason = msg.fall_reason;
          apply(bridge_.on_behavior(b, now_utime()));
        });
    node_.every(0.02, [this] { apply(bridge_.on_tick(now_utime())); });
    node_.every(1.0 / status_rate_hz, [this] { publish_status(); });
  }

  int run() {
    publish_status();
    return node_.run();
  }

 private:
  void on_plan(const drc::footstep_plan_t& msg) {
    require_count(msg.num_steps, 10000, "num_steps");
    require_size(msg.footsteps.size(), static_cast<std::size_t>(msg.num_steps), "footsteps");
    Plan plan;
    plan.utime = msg.utime;
    plan.steps.reserve(msg.footsteps.size());
    for (const drc::footstep_t& f : msg.footsteps) {
      PlanStep s;
      s.foot = f.is_right_foot ? Foot::kRight : Foot::kLeft;
      s.X_WF = to_isometry_as_sent(f.pos);
      s.in_contact = f.is_in_contact;
      s.swing_height_m = f.params.step_height > 0.0f ? f.params.step_height : f.params.bdi_lift_height;
      s.swing_s = f.params.bdi_step_duration;
      s.transfer_s = f.params.bdi_sway_duration;
      plan.steps.push_back(s);
    }
    apply(bridge_.on_plan(plan, now_utime()));
  }

  void on_robot_state(const foothold::atlas_robot_state_t& msg) {
    require_size(msg.joint_name.size(), static_cast<std::size_t>(msg.num_joints), "joint_name");
    require_size(msg.joint_position.size(), static_cast<std::size_t>(msg.num_joints), "joint_position");
    RobotFeet feet;
    feet.X_WL = to_isometry(msg.left_foot);
    feet.X_WR = to_isometry(msg.right_foot);
    feet.left_contact = msg.left_contact;
    feet.right_contact = msg.right_contact;
    require(feet.X_WL.matrix().allFinite() && feet.X_WR.matrix().allFinite(), "foot pose is not finite");
    apply(bridge_.on_robot_state(feet, now_utime()));

    bot_core::robot_state_t est{};
    est.utime = msg.utime;
    est.pose = msg.pelvis;
    est.twist = msg.pelvis_twist;
    est.num_joints = msg.num_joints;
    est.joint_name = msg.joint_name;
    est.joint_position = msg.joint_position;
    est.joint_velocity.assign(msg.joint_position.size(), 0.0f);
    est.joint_effort.assign(msg.joint_position.size(), 0.0f);
    const int n_contacts = (msg.left_contact ? 1 : 0) + (msg.right_contact ? 1 : 0);
    const double per_foot_N = n_contacts > 0 ? kRobotWeight_N / n_contacts : 0.0;
    est.force_torque.l_foot_force_z = static_cast<float>(msg.left_contact ? per_foot_N : 0.0);
    est.force_torque.r_foot_force_z = static_cast<float>(msg.right_contact ? per_foot_N : 0.0);
    node_.publish("EST_ROBOT_STATE", est);

    bot_core::pose_t pose = to_pose(to_isometry(msg.pelvis), msg.utime);
    pose.vel[0] = msg.pelvis_twist.linear_velocity.x;
    pose.vel[1] = msg.pelvis_twist.linear_velocity.y;
    pose.vel[2] = msg.pelvis_twist.linear_velocity.z;
    pose.rotation_rate[0] = msg.pelvis_twist.angular_velocity.x;
    pose.rotation_rate[1] = msg.pelvis_twist.angular_velocity.y;
    pose.rotation_rate[2] = msg.pelvis_twist.angular_velocity.z;
    node_.publish("POSE_BODY", pose);

    drc::foot_contact_estimate_t contact{};
    contact.utime = msg.utime;
    contact.detection_method = 0;
    contact.left_contact = msg.left_contact ? 1.0f : 0.0f;
    contact.right_contact = msg.right_contact ? 1.0f : 0.0f;
    node_.publish("FOOT_CONTACT_ESTIMATE", contact);
  }

  void on_feedback(const foothold::atlas_step_feedback_t& msg) {
    require_in_range(msg.step_phase, 0, 2, "step_phase");
    RobotFeedback f;
    f.command_id = msg.command_id;
    f.current_step_index = msg.current_step_index;
    f.next_step_index_needed = msg.next_step_index_needed;
    f.last_completed_index = msg.last_completed_index;
    f.phase = static_cast<RobotPhase>(msg.step_phase);
    f.n_queued = msg.n_queued;
    f.command_rejected = msg.event == foothold::atlas_step_feedback_t::EVENT_COMMAND_REJECTED;
    last_robot_utime_ = msg.utime;
    apply(bridge_.on_feedback(f, now_utime()));
  }

  void apply(const Actions& actions) {
    const int64_t now = now_utime();
    if (actions.step_command) {
      foothold::atlas_step_command_t cmd{};
      cmd.utime = now;
      cmd.command_id = actions.command_id;
      cmd.n_steps = static_cast<int32_t>(actions.step_command->size());
      for (const RobotStep& s : *actions.step_command) {
        foothold::atlas_step_t step{};
        step.index = s.index;
        step.is_right_foot = s.foot == Foot::kRight;
        step.pose = to_position_3d(s.X_WF);
        step.swing_height_m = static_cast<float>(s.swing_height_m);
        step.step_duration_s = static_cast<float>(s.swing_s);
        step.transfer_duration_s = static_cast<float>(s.transfer_s);
        cmd.steps.push_back(step);
      }
      node_.publish("ATLAS_STEP_COMMAND", cmd);
    }
    if (actions.behavior) {
      foothold::atlas_behavior_command_t cmd{};
      cmd.utime = now;
      cmd.behavior = *actions.behavior == BehaviorRequest::kStop
                         ? foothold::atlas_behavior_command_t::BEHAVIOR_STOP
                         : foothold::atlas_behavior_command_t::BEHAVIOR_RESET;
      node_.publish("ATLAS_BEHAVIOR_COMMAND", cmd);
    }
    if (actions.next_double_support) publish_double_support(*actions.next_double_support, now);
    if (actions.status_changed) {
      const Status& s = bridge_.status();
      if (s.detail != last_detail_) {
        if (s.outcome == Outcome::kAccepted || s.outcome == Outcome::kNone) {
          log::info("PLAN_EXECUTION_STATUS: ", s.detail);
        } else {
          log::warn("PLAN_EXECUTION_STATUS: ", outcome_name(s.outcome), ": ", s.detail);
        }
        last_detail_ = s.detail;
      }
      publish_status();
    }
  }

  // Chronological order: the stance foot, then the step now in swing (its id is the step
  // index, params.bdi_step_duration its swing time), so a plan that follows starts with the
  // foot of footsteps[0]: params.leading_foot says which. Standing: left then right foot and
  // LEAD_AUTO (either foot may lead).
  void publish_double_support(const DoubleSupport& ds, int64_t now) {
    drc::footstep_plan_t plan{};
    plan.utime = now;
    plan.num_steps = 2;
    const Eigen::Isometry3d poses[2] = {ds.X_W_stance, ds.X_W_landing};
    const bool right[2] = {ds.stance_foot == Foot::kRight, ds.stance_foot != Foot::kRight};
    for (int k = 0; k < 2; ++k) {
      drc::footstep_t f{};
      f.utime = now;
      f.pos = to_position_3d(poses[k]);
      f.id = ds.standing ? -1 : ds.swing_step_index - 1 + k;
      f.is_right_foot = right[k];
      f.is_in_contact = true;
      f.num_terrain_pts = 0;
      if (!ds.standing && k == 1) f.params.bdi_step_duration = static_cast<float>(ds.swing_s);
      plan.footsteps.push_back(f);
      plan.iris_region_assignments.push_back(-1);
    }
    plan.num_iris_regions = 0;
    plan.params.leading_foot = ds.standing ? drc::footstep_plan_params_t::LEAD_AUTO
                               : ds.stance_foot == Foot::kRight ? drc::footstep_plan_params_t::LEAD_RIGHT
                                                                : drc::footstep_plan_params_t::LEAD_LEFT;
    node_.publish("NEXT_EXPECTED_DOUBLE_SUPPORT", plan);
  }

  void publish_status() {
    const int64_t now = now_utime();
    const Status& s = bridge_.status();
    drc::plan_status_t status{};
    status.utime = now;
    status.execution_status = static_cast<int8_t>(s.execution);
    status.last_plan_msg_utime = s.last_plan_msg_utime;
    status.last_plan_start_utime = s.last_plan_start_utime;
    status.plan_type = static_cast<int8_t>(s.outcome);
    node_.publish("PLAN_EXECUTION_STATUS", status);

    drc::controller_status_t controller{};
    controller.utime = now;
    controller.state = static_cast<int8_t>(bridge_.controller());
    controller.controller_utime = last_robot_utime_;
    node_.publish("CONTROLLER_STATUS", controller);

    drc::footstep_plan_progress_t progress{};
    progress.utime = now;
    progress.num_steps = bridge_.progress_num_steps();
    progress.current_step = bridge_.progress_current_step();
    node_.publish("FOOTSTEP_PLAN_PROGRESS", progress);
  }

  LcmNode node_;
  StepBridge bridge_;
  int64_t last_robot_utime_ = 0;
  std::string last_detail_;
};

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("atlas-bridge");
  const Args args =
      Args::parse_or_exit(argc, argv, {"--config", "--swing-s", "--transfer-s"}, {}, kUsage);
  try {
    const Config config = Config::load(args.get("--config", config_path("atlas_bridge.yaml")));
    BridgeOptions options = load_bridge_options(config);
    options.swing_s = args.get_double("--swing-s", options.swing_s);
    options.transfer_s = args.get_double("--transfer-s", options.transfer_s);
    if (!(options.swing_s >= options.min_swing_s && options.transfer_s >= options.min_transfer_s)) {
      log::error("--swing-s / --transfer-s must be at least ", options.min_swing_s, " / ",
                 options.min_transfer_s, " s");
      return 2;
    }
    const double rate_hz = config.get<double>("status_rate_hz", 10.0);
    if (!(rate_hz >= 1.0 && rate_hz <= 100.0)) config.fail("status_rate_hz", "must be in [1, 100]");
    BridgeNode node(options, rate_hz);
    return node.run();
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
