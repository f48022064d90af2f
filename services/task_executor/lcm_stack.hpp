// The Stack of the task executor over LCM: subscriptions keep the latest robot, perception
// and planner messages; requests go out as messages.
#pragma once

#include <foothold/operator_prompt_t.hpp>

#include <functional>
#include <map>

#include "foothold/common/lcm_node.hpp"
#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor {

class LcmStack : public Stack {
 public:
  /// A cloud source: foothold::segmentation_request_t::SOURCE_*, and with fresh, segmentation
  /// answers with a cloud whose data is at most 0.5 s older than the request (fused stereo is
  /// rendered on request from the frames fused so far, so its stamp, the newest frame's, is
  /// always a little before the request's).
  struct CloudChoice {
    int8_t source;
    bool fresh;
  };
  /// `walking` serves re-plans while walking, `standstill` plans from a standstill.
  LcmStack(LcmNode& node, CloudChoice walking, CloudChoice standstill);

  int64_t now_utime() const override;
  void say(const std::string& text) override;
  int64_t prompt(const std::string& task_name, const std::string& message) override;
  std::optional<bool> prompt_answer(int64_t prompt_id) override;
  int64_t request_segmentation(const Eigen::Isometry3d& stance_W, Moment moment) override;
  void prepare_segmentation(const Eigen::Isometry3d& stance_W, int64_t request_utime) override;
  std::optional<foothold::planar_region_list_t> take_regions(int64_t request_id) override;
  void request_plan(const drc::footstep_plan_request_t& request) override;
  std::optional<PlanReply> take_plan(int64_t request_utime) override;
  void commit_plan(const drc::footstep_plan_t& plan) override;
  std::optional<StanceEvent> latest_stance_event() const override { return stance_event_; }
  std::optional<drc::plan_status_t> plan_status() const override { return plan_status_; }
  std::optional<std::string> fallen() const override { return fallen_; }
  void publish_latency(const foothold::replan_latency_t& record) override;

  /// Re-sends the prompt still waiting for an answer (so a panel started late sees it).
  void republish_pending_prompt();
  /// Called after each message a waiting task may be waiting for (a lift-off, regions, a
  /// plan): ticking the tasks then, not at the next timer tick, takes the timer's period
  /// (up to 20 ms per hop, three hops per re-plan) out of the re-plan latency.
  void on_news(std::function<void()> fn) { on_news_ = std::move(fn); }

 private:
  LcmNode& node_;
  CloudChoice walking_, standstill_;
  std::optional<StanceEvent> stance_event_;
  std::optional<drc::plan_status_t> plan_status_;
  std::optional<std::string> fallen_;
  std::optional<foothold::operator_prompt_t> pending_prompt_;
  std::map<int64_t, bool> answers_;
  std::map<int64_t, foothold::planar_region_list_t> regions_;
  std::map<int64_t, foothold::footstep_plan_status_t> plan_status_by_request_;
  std::map<int64_t, drc::footstep_plan_t> plans_by_request_;
  int64_t next_id_ = 1;
  std::function<void()> on_news_;
  void news() {
    if (on_news_) on_news_();
  }
};

}  // namespace foothold::task_executor
