#include "lcm_stack.hpp"

#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/operator_response_t.hpp>
#include <foothold/segmentation_request_t.hpp>

#include "foothold/common/geometry.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::task_executor {
namespace {

// 0.5 s: a few frame periods at 15 Hz, much less than a step, so a render made for an
// earlier re-plan is never taken for this one.
constexpr double kFreshCloud_s = 0.5;
// A cloud prepared for a fresh request has its newest frame at most this long before the
// request is expected: within kFreshCloud_s even when the lift-off comes 0.1 s late, and
// early enough for fusion to render (~50 ms) and segmentation to segment (~100 ms) first.
constexpr double kPrepareLead_s = 0.4;

// Answers nobody asked for are kept only briefly: bound the maps.
template <class Map>
void keep_newest(Map* map, std::size_t limit) {
  while (map->size() > limit) map->erase(map->begin());
}

void require_finite_pose(const bot_core::position_3d_t& pose, const char* field) {
  const double values[7] = {pose.translation.x, pose.translation.y, pose.translation.z, pose.rotation.w,
                            pose.rotation.x,    pose.rotation.y,    pose.rotation.z};
  require_finite(values, 7, field);
  require_unit_quaternion(values + 3, field);
}

// atlas-bridge's NEXT_EXPECTED_DOUBLE_SUPPORT: [stance foot, landing of the step in swing]
// with params.leading_foot = the foot the next plan must start with; while standing,
// [left, right] with LEAD_AUTO.
StanceEvent to_stance_event(const drc::footstep_plan_t& msg) {
  require_size(msg.footsteps.size(), static_cast<std::size_t>(std::max(0, msg.num_steps)), "footsteps");
  require(msg.num_steps == 2, "expected 2 footsteps (the next double support), got " + std::to_string(msg.num_steps));
  require(msg.footsteps[0].is_right_foot != msg.footsteps[1].is_right_foot, "both footsteps are for the same foot");
  StanceEvent event;
  event.utime = msg.utime;
  for (const auto& step : msg.footsteps) {
    require_finite_pose(step.pos, "footsteps[].pos");
    (step.is_right_foot ? event.expected.right_W : event.expected.left_W) = to_isometry(step.pos);
  }
  event.standing = msg.params.leading_foot == drc::footstep_plan_params_t::LEAD_AUTO;
  if (!event.standing) {
    const auto& swing = msg.footsteps[1];
    event.swing_is_right = swing.is_right_foot;
    event.swing_step_index = swing.id;
    event.swing_duration_s = swing.params.bdi_step_duration;
    require_in_range(event.swing_duration_s, 0.05, 60.0, "footsteps[1].params.bdi_step_duration");
  }
  return event;
}

}  // namespace

LcmStack::LcmStack(LcmNode& node, CloudChoice walking, CloudChoice standstill)
    : node_(node), walking_(walking), standstill_(standstill) {
  node_.subscribe<drc::footstep_plan_t>("NEXT_EXPECTED_DOUBLE_SUPPORT", [this](const drc::footstep_plan_t& msg, const Received&) {
    StanceEvent event = to_stance_event(msg);
    require(!stance_event_ || event.utime >= stance_event_->utime, "utime went backwards");
    stance_event_ = event;
    news();
  });
  node_.subscribe<drc::plan_status_t>("PLAN_EXECUTION_STATUS", [this](const drc::plan_status_t& msg, const Received&) {
    plan_status_ = msg;
  });
  node_.subscribe<foothold::atlas_behavior_state_t>("ATLAS_BEHAVIOR_STATE", [this](const foothold::atlas_behavior_state_t& msg, const Received&) {
    if (msg.behavior == foothold::atlas_behavior_state_t::BEHAVIOR_FALLEN) {
      fallen_ = msg.fall_reason.empty() ? std::string("no reason given") : msg.fall_reason;
    } else {
      fallen_.reset();
    }
  });
  node_.subscribe<foothold::planar_region_list_t>("TERRAIN_REGIONS", [this](const foothold::planar_region_list_t& msg, const Received&) {
    require_size(msg.regions.size(), static_cast<std::size_t>(std::max(0, msg.n_regions)), "regions");
    if (msg.request_id <= 0) return;  // unsolicited updates: the executor asks when it needs regions
    regions_[msg.request_id] = msg;
    keep_newest(&regions_, 8);
    news();
  });
  node_.subscribe<foothold::footstep_plan_status_t>("FOOTSTEP_PLAN_STATUS", [this](const foothold::footstep_plan_status_t& msg, const Received&) {
    plan_status_by_request_[msg.request_utime] = msg;
    keep_newest(&plan_status_by_request_, 8);
    news();
  });
  node_.subscribe<drc::footstep_plan_t>("FOOTSTEP_PLAN_RESPONSE", [this](const drc::footstep_plan_t& msg, const Received&) {
    require_size(msg.footsteps.size(), static_cast<std::size_t>(std::max(0, msg.num_steps)), "footsteps");
    plans_by_request_[msg.utime] = msg;
    keep_newest(&plans_by_request_, 8);
    news();
  });
  node_.subscribe<foothold::operator_response_t>("OPERATOR_RESPONSE", [this](const foothold::operator_response_t& msg, const Received&) {
    require(msg.response == foothold::operator_response_t::RESPONSE_ACCEPT ||
                msg.response == foothold::operator_response_t::RESPONSE_REJECT,
            "response " + std::to_string(msg.response) + " is neither accept nor reject");
    if (!pending_prompt_ || pending_prompt_->prompt_id != msg.prompt_id) {
      log::warn("OPERATOR_RESPONSE: ignored an answer to prompt ", msg.prompt_id, ", which is not pending");
      return;
    }
    answers_[msg.prompt_id] = msg.response == foothold::operator_response_t::RESPONSE_ACCEPT;
    log::info("operator ", msg.operator_name.empty() ? "" : msg.operator_name + " ",
              answers_[msg.prompt_id] ? "accepted" : "rejected", " \"", pending_prompt_->message, "\"");
    pending_prompt_.reset();
  });
}

