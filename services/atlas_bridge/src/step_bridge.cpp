#include "foothold/atlas_bridge/step_bridge.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "foothold/common/geometry.hpp"

namespace foothold::atlas_bridge {
namespace {

std::string fmt(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

std::string step_name(int k, const PlanStep& step) {
  return "footsteps[" + std::to_string(k) + "] (" + foot_name(step.foot) + ")";
}

bool is_rotation(const Eigen::Matrix3d& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).norm() < 1e-3 &&
         std::abs(R.determinant() - 1.0) < 1e-3;
}

}  // namespace

const char* foot_name(Foot foot) { return foot == Foot::kLeft ? "left" : "right"; }

const char* outcome_name(Outcome outcome) {
  switch (outcome) {
    case Outcome::kNone: return "none";
    case Outcome::kAccepted: return "accepted";
    case Outcome::kRejectedNaN: return "rejected: NaN";
    case Outcome::kRejectedReach: return "rejected: out of reach";
    case Outcome::kRejectedHeight: return "rejected: step height";
    case Outcome::kRejectedWrongFirstFoot: return "rejected: wrong first foot";
    case Outcome::kRejectedMalformed: return "rejected: malformed";
    case Outcome::kRejectedNoState: return "rejected: no fresh robot state";
    case Outcome::kRejectedFallen: return "rejected: robot fallen";
    case Outcome::kRejectedByRobot: return "rejected by the robot";
    case Outcome::kStoppedByRequest: return "stopped on request";
    case Outcome::kStoppedStaleState: return "stopped: stale robot state";
    case Outcome::kFallen: return "fallen";
  }
  return "?";
}

StepBridge::StepBridge(BridgeOptions options) : options_(std::move(options)) {}

void StepBridge::set_status(Execution execution, Outcome outcome, const std::string& detail) {
  status_.execution = execution;
  status_.outcome = outcome;
  status_.detail = detail;
}

bool StepBridge::state_fresh(int64_t now_utime) const {
  return have_state_ && static_cast<double>(now_utime - state_utime_) * 1e-6 <= options_.state_timeout_s;
}

int StepBridge::progress_num_steps() const {
  return plan_.last_index >= plan_.first_index ? plan_.last_index - plan_.first_index + 1 : 0;
}

int StepBridge::progress_current_step() const {
  if (progress_num_steps() == 0) return 0;
  const int index = feedback_.current_step_index >= 0 ? feedback_.current_step_index
                                                      : feedback_.last_completed_index + 1;
  return std::clamp(index - plan_.first_index, 0, progress_num_steps());
}

Controller StepBridge::controller() const {
  if (!have_state_ || !have_feedback_ || fall_latched_) return Controller::kUnknown;
  return feedback_.phase == RobotPhase::kStanding ? Controller::kStanding : Controller::kWalking;
}

// ---------------------------------------------------------------------------------------
// Robot side

Actions StepBridge::on_robot_state(const RobotFeet& feet, int64_t now_utime) {
  Actions actions;
  feet_ = feet;
  have_state_ = true;
  state_utime_ = now_utime;
  return actions;
}

Actions StepBridge::on_feedback(const RobotFeedback& feedback, int64_t now_utime) {
  Actions actions;
  feedback_ = feedback;
  have_feedback_ = true;

  if (feedback.phase == RobotPhase::kSwing && feedback.current_step_index > last_liftoff_index_) {
    last_liftoff_index_ = feedback.current_step_index;
    const auto sent = sent_.find(feedback.current_step_index);
    if (sent != sent_.end()) {
      DoubleSupport ds;
      ds.swing_step_index = sent->first;
      ds.stance_foot = other(sent->second.foot);
      ds.X_W_stance = ds.stance_foot == Foot::kLeft ? feet_.X_WL : feet_.X_WR;
      ds.X_W_landing = sent->second.X_WF;
      ds.swing_s = sent->second.swing_s;
      actions.next_double_support = ds;
      last_standing_announce_utime_ = 0;
    }
    actions.status_changed = true;
  }

  if (plan_.active && feedback.command_rejected && !plan_.acknowledged) {
    plan_.active = false;
    set_status(Execution::kNoPlan, Outcome::kRejectedByRobot,
               "the robot rejected command " + std::to_string(plan_.command_id));
    actions.status_changed = true;
  }
  if (plan_.active && !plan_.acknowledged && feedback.command_id == plan_.command_id) {
    plan_.acknowledged = true;
  }
  if (plan_.active && plan_.acknowledged) {
    if (feedback.last_completed_index >= plan_.last_index) {
      plan_.active = false;
      set_status(Execution::kFinished, Outcome::kAccepted, "plan finished");
      actions.status_changed = true;
    } else {
      const Execution before = status_.execution;
      end_plan_if_robot_stopped();
      actions.status_changed |= status_.execution != before;
    }
  }
  // Forget steps the robot can no longer need (the last one landed stays for splicing).
  while (!sent_.empty() && sent_.begin()->first < feedback.last_completed_index - 1) {
    sent_.erase(sent_.begin());
  }
  (void)now_utime;
  return actions;
}

void StepBridge::end_plan_if_robot_stopped() {
  if (feedback_.phase == RobotPhase::kStanding && feedback_.n_queued == 0) {
    plan_.active = false;
    status_.execution = Execution::kNoPlan;
  }
}

Actions StepBridge::on_behavior(const RobotBehavior& behavior, int64_t now_utime) {
  Actions actions;
  if (!have_behavior_) acknowledged_falls_ = behavior.fall_count;
  have_behavior_ = true;
  robot_falls_ = behavior.fall_count;
  if (reset_pending_ && !behavior.fallen) reset_pending_ = false;
  // A report of the fall just reset, sent before the robot saw the reset, must not latch.
  const bool new_fall =
      behavior.fall_count > acknowledged_falls_ || (behavior.fallen && !reset_pending_);
  if (new_fall && !fall_latched_) {
    fall_latched_ = true;
    fall_reason_ = behavior.fall_reason.empty() ? "no reason given" : behavior.fall_reason;
    plan_.active = false;
    set_status(Execution::kNoPlan, Outcome::kFallen, "the robot fell: " + fall_reason_);
    actions.status_changed = true;
  }
  (void)now_utime;
  return actions;
}

// ---------------------------------------------------------------------------------------
// Stack side

Actions StepBridge::reject(const Plan& plan, Outcome outcome, const std::string& why) {
  Actions actions;
  status_.last_plan_msg_utime = plan.utime;
  // The robot keeps doing what it did: an executing plan goes on.
  set_status(plan_.active ? Execution::kExecuting : Execution::kNoPlan, outcome, why);
  actions.status_changed = true;
  return actions;
}

bool StepBridge::splice_point(Splice* splice, std::string* why) const {
  splice->X_W_left = feet_.X_WL;
  splice->X_W_right = feet_.X_WR;
  const int k = feedback_.current_step_index;
  switch (feedback_.phase) {
    case RobotPhase::kStanding:
      splice->first_index = feedback_.next_step_index_needed;
      return true;
    case RobotPhase::kTransfer: {
      splice->first_index = k;
      const auto sent = sent_.find(k);
      if (sent != sent_.end()) splice->required_foot = sent->second.foot;
      return true;
    }
    case RobotPhase::kSwing: {
      splice->first_index = k + 1;
      const auto sent = sent_.find(k);
      if (sent == sent_.end()) {
        *why = "step " + std::to_string(k) + " is in swing but was not sent by this bridge";
        return false;
      }
      splice->forbidden_foot = sent->second.foot;
      (sent->second.foot == Foot::kLeft ? splice->X_W_left : splice->X_W_right) = sent->second.X_WF;
      return true;
    }
  }
  return false;
}

Outcome StepBridge::check_step(const PlanStep& step, const Eigen::Isometry3d& X_W_stance, int k,
                               std::string* why) const {
  const StepLimits& r = options_.limits;
  const double yaw_stance = yaw_of(X_W_stance.rotation());
  const Eigen::Vector3d d = step.X_WF.translation() - X_W_stance.translation();
  const double forward = std::cos(yaw_stance) * d.x() + std::sin(yaw_stance) * d.y();
  const double lateral = -std::sin(yaw_stance) * d.x() + std::cos(yaw_stance) * d.y();
  const double outward = step.foot == Foot::kLeft ? lateral : -lateral;
  const double dyaw = wrap_angle(yaw_of(step.X_WF.rotation()) - yaw_stance);
  const std::string which = step_name(k, step) + " ";
  if (d.z() > r.max_step_up_m) {
    *why = which + "steps up " + fmt(d.z()) + " m > " + fmt(r.max_step_up_m);
    return Outcome::kRejectedHeight;
  }
  if (-d.z() > r.max_step_down_m) {
    *why = which + "steps down " + fmt(-d.z()) + " m > " + fmt(r.max_step_down_m);
    return Outcome::kRejectedHeight;
  }
  std::string problem;
  if (forward > r.max_forward_m) problem = "forward " + fmt(forward) + " m > " + fmt(r.max_forward_m);
  else if (-forward > r.max_backward_m) problem = "backward " + fmt(-forward) + " m > " + fmt(r.max_backward_m);
  else if (outward < r.min_width_m) problem = "width " + fmt(outward) + " m < " + fmt(r.min_width_m);
  else if (outward > r.max_width_m) problem = "width " + fmt(outward) + " m > " + fmt(r.max_width_m);
  else if (std::abs(dyaw) > r.max_yaw_change_rad)
    problem = "turns " + fmt(dyaw) + " rad > " + fmt(r.max_yaw_change_rad);
  if (problem.empty()) return Outcome::kAccepted;
  *why = which + "is out of reach of the " + foot_name(other(step.foot)) + " foot: " + problem;
  return Outcome::kRejectedReach;
}

Actions StepBridge::on_plan(const Plan& plan, int64_t now_utime) {
  if (fall_latched_) {
    return reject(plan, Outcome::kRejectedFallen,
                  "the robot has fallen (" + fall_reason_ + "); reset it first");
  }
  if (!state_fresh(now_utime) || !have_feedback_) {
    return reject(plan, Outcome::kRejectedNoState,
                  have_state_ ? "robot state is stale" : "no robot state received yet");
  }
  for (std::size_t k = 0; k < plan.steps.size(); ++k) {
    const PlanStep& s = plan.steps[k];
    if (!s.X_WF.matrix().allFinite() || !std::isfinite(s.swing_height_m) ||
        !std::isfinite(s.swing_s) || !std::isfinite(s.transfer_s)) {
      return reject(plan, Outcome::kRejectedNaN,
                    step_name(static_cast<int>(k), s) + " contains NaN or infinity");
    }
    if (!is_rotation(s.X_WF.rotation())) {
      return reject(plan, Outcome::kRejectedMalformed,
                    step_name(static_cast<int>(k), s) + " orientation is not a unit quaternion");
    }
  }
  std::size_t first = 0;
  while (first < plan.steps.size() && plan.steps[first].in_contact) ++first;
  const std::size_t n = plan.steps.size() - first;
  if (n == 0) return reject(plan, Outcome::kRejectedMalformed, "the plan has no steps to take");
  if (static_cast<int>(n) > options_.max_plan_steps) {
    return reject(plan, Outcome::kRejectedMalformed,
                  std::to_string(n) + " steps exceed the limit of " + std::to_string(options_.max_plan_steps));
  }
  for (std::size_t k = first + 1; k < plan.steps.size(); ++k) {
    if (plan.steps[k].foot == plan.steps[k - 1].foot) {
      return reject(plan, Outcome::kRejectedMalformed,
                    step_name(static_cast<int>(k), plan.steps[k]) + " does not alternate feet");
    }
  }

  Splice splice;
  std::string why;
  if (!splice_point(&splice, &why)) return reject(plan, Outcome::kRejectedNoState, why);
  const PlanStep& first_step = plan.steps[first];
  if (splice.forbidden_foot && first_step.foot == *splice.forbidden_foot) {
    return reject(plan, Outcome::kRejectedWrongFirstFoot,
                  std::string("the plan starts with the ") + foot_name(first_step.foot) +
                      " foot, which is in swing (step " + std::to_string(feedback_.current_step_index) +
                      "); it must start with the " + foot_name(other(first_step.foot)) + " foot");
  }
  if (splice.required_foot && first_step.foot != *splice.required_foot) {
    return reject(plan, Outcome::kRejectedWrongFirstFoot,
                  std::string("the plan starts with the ") + foot_name(first_step.foot) +
                      " foot, but the robot is shifting its weight to lift the " +
                      foot_name(*splice.required_foot) + " foot");
  }

  std::vector<RobotStep> steps;
  steps.reserve(n);
  Eigen::Isometry3d X_W_foot[2] = {splice.X_W_left, splice.X_W_right};
  for (std::size_t k = first; k < plan.steps.size(); ++k) {
    const PlanStep& s = plan.steps[k];
    const Outcome outcome =
        check_step(s, X_W_foot[static_cast<int>(other(s.foot))], static_cast<int>(k), &why);
    if (outcome != Outcome::kAccepted) return reject(plan, outcome, why);
    RobotStep step;
    step.index = splice.first_index + static_cast<int>(k - first);
    step.foot = s.foot;
    step.X_WF = s.X_WF;
    step.swing_height_m = s.swing_height_m > 0.0 ? s.swing_height_m : options_.swing_height_m;
    step.swing_s = s.swing_s > 0.0 ? s.swing_s : options_.swing_s;
    step.transfer_s = s.transfer_s > 0.0 ? s.transfer_s : options_.transfer_s;
    if (step.swing_s < options_.min_swing_s || step.transfer_s < options_.min_transfer_s) {
      return reject(plan, Outcome::kRejectedMalformed,
                    step_name(static_cast<int>(k), s) + " timing " + fmt(step.transfer_s) + " + " +
                        fmt(step.swing_s) + " s is faster than the robot's " +
                        fmt(options_.min_transfer_s) + " + " + fmt(options_.min_swing_s) + " s");
    }
    X_W_foot[static_cast<int>(s.foot)] = s.X_WF;
    steps.push_back(step);
  }

  for (const RobotStep& step : steps) sent_[step.index] = step;
  // Indices from an older command that this one does not reach are gone from the robot.
  for (auto it = sent_.upper_bound(steps.back().index); it != sent_.end();) it = sent_.erase(it);
  plan_.active = true;
  plan_.acknowledged = false;
  plan_.command_id = next_command_id_++;
  plan_.first_index = steps.front().index;
  plan_.last_index = steps.back().index;
  stale_stop_ = false;
  status_.last_plan_msg_utime = plan.utime;
  status_.last_plan_start_utime = now_utime;
  set_status(Execution::kExecuting, Outcome::kAccepted,
             "accepted " + std::to_string(steps.size()) + " steps from index " +
                 std::to_string(steps.front().index));
  Actions actions;
  actions.command_id = plan_.command_id;
  actions.step_command = std::move(steps);
  actions.status_changed = true;
  return actions;
}

Actions StepBridge::on_stop(int64_t now_utime) {
  Actions actions;
  actions.behavior = BehaviorRequest::kStop;
  set_status(plan_.active ? Execution::kExecuting : Execution::kNoPlan, Outcome::kStoppedByRequest,
             "STOP_WALKING: stopping at the next double support");
  actions.status_changed = true;
  (void)now_utime;
  return actions;
}

Actions StepBridge::on_reset(int64_t now_utime) {
  Actions actions;
  actions.behavior = BehaviorRequest::kReset;
  fall_latched_ = false;
  stale_stop_ = false;
  plan_.active = false;
  acknowledged_falls_ = robot_falls_;
  reset_pending_ = true;
  set_status(Execution::kNoPlan, Outcome::kNone, "reset");
  actions.status_changed = true;
  (void)now_utime;
  return actions;
}

Actions StepBridge::on_tick(int64_t now_utime) {
  Actions actions;
  const bool walking = plan_.active || (have_feedback_ && feedback_.phase != RobotPhase::kStanding);
  if (have_state_ && walking && !stale_stop_ && !state_fresh(now_utime)) {
    stale_stop_ = true;
    plan_.active = false;
    actions.behavior = BehaviorRequest::kStop;
    set_status(Execution::kNoPlan, Outcome::kStoppedStaleState,
               "robot state is " + fmt(static_cast<double>(now_utime - state_utime_) * 1e-6) +
                   " s old (limit " + fmt(options_.state_timeout_s) + " s): stopping");
    actions.status_changed = true;
  }
  // Standing with nothing queued: announce the stance once on coming to rest, then every
  // standing_announce_period_s, so a continuous planner can start (or restart) from it.
  const bool at_rest = have_state_ && have_feedback_ && !fall_latched_ && !plan_.active &&
                       feedback_.phase == RobotPhase::kStanding && feedback_.n_queued == 0;
  if (at_rest && (last_standing_announce_utime_ == 0 ||
                  static_cast<double>(now_utime - last_standing_announce_utime_) * 1e-6 >=
                      options_.standing_announce_period_s)) {
    DoubleSupport ds;
    ds.standing = true;
    ds.stance_foot = Foot::kLeft;
    ds.X_W_stance = feet_.X_WL;
    ds.X_W_landing = feet_.X_WR;
    actions.next_double_support = ds;
    last_standing_announce_utime_ = now_utime;
  } else if (!at_rest) {
    last_standing_announce_utime_ = 0;
  }
  return actions;
}

}  // namespace foothold::atlas_bridge
