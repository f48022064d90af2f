#include "foothold/run_report/run_summary.hpp"

#include <drc/footstep_plan_t.hpp>
#include <bot_procman/printf_t.hpp>
#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_robot_state_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/replan_latency_t.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <set>

#include "foothold/common/geometry.hpp"
#include "foothold/common/stats.hpp"
#include "foothold/common/time.hpp"

namespace foothold::run_report {

Percentiles percentiles(std::vector<double> values) {
  Percentiles p;
  p.count = values.size();
  p.p50 = quantile(values, 0.5);
  p.p95 = quantile(values, 0.95);
  p.max = quantile(values, 1.0);
  return p;
}

namespace {

Footprint footprint(const bot_core::position_3d_t& pose, bool right) {
  const Eigen::Isometry3d X = to_isometry(pose);
  return Footprint{X.translation(), yaw_of(X.linear()), right};
}

double ms_between(int64_t from, int64_t to) { return utime_to_s(to - from) * 1e3; }

std::string describe(const Footprint& f) {
  char text[96];
  std::snprintf(text, sizeof text, "%c (%.2f %.2f %.2f, %.0f deg)", f.right ? 'R' : 'L', f.position_W.x(),
                f.position_W.y(), f.position_W.z(), f.yaw_rad * 180.0 / M_PI);
  return text;
}

}  // namespace

RunSummary summarize_log(const std::string& log_path, int last_snapshots) {
  RunSummary s;
  LogReader reader(log_path);
  LogEvent event;
  std::set<int32_t> touchdowns;
  std::deque<std::vector<std::vector<Eigen::Vector3d>>> snapshots;
  int32_t last_fall_count = 0;
  bool contact[2] = {true, true};
  Eigen::Vector3d pelvis_W = Eigen::Vector3d::Zero();
  int64_t first_commit = 0, last_touchdown = 0, first_event = -1;
  auto note = [&](const std::string& what) {
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "t=%7.2f s  ", utime_to_s(event.timestamp - first_event));
    s.timeline.push_back(stamp + what);
  };

  while (reader.next(&event)) {
    ++s.events;
    if (first_event < 0) first_event = event.timestamp;
    try {
      if (event.channel == "ATLAS_STATE") {
        const auto msg = event.decode<foothold::atlas_robot_state_t>();
        const Footprint left = footprint(msg.left_foot, false), right = footprint(msg.right_foot, true);
        // A foot that comes back into contact has landed: that is where it stepped.
        if (msg.left_contact && !contact[0]) {
          s.executed.push_back(left);
          note("landed " + describe(left));
        }
        if (msg.right_contact && !contact[1]) {
          s.executed.push_back(right);
          note("landed " + describe(right));
        }
        contact[0] = msg.left_contact;
        contact[1] = msg.right_contact;
        s.final_stance_W = 0.5 * (left.position_W + right.position_W);
        pelvis_W = to_isometry(msg.pelvis).translation();
        s.have_robot_state = true;
      } else if (event.channel == "ATLAS_STEP_FEEDBACK") {
        const auto msg = event.decode<foothold::atlas_step_feedback_t>();
        if (msg.event == foothold::atlas_step_feedback_t::EVENT_TOUCHDOWN && touchdowns.insert(msg.event_step_index).second) {
          last_touchdown = event.timestamp;
        }
      } else if (event.channel == "ATLAS_BEHAVIOR_STATE") {
        const auto msg = event.decode<foothold::atlas_behavior_state_t>();
        if (msg.fall_count > last_fall_count) {
          s.falls.push_back(Fall{msg.fall_reason, pelvis_W});
          note("FALL: " + msg.fall_reason);
          last_fall_count = msg.fall_count;
        }
      } else if (event.channel == "REPLAN_LATENCY") {
        const auto msg = event.decode<foothold::replan_latency_t>();
        ++s.replans;
        if (msg.outcome == foothold::replan_latency_t::OUTCOME_MISSED_DEADLINE) ++s.missed_replans;
        if (msg.outcome == foothold::replan_latency_t::OUTCOME_COMMITTED && msg.for_step_index < 0) {
          // A plan from a standstill: the first waits for the first LIDAR sweep (seconds).
          ++s.committed;
          s.standstill_plan_ms.push_back(ms_between(msg.liftoff_utime, msg.commit_utime));
        } else if (msg.outcome == foothold::replan_latency_t::OUTCOME_COMMITTED) {
          ++s.committed;
          s.replan_ms.push_back(ms_between(msg.liftoff_utime, msg.commit_utime));
          s.snapshot_ms.push_back(ms_between(msg.liftoff_utime, msg.snapshot_utime));
          s.segmentation_ms.push_back(ms_between(msg.snapshot_utime, msg.regions_utime));
          s.planning_ms.push_back(ms_between(msg.regions_utime, msg.plan_utime));
          s.commit_ms.push_back(ms_between(msg.plan_utime, msg.commit_utime));
        } else {
          s.replan_failures.push_back(msg.detail);
          note("re-plan not committed: " + msg.detail);
        }
      } else if (event.channel == "TERRAIN_REGIONS") {
        const auto msg = event.decode<foothold::planar_region_list_t>();
        if (msg.request_id <= 0) continue;
        s.regions_per_snapshot.push_back(msg.n_regions);
        std::string regions;
        for (const auto& region : msg.regions) {
          if (region.hull.empty()) continue;
          double z = 0, x_min = 1e9, x_max = -1e9;
          for (const auto& v : region.hull) {
            z += v[2];
            x_min = std::min<double>(x_min, v[0]);
            x_max = std::max<double>(x_max, v[0]);
          }
          char text[64];
          std::snprintf(text, sizeof text, "  z %.2f x %.2f..%.2f", z / region.hull.size(), x_min, x_max);
          regions += text;
        }
        note("snapshot " + std::to_string(msg.request_id) + ": " + std::to_string(msg.n_regions) + " regions:" + regions);
        std::vector<std::vector<Eigen::Vector3d>> hulls;
        for (const auto& region : msg.regions) {
          std::vector<Eigen::Vector3d> hull;
          for (const auto& v : region.hull) {
            if (v.size() == 3) hull.emplace_back(v[0], v[1], v[2]);
          }
          hulls.push_back(std::move(hull));
        }
        snapshots.push_back(std::move(hulls));
        while (static_cast<int>(snapshots.size()) > last_snapshots) snapshots.pop_front();
      } else if (event.channel == "PMD_PRINTF") {
        const auto msg = event.decode<bot_procman::printf_t>();
        s.console += msg.text;
      } else if (event.channel == "COMMITTED_FOOTSTEP_PLAN") {
        const auto msg = event.decode<drc::footstep_plan_t>();
        if (first_commit == 0) first_commit = event.timestamp;
        std::string steps;
        for (const auto& step : msg.footsteps) {
          s.planned.push_back(footprint(step.pos, step.is_right_foot));
          steps += "  " + describe(s.planned.back());
        }
        note("committed " + std::to_string(msg.num_steps) + " steps:" + steps);
      }
    } catch (const InvalidInput&) {
      ++s.undecodable;
    }
  }
  s.steps = static_cast<int>(touchdowns.size());
  if (first_commit > 0 && last_touchdown > first_commit) s.duration_s = utime_to_s(last_touchdown - first_commit);
  for (auto& snapshot : snapshots) {
    for (auto& hull : snapshot) s.last_regions.push_back(std::move(hull));
  }
  return s;
}

}  // namespace foothold::run_report