int64_t LcmStack::now_utime() const { return foothold::now_utime(); }

void LcmStack::say(const std::string& text) { log::info(text); }

int64_t LcmStack::prompt(const std::string& task_name, const std::string& message) {
  foothold::operator_prompt_t prompt;
  prompt.utime = now_utime();
  prompt.prompt_id = next_id_++;
  prompt.task_name = task_name;
  prompt.message = message;
  pending_prompt_ = prompt;
  node_.publish("OPERATOR_PROMPT", prompt);
  log::info("prompt ", prompt.prompt_id, ": ", message);
  return prompt.prompt_id;
}

void LcmStack::republish_pending_prompt() {
  if (pending_prompt_) node_.publish("OPERATOR_PROMPT", *pending_prompt_);
}

std::optional<bool> LcmStack::prompt_answer(int64_t prompt_id) {
  auto it = answers_.find(prompt_id);
  if (it == answers_.end()) return std::nullopt;
  return it->second;
}

int64_t LcmStack::request_segmentation(const Eigen::Isometry3d& stance_W, Moment moment) {
  const CloudChoice& cloud = moment == Moment::kStandstill ? standstill_ : walking_;
  foothold::segmentation_request_t request{};
  request.utime = now_utime();
  request.request_id = next_id_++;
  request.source = cloud.source;
  request.min_cloud_utime = cloud.fresh ? request.utime - s_to_utime(kFreshCloud_s) : 0;
  request.stance_frame = to_position_3d(stance_W);
  request.purpose = foothold::segmentation_request_t::PURPOSE_ANSWER;
  node_.publish("SEGMENTATION_REQUEST", request);
  return request.request_id;
}

void LcmStack::prepare_segmentation(const Eigen::Isometry3d& stance_W, int64_t request_utime) {
  foothold::segmentation_request_t request{};
  if (walking_.fresh) {
    // Fresh clouds (stereo, rendered on request) can be prepared only close to the request.
    if (request_utime <= 0) return;
    request.min_cloud_utime = request_utime - s_to_utime(kPrepareLead_s);
  }
  request.utime = now_utime();
  request.request_id = next_id_++;
  request.source = walking_.source;
  request.purpose = foothold::segmentation_request_t::PURPOSE_PREPARE;
  request.stance_frame = to_position_3d(stance_W);
  node_.publish("SEGMENTATION_REQUEST", request);
}

std::optional<foothold::planar_region_list_t> LcmStack::take_regions(int64_t request_id) {
  auto it = regions_.find(request_id);
  if (it == regions_.end()) return std::nullopt;
  auto regions = std::move(it->second);
  regions_.erase(it);
  return regions;
}

void LcmStack::request_plan(const drc::footstep_plan_request_t& request) {
  node_.publish("FOOTSTEP_PLAN_REQUEST", request);
}

std::optional<PlanReply> LcmStack::take_plan(int64_t request_utime) {
  auto status = plan_status_by_request_.find(request_utime);
  if (status == plan_status_by_request_.end()) return std::nullopt;
  PlanReply reply;
  reply.status = status->second;
  auto plan = plans_by_request_.find(request_utime);
  if (plan != plans_by_request_.end()) {
    reply.plan = std::move(plan->second);
    plans_by_request_.erase(plan);
  } else if (reply.status.num_steps > 0) {
    return std::nullopt;  // the plan itself is still on its way
  } else {
    reply.plan.num_steps = 0;
  }
  plan_status_by_request_.erase(status);
  return reply;
}

void LcmStack::commit_plan(const drc::footstep_plan_t& plan) {
  drc::footstep_plan_t committed = plan;
  committed.utime = now_utime();
  node_.publish("COMMITTED_FOOTSTEP_PLAN", committed);
}

void LcmStack::publish_latency(const foothold::replan_latency_t& record) {
  node_.publish("REPLAN_LATENCY", record);
}

}  // namespace foothold::task_executor
