#include "foothold/task_executor/continuous_walking.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>

#include "foothold/common/geometry.hpp"
#include "foothold/common/time.hpp"
#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor {

using Outcome = foothold::replan_latency_t;

ContinuousWalkTask::ContinuousWalkTask(std::string name, Eigen::Vector2d goal_xy, double goal_tolerance_m,
                                       PlanningOptions planning, WalkingOptions walking)
    : Task(std::move(name), "continuous_walk"),
      goal_xy_(goal_xy),
      goal_tolerance_m_(goal_tolerance_m),
      planning_(planning),
      walking_(walking) {}

void ContinuousWalkTask::start(Stack& stack) {
  phase_ = Phase::kWaitTrigger;
  start_utime_ = stack.now_utime();
  last_attempt_utime_ = 0;
  consecutive_failures_ = 0;
  best_distance_m_ = std::numeric_limits<double>::infinity();
  replans_without_progress_ = 0;
  stack.say("continuous walking toward (" + std::to_string(goal_xy_.x()) + ", " + std::to_string(goal_xy_.y()) + ")");
}

void ContinuousWalkTask::cancel(Stack& stack) { phase_ = Phase::kWaitTrigger; }

bool ContinuousWalkTask::at_goal(const Stance& stance) const {
  return (stance.frame_W().translation().head<2>() - goal_xy_).norm() <= goal_tolerance_m_;
}

TaskResult ContinuousWalkTask::tick(Stack& stack) {
  const int64_t now = stack.now_utime();
  if (utime_to_s(now - start_utime_) > walking_.timeout_s) {
    return TaskResult::failed("the goal was not reached within " + std::to_string(walking_.timeout_s) + " s");
  }
  if (const auto why = stack.fallen()) return TaskResult::failed("the robot fell: " + *why);
  if (consecutive_failures_ > walking_.max_consecutive_failures) {
    consecutive_failures_ = 0;
    return TaskResult::failed("standing still: " + std::to_string(walking_.max_consecutive_failures) +
                              " re-plans in a row failed (last: " + record_.detail + ")");
  }

  if (walking_.max_replans_without_progress > 0 && replans_without_progress_ >= walking_.max_replans_without_progress) {
    char why[200];
    std::snprintf(why, sizeof why, "no progress: %d re-plans without coming %.2f m closer to the goal (nearest %.2f m)",
                  replans_without_progress_, walking_.progress_m, best_distance_m_);
    return TaskResult::failed(why);
  }

  switch (phase_) {
    case Phase::kWaitTrigger: {
      const auto event = stack.latest_stance_event();
      if (!event) return TaskResult::running();
      const auto status = stack.plan_status();
      const bool executing = status && status->execution_status == drc::plan_status_t::EXECUTING;
      if (event->standing) {
        if (at_goal(event->expected) && !executing) {
          return TaskResult::succeeded("reached the goal: " + std::to_string(replans_) + " re-plans, " +
                                       std::to_string(missed_) + " missed");
        }
        const bool retry_due = utime_to_s(now - last_attempt_utime_) >= walking_.standing_retry_s;
        if (!executing && retry_due) trigger(stack, *event);
      } else if (event->utime > last_event_utime_) {
        last_event_utime_ = event->utime;
        // Near the goal the queued plan already ends there: let it finish.
        if (!at_goal(event->expected)) trigger(stack, *event);
      }
      return TaskResult::running();
    }
    case Phase::kWaitRegions: {
      if (auto regions = stack.take_regions(segmentation_request_)) {
        on_regions(stack, *regions);
      } else if (now > record_.deadline_utime) {
        // Standing, nothing is missed: the robot waits (the first LIDAR sweep takes seconds).
        finish_replan(stack, event_.standing ? Outcome::OUTCOME_NO_REGIONS : Outcome::OUTCOME_MISSED_DEADLINE,
                      "segmentation did not answer in time");
      }
      return TaskResult::running();
    }
    case Phase::kWaitPlan: {
      if (auto reply = stack.take_plan(plan_request_utime_)) {
        on_plan(stack, *reply);
      } else if (now > record_.deadline_utime) {
        finish_replan(stack, event_.standing ? Outcome::OUTCOME_NO_PLAN : Outcome::OUTCOME_MISSED_DEADLINE,
                      "the planner did not answer in time");
      }
      return TaskResult::running();
    }
  }
  return TaskResult::running();
}

