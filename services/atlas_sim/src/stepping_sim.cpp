#include "foothold/atlas_sim/stepping_sim.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "foothold/common/geometry.hpp"

namespace foothold::atlas_sim {
namespace {

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

// A z_from above everything on the course, for dropping feet from the sky.
double z_above_course(const terrain::Course& course) {
  double z = course.ground_z;
  for (const terrain::Box& box : course.boxes) {
    z = std::max(z, box.center_W.z() + 0.5 * box.size.norm());
  }
  return z + 1.0;
}

bool finite_pose(const Eigen::Isometry3d& X) {
  return X.matrix().allFinite() && std::abs(X.linear().determinant() - 1.0) < 1e-3 &&
         (X.linear().transpose() * X.linear() - Eigen::Matrix3d::Identity()).norm() < 1e-3;
}

std::string fmt(double value) {
  std::ostringstream out;
  out.precision(3);
  out << value;
  return out.str();
}

}  // namespace

const char* foot_name(Foot foot) { return foot == Foot::kLeft ? "left" : "right"; }

SteppingSim::SteppingSim(const terrain::World& world, SimOptions options)
    : world_(&world), options_(std::move(options)) {
  const terrain::Course& course = world.course();
  const double c = std::cos(course.start_yaw_rad), s = std::sin(course.start_yaw_rad);
  const double half = 0.5 * options_.stance_width_m;
  const double z_from = z_above_course(course);
  for (Foot foot : {Foot::kLeft, Foot::kRight}) {
    const double side = foot == Foot::kLeft ? half : -half;
    const double x = course.start_x - s * side, y = course.start_y + c * side;
    const Landing landing = settle_foot(world, options_.contact, x, y, course.start_yaw_rad, z_from);
    if (!landing.found) {
      throw std::runtime_error(course.source + ": nothing under the " + foot_name(foot) +
                               " foot of the start stance");
    }
    X_W_foot_[index(foot)] = landing.X_WF;
    X_W_stance_before_[index(foot)] = landing.X_WF;
  }
  update_body(0.0);
  sync_feedback();
}

double SteppingSim::swing_s(const StepTarget& step) const {
  return step.swing_s > 0.0 ? step.swing_s : options_.default_swing_s;
}
double SteppingSim::transfer_s(const StepTarget& step) const {
  return step.transfer_s > 0.0 ? step.transfer_s : options_.default_transfer_s;
}

void SteppingSim::step(double dt_s) {
  if (!(dt_s >= 0.0)) throw std::invalid_argument("SteppingSim::step: dt_s must be >= 0");
  const double t_end = time_s_ + dt_s;
  for (;;) {
    if (phase_ == Phase::kStanding) {
      if (behavior_.behavior == Behavior::kStep && !queue_.empty()) {
        start_next_step_or_stand();
        continue;
      }
      break;
    }
    if (phase_ == Phase::kSwing && collision_s_ >= 0.0) {
      const double t_hit = phase_start_s_ + collision_s_ * phase_duration_s_;
      if (t_hit <= t_end) {
        time_s_ = t_hit;
        X_W_foot_[index(queue_.front().foot)] =
            swing_pose(X_W_liftoff_, landing_.X_WF, apex_z_m_, collision_s_);
        fall(FallReason::kSwingCollision,
             std::string("the ") + foot_name(queue_.front().foot) + " foot hit a box during the swing of step " +
                 std::to_string(queue_.front().index));
        continue;
      }
    }
    const double t_phase_end = phase_start_s_ + phase_duration_s_;
    if (t_phase_end > t_end) break;
    time_s_ = t_phase_end;
    if (phase_ == Phase::kTransfer) {
      begin_swing();
    } else {
      finish_swing();
    }
  }
  time_s_ = t_end;
  update_body(dt_s);
  sync_feedback();
}

void SteppingSim::start_next_step_or_stand() {
  if (behavior_.behavior == Behavior::kStopping) {
    queue_.clear();
    behavior_.behavior = Behavior::kStand;
  }
  if (behavior_.behavior == Behavior::kStep && !queue_.empty()) {
    phase_ = Phase::kTransfer;
    phase_start_s_ = time_s_;
    phase_duration_s_ = transfer_s(queue_.front());
    X_W_stance_before_[0] = X_W_foot_[0];
    X_W_stance_before_[1] = X_W_foot_[1];
    return;
  }
  phase_ = Phase::kStanding;
  locked_foot_.reset();
}

void SteppingSim::begin_swing() {
  const StepTarget& step = queue_.front();
  const Eigen::Isometry3d X_W_target = to_true(step.X_WF);
  const Eigen::Isometry3d& X_W_from = X_W_foot_[index(step.foot)];
  const double swing_height =
      step.swing_height_m > 0.0 ? step.swing_height_m : options_.default_swing_height_m;
  // The controller plans its apex from where it believes the foot will land; the terrain
  // decides where it really does.
  apex_z_m_ = std::max(X_W_from.translation().z(), X_W_target.translation().z()) + swing_height;
  landing_ = settle_foot(*world_, options_.contact, X_W_target.translation().x(),
                         X_W_target.translation().y(), yaw_of(X_W_target.rotation()),
                         apex_z_m_ + 0.3);

  std::string why;
  if (!check_reach(step, landing_.found ? landing_.X_WF : X_W_target, &why)) {
    fall(FallReason::kReach, why);
    return;
  }
  X_W_liftoff_ = X_W_from;
  collision_s_ = first_swing_collision(*world_, options_.contact, X_W_liftoff_,
                                       landing_.found ? landing_.X_WF : X_W_target, apex_z_m_);
  if (!landing_.found) landing_.X_WF = X_W_target;
  phase_ = Phase::kSwing;
  phase_start_s_ = time_s_;
  phase_duration_s_ = swing_s(step);
  contact_[index(step.foot)] = false;
  locked_foot_ = step.foot;
  add_event(StepEvent::Type::kLiftoff, step.index);
}

bool SteppingSim::check_reach(const StepTarget& step, const Eigen::Isometry3d& X_W_target,
                              std::string* why) const {
  const Eigen::Isometry3d& X_W_stance = X_W_foot_[index(other(step.foot))];
  const double yaw_stance = yaw_of(X_W_stance.rotation());
  const Eigen::Vector3d d = X_W_target.translation() - X_W_stance.translation();
  const double forward = std::cos(yaw_stance) * d.x() + std::sin(yaw_stance) * d.y();
  const double lateral = -std::sin(yaw_stance) * d.x() + std::cos(yaw_stance) * d.y();
  const double outward = step.foot == Foot::kLeft ? lateral : -lateral;
  const double dyaw = wrap_angle(yaw_of(X_W_target.rotation()) - yaw_stance);
  const ReachLimits& r = options_.reach;
  std::string problem;
  if (forward > r.max_forward_m) problem = "forward " + fmt(forward) + " m > " + fmt(r.max_forward_m);
  else if (-forward > r.max_backward_m) problem = "backward " + fmt(-forward) + " m > " + fmt(r.max_backward_m);
  else if (outward < r.min_width_m) problem = "width " + fmt(outward) + " m < " + fmt(r.min_width_m);
  else if (outward > r.max_width_m) problem = "width " + fmt(outward) + " m > " + fmt(r.max_width_m);
  else if (d.z() > r.max_step_up_m) problem = "step up " + fmt(d.z()) + " m > " + fmt(r.max_step_up_m);
  else if (-d.z() > r.max_step_down_m) problem = "step down " + fmt(-d.z()) + " m > " + fmt(r.max_step_down_m);
  else if (std::abs(dyaw) > r.max_yaw_change_rad) problem = "yaw change " + fmt(dyaw) + " rad > " + fmt(r.max_yaw_change_rad);
  if (problem.empty()) return true;
  *why = "step " + std::to_string(step.index) + " (" + foot_name(step.foot) +
         ") is out of reach: " + problem;
  return false;
}

void SteppingSim::finish_swing() {
  const StepTarget step = queue_.front();
  const int i = index(step.foot);
  X_W_foot_[i] = landing_.X_WF;
  contact_[i] = true;
  const std::string which = "step " + std::to_string(step.index) + " (" + foot_name(step.foot) + ")";
  if (!landing_.found) {
    fall(FallReason::kNoGround, which + " found nothing under the foot");
    return;
  }
  if (landing_.slope_deg > options_.max_slope_deg) {
    fall(FallReason::kSlope, which + " landed on a face sloped " + fmt(landing_.slope_deg) +
                                 " deg > " + fmt(options_.max_slope_deg));
    return;
  }
  if (landing_.support_fraction < options_.min_support_fraction) {
    fall(FallReason::kSupport, which + " has " + fmt(100.0 * landing_.support_fraction) +
                                   " % of the sole on one face < " +
                                   fmt(100.0 * options_.min_support_fraction) + " %");
    return;
  }
  if (options_.drift_enabled) {
    const Eigen::Vector3d p = landing_.X_WF.translation();
    const Eigen::Vector3d d = p - X_W_liftoff_.translation();
    const double yaw = options_.drift_yaw_rad_per_m * d.head<2>().norm();
    Eigen::Isometry3d delta = Eigen::Isometry3d::Identity();
    delta.translate(options_.drift_per_m * d + p);
    delta.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
    delta.translate(-p);
    X_est_true_ = delta * X_est_true_;
    X_true_est_ = X_est_true_.inverse();
  }
  queue_.erase(queue_.begin());
  feedback_.last_completed_index = step.index;
  locked_foot_ = step.foot;
  add_event(StepEvent::Type::kTouchdown, step.index);
  start_next_step_or_stand();
}

void SteppingSim::fall(FallReason reason, const std::string& detail) {
  const int step_index = queue_.empty() ? -1 : queue_.front().index;
  queue_.clear();
  phase_ = Phase::kStanding;
  collision_s_ = -1.0;
  locked_foot_.reset();
  contact_[0] = contact_[1] = true;
  behavior_.behavior = Behavior::kFallen;
  behavior_.fall_count += 1;
  behavior_.fall_reason = reason;
  behavior_.fall_detail = detail;
  add_event(StepEvent::Type::kFall, step_index, detail);
}

bool SteppingSim::submit(int64_t command_id, const std::vector<StepTarget>& steps,
                         std::string* why) {
  std::string problem;
  const int needed = feedback_.next_step_index_needed;
  if (behavior_.behavior == Behavior::kFallen) {
    problem = "the robot has fallen (" + behavior_.fall_detail + "); reset it first";
  } else if (static_cast<int>(steps.size()) > options_.max_queue) {
    problem = std::to_string(steps.size()) + " steps exceed the queue limit of " +
              std::to_string(options_.max_queue);
  } else if (!steps.empty() && steps.front().index != needed) {
    problem = "first step has index " + std::to_string(steps.front().index) +
              ", the controller needs " + std::to_string(needed);
  } else if (!steps.empty() && locked_foot_ && steps.front().foot == *locked_foot_) {
    problem = std::string("first step is for the ") + foot_name(steps.front().foot) +
              " foot, which just stepped; it must be the other foot";
  }
  for (std::size_t k = 0; problem.empty() && k < steps.size(); ++k) {
    const StepTarget& t = steps[k];
    const std::string which = "step " + std::to_string(t.index);
    if (!finite_pose(t.X_WF)) problem = which + ": pose is not finite or not a rotation";
    else if (!std::isfinite(t.swing_s) || (t.swing_s != 0.0 && t.swing_s < options_.min_swing_s))
      problem = which + ": swing " + fmt(t.swing_s) + " s is shorter than " + fmt(options_.min_swing_s) + " s";
    else if (!std::isfinite(t.transfer_s) || (t.transfer_s != 0.0 && t.transfer_s < options_.min_transfer_s))
      problem = which + ": transfer " + fmt(t.transfer_s) + " s is shorter than " + fmt(options_.min_transfer_s) + " s";
    else if (!(t.swing_height_m >= 0.0 && t.swing_height_m <= options_.max_swing_height_m))
      problem = which + ": swing height " + fmt(t.swing_height_m) + " m outside [0, " + fmt(options_.max_swing_height_m) + "]";
    else if (k > 0 && t.index != steps[k - 1].index + 1)
      problem = which + ": indices must be consecutive";
    else if (k > 0 && t.foot == steps[k - 1].foot)
      problem = which + ": feet must alternate";
  }
  if (!problem.empty()) {
    if (why) *why = problem;
    add_event(StepEvent::Type::kCommandRejected, steps.empty() ? -1 : steps.front().index, problem);
    return false;
  }

  if (phase_ == Phase::kSwing) {
    queue_.resize(1);
  } else {
    queue_.clear();
  }
  queue_.insert(queue_.end(), steps.begin(), steps.end());
  if (phase_ == Phase::kTransfer) {
    if (queue_.empty()) {
      phase_ = Phase::kStanding;
      locked_foot_.reset();
    } else {
      phase_duration_s_ = transfer_s(queue_.front());
    }
  }
  behavior_.behavior = Behavior::kStep;
  feedback_.command_id = command_id;
  sync_feedback();
  return true;
}

void SteppingSim::request(BehaviorRequest request) {
  if (behavior_.behavior == Behavior::kFallen) {
    if (request != BehaviorRequest::kReset) return;
    X_W_foot_[0] = X_W_stance_before_[0];
    X_W_foot_[1] = X_W_stance_before_[1];
    behavior_.behavior = Behavior::kStand;
    update_body(0.0);
    sync_feedback();
    return;
  }
  switch (request) {
    case BehaviorRequest::kStep:
      behavior_.behavior = Behavior::kStep;
      break;
    case BehaviorRequest::kReset:  // nothing to reset
      break;
    case BehaviorRequest::kStop:
    case BehaviorRequest::kStand:
      if (phase_ == Phase::kSwing) {
        queue_.resize(1);
        behavior_.behavior = Behavior::kStopping;
      } else {
        queue_.clear();
        phase_ = Phase::kStanding;
        locked_foot_.reset();
        behavior_.behavior = Behavior::kStand;
      }
      break;
  }
  sync_feedback();
}

std::vector<StepEvent> SteppingSim::take_events() {
  std::vector<StepEvent> out;
  out.swap(events_);
  return out;
}

void SteppingSim::add_event(StepEvent::Type type, int step_index, std::string detail) {
  events_.push_back(StepEvent{type, step_index, time_s_, std::move(detail)});
}

void SteppingSim::sync_feedback() {
  const bool walking = phase_ != Phase::kStanding && !queue_.empty();
  feedback_.phase = phase_;
  feedback_.current_step_index = walking ? queue_.front().index : -1;
  if (phase_ == Phase::kSwing) {
    feedback_.next_step_index_needed = queue_.front().index + 1;
  } else if (phase_ == Phase::kTransfer) {
    feedback_.next_step_index_needed = queue_.front().index;
  } else {
    feedback_.next_step_index_needed = feedback_.last_completed_index + 1;
  }
  feedback_.n_queued = static_cast<int>(queue_.size());
}

void SteppingSim::update_body(double dt_s) {
  if (phase_ == Phase::kSwing) {
    const double s = (time_s_ - phase_start_s_) / phase_duration_s_;
    X_W_foot_[index(queue_.front().foot)] = swing_pose(X_W_liftoff_, landing_.X_WF, apex_z_m_, s);
  }
  const Eigen::Vector3d pL = X_W_foot_[0].translation(), pR = X_W_foot_[1].translation();
  Eigen::Vector3d support = 0.5 * (pL + pR);
  if (phase_ != Phase::kStanding) {
    const Foot stepping = queue_.front().foot;
    const Eigen::Vector3d stance = X_W_foot_[index(other(stepping))].translation();
    const double u = phase_duration_s_ > 0.0 ? (time_s_ - phase_start_s_) / phase_duration_s_ : 1.0;
    if (phase_ == Phase::kTransfer) {
      const Eigen::Vector3d mid = 0.5 * (stance + X_W_foot_[index(stepping)].translation());
      support = mid + options_.weight_shift * smoothstep(u) * (stance - mid);
    } else {
      const Eigen::Vector3d from_mid = 0.5 * (stance + X_W_liftoff_.translation());
      const Eigen::Vector3d start = from_mid + options_.weight_shift * (stance - from_mid);
      const Eigen::Vector3d end = 0.5 * (stance + landing_.X_WF.translation());
      support = start + smoothstep(u) * (end - start);
    }
  }
  const double yL = yaw_of(X_W_foot_[0].rotation()), yR = yaw_of(X_W_foot_[1].rotation());
  const double yaw = std::atan2(std::sin(yL) + std::sin(yR), std::cos(yL) + std::cos(yR));
  const double height = behavior_.behavior == Behavior::kFallen ? 0.25 : options_.pelvis_height_m;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.rotate(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  X_WP.translation() = support + Eigen::Vector3d(0.0, 0.0, height);
  if (dt_s > 0.0) {
    v_WP_ = (X_WP.translation() - X_WP_.translation()) / dt_s;
    w_WP_ = Eigen::Vector3d(0.0, 0.0, wrap_angle(yaw - yaw_of(X_WP_.rotation())) / dt_s);
  } else {
    v_WP_.setZero();
    w_WP_.setZero();
  }
  X_WP_ = X_WP;
}

RobotState SteppingSim::state() const {
  RobotState out;
  out.time_s = time_s_;
  out.X_WP = X_est_true_ * X_WP_;
  out.v_WP = X_est_true_.linear() * v_WP_;
  out.w_WP = X_est_true_.linear() * w_WP_;
  out.X_WL = X_est_true_ * X_W_foot_[0];
  out.X_WR = X_est_true_ * X_W_foot_[1];
  out.left_contact = contact_[0];
  out.right_contact = contact_[1];
  return out;
}

}  // namespace foothold::atlas_sim
