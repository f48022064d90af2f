// A scripted Stack for unit tests: time advances by hand, answers are queued by the test.
#pragma once

#include <map>
#include <vector>

#include "foothold/task_executor/stack.hpp"

namespace foothold::task_executor::testing {

class FakeStack : public Stack {
 public:
  int64_t now = 1'000'000'000;

  int64_t now_utime() const override { return now; }
  void say(const std::string& text) override { said.push_back(text); }
  int64_t prompt(const std::string&, const std::string& message) override {
    prompts.push_back(message);
    return static_cast<int64_t>(prompts.size());
  }
  std::optional<bool> prompt_answer(int64_t id) override {
    auto it = answers.find(id);
    if (it == answers.end()) return std::nullopt;
    return it->second;
  }
  int64_t request_segmentation(const Eigen::Isometry3d& stance_W, Moment moment) override {
    moments.push_back(moment);
    requested.push_back(stance_W);
    ++segmentation_requests;
    return segmentation_requests;
  }
  void prepare_segmentation(const Eigen::Isometry3d& stance_W, int64_t request_utime) override {
    prepared.push_back(stance_W);
    prepared_for_utime.push_back(request_utime);
  }
  std::optional<foothold::planar_region_list_t> take_regions(int64_t id) override {
    auto it = regions_by_id.find(id);
    if (it == regions_by_id.end()) return std::nullopt;
    auto out = it->second;
    regions_by_id.erase(it);
    return out;
  }
  void request_plan(const drc::footstep_plan_request_t& request) override { plan_requests.push_back(request); }
  std::optional<PlanReply> take_plan(int64_t utime) override {
    auto it = replies.find(utime);
    if (it == replies.end()) return std::nullopt;
    auto out = it->second;
    replies.erase(it);
    return out;
  }
  void commit_plan(const drc::footstep_plan_t& plan) override { committed.push_back(plan); }
  std::optional<StanceEvent> latest_stance_event() const override { return event; }
  std::optional<drc::plan_status_t> plan_status() const override { return status; }
  std::optional<std::string> fallen() const override { return fall; }
  void publish_latency(const foothold::replan_latency_t& record) override { latencies.push_back(record); }

  std::optional<std::string> fall;
  std::vector<Moment> moments;  // of every segmentation request
  std::vector<Eigen::Isometry3d> requested;  // stances of every request_segmentation
  std::vector<Eigen::Isometry3d> prepared;   // stances of every prepare_segmentation
  std::vector<int64_t> prepared_for_utime;    // and when each expected its request
  std::vector<std::string> said, prompts;
  std::map<int64_t, bool> answers;
  int64_t segmentation_requests = 0;
  std::map<int64_t, foothold::planar_region_list_t> regions_by_id;
  std::vector<drc::footstep_plan_request_t> plan_requests;
  std::map<int64_t, PlanReply> replies;
  std::vector<drc::footstep_plan_t> committed;
  std::optional<StanceEvent> event;
  std::optional<drc::plan_status_t> status;
  std::vector<foothold::replan_latency_t> latencies;
};

}  // namespace foothold::task_executor::testing