void ContinuousWalkTask::trigger(Stack& stack, const StanceEvent& event) {
  const int64_t now = stack.now_utime();
  const double distance_m = (event.expected.frame_W().translation().head<2>() - goal_xy_).norm();
  if (distance_m < best_distance_m_ - walking_.progress_m) {
    best_distance_m_ = distance_m;
    replans_without_progress_ = 0;
  } else {
    ++replans_without_progress_;
  }
  event_ = event;
  last_event_utime_ = std::max(last_event_utime_, event.utime);
  last_attempt_utime_ = now;
  record_ = foothold::replan_latency_t{};
  record_.replan_id = ++replans_;
  record_.for_step_index = event.standing ? -1 : event.swing_step_index;
  record_.liftoff_utime = event.standing ? now : event.utime;
  // Which step of the queued plan lifted off: the next one, if this is where it lands.
  if (event.standing) {
    queued_.clear();
    last_liftoff_utime_ = step_period_us_ = 0;
  } else if (queued_next_ < queued_.size()) {
    const drc::footstep_t& step = queued_[queued_next_];
    const Eigen::Isometry3d& landing_W = event.swing_is_right ? event.expected.right_W : event.expected.left_W;
    const bool same = step.is_right_foot == event.swing_is_right &&
                      (to_isometry(step.pos).translation() - landing_W.translation()).norm() < 0.01;
    if (same) {
      ++queued_next_;
      step_period_us_ = last_liftoff_utime_ > 0 ? event.utime - last_liftoff_utime_ : 0;
      last_liftoff_utime_ = event.utime;
    } else {
      queued_.clear();  // not the plan we know of (a plan from elsewhere, a stop): predict nothing
      last_liftoff_utime_ = step_period_us_ = 0;
    }
  }
  record_.deadline_utime =
      event.standing ? now + s_to_utime(walking_.standing_deadline_s)
                     : event.utime + s_to_utime(event.swing_duration_s - walking_.commit_margin_s);
  segmentation_request_ = stack.request_segmentation(
      event.expected.frame_W(), event.standing ? Stack::Moment::kStandstill : Stack::Moment::kWalking);
  record_.snapshot_utime = stack.now_utime();
  phase_ = Phase::kWaitRegions;
}

void ContinuousWalkTask::on_regions(Stack& stack, const foothold::planar_region_list_t& regions) {
  record_.regions_utime = stack.now_utime();
  record_.n_regions = regions.n_regions;
  stack.regions = regions;
  const Eigen::Isometry3d stance_W = event_.expected.frame_W();
  Eigen::Isometry3d goal_W = carrot_goal(stance_W, goal_xy_, planning_.carrot_distance_m);
  // A carrot short of the course goal goes onto terrain the planner can prove it reaches;
  // the course goal itself stays where the operator put it.
  if ((goal_W.translation().head<2>() - goal_xy_).norm() > 1e-6) goal_W = snap_carrot(goal_W, regions, planning_);
  auto iris = make_iris_regions(regions, yaw_of(goal_W.linear()), planning_);
  if (iris.empty()) {
    finish_replan(stack, Outcome::OUTCOME_NO_REGIONS,
                  "no walkable region among " + std::to_string(regions.n_regions) + " segmented");
    return;
  }
  for (auto& sole : soles_.regions(event_.expected, yaw_of(goal_W.linear()), planning_)) {
    iris.push_back(std::move(sole));
  }
  for (auto& held : footholds_.under(event_.expected)) iris.push_back(std::move(held));
  const int lead_right = event_.standing ? -1 : (event_.swing_is_right ? 0 : 1);
  // A re-plan at lift-off is stamped with the moment it asked for regions: the planner takes
  // the time segmentation spent off its deadline (config/footstep_planner.yaml,
  // request.budget_s), so the swing foot gets its plan within the latency budget. Standing,
  // the segmentation waits for a sweep taken at rest (seconds) and nothing is in swing: the
  // request is stamped now, and the planner gets its whole deadline.
  plan_request_utime_ = event_.standing ? stack.now_utime() : record_.snapshot_utime;
  PlanningOptions options = planning_;
  if (event_.standing && walking_.recovery_after_failures > 0 &&
      consecutive_failures_ >= walking_.recovery_after_failures) {
    options.min_step_width_m = std::min(options.min_step_width_m, options.recovery_min_step_width_m);
    options.max_step_width_m = std::max(options.max_step_width_m, options.recovery_max_step_width_m);
    options.max_forward_step_m = std::max(options.max_forward_step_m, options.recovery_max_forward_step_m);
    if (consecutive_failures_ == walking_.recovery_after_failures) {
      stack.say("standing after " + std::to_string(consecutive_failures_) +
                " failed re-plans: planning with step widths " + std::to_string(options.min_step_width_m) + " to " +
                std::to_string(options.max_step_width_m) + " m and steps up to " +
                std::to_string(options.max_forward_step_m) + " m forward");
    }
  }
  stack.request_plan(make_plan_request(event_.expected, lead_right, goal_W, std::move(iris), options,
                                       plan_request_utime_));
  phase_ = Phase::kWaitPlan;
}

