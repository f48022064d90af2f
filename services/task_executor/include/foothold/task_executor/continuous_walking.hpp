// Continuous walking, thesis Algorithm 3 ("OnFootLiftoff"): at start and at every
// NEXT_EXPECTED_DOUBLE_SUPPORT, take the landing stance, snapshot the latest cloud, segment
// it, set a navigation goal a metre ahead toward the course goal, plan within the regions
// before the swing foot lands, validate, commit. When anything fails the queued plan simply
// continues. Succeeds when the stance is within the tolerance of the goal.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "foothold/task_executor/planning.hpp"
#include "foothold/task_executor/task.hpp"

namespace foothold::task_executor {

struct WalkingOptions {
  double commit_margin_s = 0.05;    // commit at least this long before the swing foot lands
  double standing_deadline_s = 10.0;  // re-plan budget while standing (the first sweep takes ~6 s)
  double standing_retry_s = 0.5;    // standing, not at the goal, nothing in flight: re-plan after
  double timeout_s = 900.0;         // give up on the walk
  int max_consecutive_failures = 20;  // while standing: then the task fails (the queue pauses)
  // While standing, after this many failed re-plans in a row the requests use the recovery
  // step widths (PlanningOptions); 0: never.
  int recovery_after_failures = 4;
  // Stepping in place is what every walk that fails does first (a way on it cannot see, feet
  // creeping off a tread): after this many re-plans without the stance getting progress_m
  // closer to the goal the task fails with a clear reason instead. 0: never. A walk that
  // gets there may shuffle a while first: the LIDAR lab walk, 29 re-plans on a tilted block.
  int max_replans_without_progress = 80;
  double progress_m = 0.05;
};

/// Per-stage latency statistics over the walk, milliseconds.
struct StageStats {
  std::vector<double> liftoff_to_snapshot, snapshot_to_regions, regions_to_plan, plan_to_commit, total;
};

class ContinuousWalkTask : public Task {
 public:
  ContinuousWalkTask(std::string name, Eigen::Vector2d goal_xy, double goal_tolerance_m,
                     PlanningOptions planning, WalkingOptions walking);

  void start(Stack& stack) override;
  TaskResult tick(Stack& stack) override;
  void cancel(Stack& stack) override;

  int replans() const { return replans_; }
  int missed_replans() const { return missed_; }
  const StageStats& stats() const { return stats_; }

 private:
  enum class Phase { kWaitTrigger, kWaitRegions, kWaitPlan };
  void trigger(Stack& stack, const StanceEvent& event);
  void on_regions(Stack& stack, const foothold::planar_region_list_t& regions);
  void on_plan(Stack& stack, const PlanReply& reply);
  void finish_replan(Stack& stack, int8_t outcome, const std::string& detail);
  bool at_goal(const Stance& stance) const;
  /// Tells segmentation the stance of the next lift-off, when the queued plan says it.
  void prepare_next(Stack& stack) const;

  Eigen::Vector2d goal_xy_;
  double goal_tolerance_m_;
  PlanningOptions planning_;
  WalkingOptions walking_;

  Phase phase_ = Phase::kWaitTrigger;
  int64_t start_utime_ = 0;
  int64_t last_event_utime_ = 0;
  int64_t last_attempt_utime_ = 0;
  int consecutive_failures_ = 0;
  double best_distance_m_ = 0.0;  // nearest the stance has come to the goal
  int replans_without_progress_ = 0;
  StanceEvent event_;
  int64_t segmentation_request_ = 0;
  int64_t plan_request_utime_ = 0;
  foothold::replan_latency_t record_{};
  FootholdMemory footholds_;
  SoleAnchors soles_;
  // The plan the robot is walking (the last committed) and which of its steps lifts off next.
  std::vector<drc::footstep_t> queued_;
  std::size_t queued_next_ = 0;
  // Lift-off to lift-off of consecutive queued steps (0: not seen yet), to expect the next.
  int64_t last_liftoff_utime_ = 0;
  int64_t step_period_us_ = 0;
  int replans_ = 0;
  int missed_ = 0;
  StageStats stats_;
};

}  // namespace foothold::task_executor
