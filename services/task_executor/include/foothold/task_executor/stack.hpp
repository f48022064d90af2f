// What tasks can ask of the rest of the stack. The LCM glue (main.cpp) implements it with
// messages; the library itself never touches LCM transport.
#pragma once

#include <Eigen/Geometry>

#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>
#include <drc/plan_status_t.hpp>
#include <foothold/footstep_plan_status_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/replan_latency_t.hpp>

#include <cstdint>
#include <optional>
#include <string>

namespace foothold::task_executor {

/// Both feet, sole frames in world.
struct Stance {
  Eigen::Isometry3d left_W = Eigen::Isometry3d::Identity();
  Eigen::Isometry3d right_W = Eigen::Isometry3d::Identity();
  /// Stance frame: origin at the mean of the feet, X along their mean heading, Z up.
  Eigen::Isometry3d frame_W() const;
};

/// NEXT_EXPECTED_DOUBLE_SUPPORT: the stance expected once the step now in swing lands
/// (a lift-off event), or the current stance while the robot stands.
struct StanceEvent {
  int64_t utime = 0;
  Stance expected;
  bool standing = false;        // no step in swing: `expected` is the current stance
  bool swing_is_right = false;  // the foot in swing (when !standing)
  int32_t swing_step_index = -1;
  double swing_duration_s = 0;  // of the step in swing; the re-plan must commit before it lands
};

/// A planner answer: the status and, unless infeasible, the plan.
struct PlanReply {
  foothold::footstep_plan_status_t status;
  drc::footstep_plan_t plan;
};

class Stack {
 public:
  virtual ~Stack() = default;

  virtual int64_t now_utime() const = 0;
  /// The "print" task, and task progress worth showing an operator.
  virtual void say(const std::string& text) = 0;

  /// Shows a prompt (OPERATOR_PROMPT); returns its id.
  virtual int64_t prompt(const std::string& task_name, const std::string& message) = 0;
  /// The answer to a prompt once given (true = accept).
  virtual std::optional<bool> prompt_answer(int64_t prompt_id) = 0;

  /// Which cloud a segmentation request is for: re-plans while walking, or a plan from a
  /// standstill (the stack may use another sensor for those, see LcmStack).
  enum class Moment { kWalking, kStandstill };
  /// Asks segmentation to segment the latest cloud now; returns the request id.
  virtual int64_t request_segmentation(const Eigen::Isometry3d& stance_W, Moment moment) = 0;
  /// Tells segmentation the stance of the next walking request, known a step ahead, so that
  /// its regions are ready when it comes (no answer). request_utime: when that request is
  /// expected (0: not known), for clouds that must be fresh at the request.
  virtual void prepare_segmentation(const Eigen::Isometry3d& stance_W, int64_t request_utime) = 0;
  /// The regions answering that request, once (subsequent calls return nothing).
  virtual std::optional<foothold::planar_region_list_t> take_regions(int64_t request_id) = 0;

  /// Sends a plan request (its utime identifies the answer).
  virtual void request_plan(const drc::footstep_plan_request_t& request) = 0;
  /// The answer to the request with that utime, once.
  virtual std::optional<PlanReply> take_plan(int64_t request_utime) = 0;
  /// COMMITTED_FOOTSTEP_PLAN.
  virtual void commit_plan(const drc::footstep_plan_t& plan) = 0;

  /// The latest NEXT_EXPECTED_DOUBLE_SUPPORT.
  virtual std::optional<StanceEvent> latest_stance_event() const = 0;
  /// The latest PLAN_EXECUTION_STATUS.
  virtual std::optional<drc::plan_status_t> plan_status() const = 0;
  /// Why the robot is down (ATLAS_BEHAVIOR_STATE says fallen), nothing while it stands or walks.
  virtual std::optional<std::string> fallen() const = 0;

  /// REPLAN_LATENCY.
  virtual void publish_latency(const foothold::replan_latency_t& record) = 0;

  /// Shared between the tasks of one sequence ("plan footsteps" fills it, "commit plan"
  /// sends it).
  std::optional<drc::footstep_plan_t> planned;
  std::optional<foothold::planar_region_list_t> regions;
};

}  // namespace foothold::task_executor