void ContinuousWalkTask::on_plan(Stack& stack, const PlanReply& reply) {
  const int64_t now = stack.now_utime();
  record_.plan_utime = now;
  // A short-horizon plan toward the carrot is useful even when it does not reach it
  // (timeout / infeasible with valid steps): commit whatever valid steps came back.
  if (reply.plan.num_steps == 0) {
    finish_replan(stack, Outcome::OUTCOME_NO_PLAN, "planner: " + reply.status.message);
    return;
  }
  // A plan that ends where the robot stands (steps in place, a last step a few centimetres
  // on) goes nowhere: committed, it is re-planned into more of the same at every lift-off,
  // and its last step never comes (a fast lab walk shuffled 30 s on a tilted block). Not
  // committed, the robot comes to a stand, where re-plans get a still sensor and, after a
  // few failures, the recovery step widths.
  if (goes_nowhere(reply.plan, event_.expected, goal_xy_, walking_.progress_m, goal_tolerance_m_)) {
    char why[96];
    std::snprintf(why, sizeof why, "planner: the plan goes nowhere (not %.2f m closer to the goal; ", walking_.progress_m);
    finish_replan(stack, Outcome::OUTCOME_NO_PLAN, why + reply.status.message + ")");
    return;
  }
  const int first_right = event_.standing ? -1 : (event_.swing_is_right ? 0 : 1);
  const std::string problem = check_plan(reply.plan, event_.expected, first_right, planning_);
  if (!problem.empty()) {
    finish_replan(stack, Outcome::OUTCOME_INVALID_PLAN, "plan rejected: " + problem);
    return;
  }
  if (now > record_.deadline_utime) {
    finish_replan(stack, Outcome::OUTCOME_MISSED_DEADLINE, "the plan arrived after the swing foot landed");
    return;
  }
  stack.commit_plan(reply.plan);
  queued_ = reply.plan.footsteps;
  queued_next_ = 0;
  footholds_.on_commit(reply.plan, event_.expected);
  record_.commit_utime = stack.now_utime();
  record_.n_steps = reply.plan.num_steps;
  finish_replan(stack, Outcome::OUTCOME_COMMITTED, "committed " + std::to_string(reply.plan.num_steps) + " steps");
}

void ContinuousWalkTask::prepare_next(Stack& stack) const {
  if (queued_next_ >= queued_.size()) return;
  // The next re-plan starts when the queued plan's next step lifts off, from the stance it
  // then expects: that step where it will land, the other foot where it stands (the foot
  // now in swing at its target). Segmentation can have those regions ready by then.
  const drc::footstep_t& step = queued_[queued_next_];
  Stance next = event_.expected;
  (step.is_right_foot ? next.right_W : next.left_W) = to_isometry(step.pos);
  stack.prepare_segmentation(next.frame_W(), step_period_us_ > 0 ? event_.utime + step_period_us_ : 0);
}

void ContinuousWalkTask::finish_replan(Stack& stack, int8_t outcome, const std::string& detail) {
  record_.utime = stack.now_utime();
  record_.outcome = outcome;
  record_.detail = detail;
  stack.publish_latency(record_);
  // Committed or not, the robot walks on with the queued plan.
  prepare_next(stack);
  if (outcome == Outcome::OUTCOME_MISSED_DEADLINE) ++missed_;
  if (outcome == Outcome::OUTCOME_COMMITTED) {
    consecutive_failures_ = 0;
    const auto ms = [](int64_t a, int64_t b) { return utime_to_s(b - a) * 1e3; };
    stats_.liftoff_to_snapshot.push_back(ms(record_.liftoff_utime, record_.snapshot_utime));
    stats_.snapshot_to_regions.push_back(ms(record_.snapshot_utime, record_.regions_utime));
    stats_.regions_to_plan.push_back(ms(record_.regions_utime, record_.plan_utime));
    stats_.plan_to_commit.push_back(ms(record_.plan_utime, record_.commit_utime));
    stats_.total.push_back(ms(record_.liftoff_utime, record_.commit_utime));
  } else {
    if (event_.standing) ++consecutive_failures_;
    stack.say("re-plan " + std::to_string(record_.replan_id) + ": " + detail + "; the queued plan continues");
  }
  phase_ = Phase::kWaitTrigger;
}

}  // namespace foothold::task_executor
