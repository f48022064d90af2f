// task-executor: runs task sequences (config/tasks/*.yaml) over LCM.
//   task-executor [--config FILE] [--sequence NAME|FILE] [--goal X,Y | --terrain COURSE.yaml]
// TASK_COMMAND starts, pauses, continues, steps and resets; TASK_STATUS reports at 2 Hz and
// on every change; continuous walking publishes REPLAN_LATENCY per re-plan and logs the
// per-stage p50/p95/max when the walk ends.
#include <foothold/segmentation_request_t.hpp>
#include <foothold/task_command_t.hpp>
#include <foothold/task_status_t.hpp>

#include <cstdio>
#include <fstream>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/stats.hpp"
#include "foothold/common/time.hpp"
#include "foothold/task_executor/task_queue.hpp"
#include "foothold/task_executor/tasks.hpp"
#include "lcm_stack.hpp"

namespace te = foothold::task_executor;

namespace {

const char* kUsage =
    "usage: task-executor [--config FILE] [--sequence NAME|FILE] [--goal X,Y | --terrain COURSE.yaml]\n"
    "                     [--cloud lidar|stereo]\n"
    "  --config FILE        executor parameters (default config/task_executor.yaml)\n"
    "  --sequence NAME      start this sequence at once (config/tasks/NAME.yaml, or a file path)\n"
    "  --goal X,Y           the course goal, world frame, metres\n"
    "  --terrain FILE       take the goal from a terrain course file\n"
    "  --cloud SOURCE       segment the LIDAR sweep (default) or the fused stereo cloud\n";

std::string sequence_path(const std::string& name) {
  const bool is_path = name.find('/') != std::string::npos || (name.size() > 5 && name.substr(name.size() - 5) == ".yaml");
  if (is_path) return name;
  return foothold::config_path("tasks/" + name + ".yaml");
}

te::SequenceDefaults load_defaults(const foothold::Config& config) {
  te::SequenceDefaults d;
  d.goal_tolerance_m = config.get<double>("goal_tolerance_m", d.goal_tolerance_m);
  auto& p = d.planning;
  p.foot_length_m = config.get<double>("planning.foot_length_m", p.foot_length_m);
  p.foot_width_m = config.get<double>("planning.foot_width_m", p.foot_width_m);
  p.shrink_for_foot = config.get<bool>("planning.shrink_for_foot", p.shrink_for_foot);
  p.edge_margin_m = config.get<double>("planning.edge_margin_m", p.edge_margin_m);
  p.yaw_window_rad = config.get<double>("planning.yaw_window_rad", p.yaw_window_rad);
  p.max_slope_deg = config.get<double>("planning.max_slope_deg", p.max_slope_deg);
  p.min_region_area_m2 = config.get<double>("planning.min_region_area_m2", p.min_region_area_m2);
  p.carrot_distance_m = config.get<double>("planning.carrot_distance_m", p.carrot_distance_m);
  p.max_num_steps = config.get<int>("planning.max_num_steps", p.max_num_steps);
  p.step_height_m = config.get<double>("planning.step_height_m", p.step_height_m);
  p.recovery_min_step_width_m = config.get<double>("planning.recovery_min_step_width_m", p.recovery_min_step_width_m);
  p.recovery_max_step_width_m = config.get<double>("planning.recovery_max_step_width_m", p.recovery_max_step_width_m);
  p.recovery_max_forward_step_m =
      config.get<double>("planning.recovery_max_forward_step_m", p.recovery_max_forward_step_m);
  p.max_step_distance_m = config.get<double>("planning.max_step_distance_m", p.max_step_distance_m);
  p.max_step_dz_m = config.get<double>("planning.max_step_dz_m", p.max_step_dz_m);
  auto& w = d.walking;
  w.commit_margin_s = config.get<double>("walking.commit_margin_s", w.commit_margin_s);
  w.standing_deadline_s = config.get<double>("walking.standing_deadline_s", w.standing_deadline_s);
  w.standing_retry_s = config.get<double>("walking.standing_retry_s", w.standing_retry_s);
  w.recovery_after_failures = config.get<int>("walking.recovery_after_failures", w.recovery_after_failures);
  w.timeout_s = config.get<double>("walking.timeout_s", w.timeout_s);
  w.max_replans_without_progress =
      config.get<int>("walking.max_replans_without_progress", w.max_replans_without_progress);
  w.progress_m = config.get<double>("walking.progress_m", w.progress_m);
  return d;
}

foothold::task_record_t to_record(const te::TaskRecord& r) {
  foothold::task_record_t out;
  out.task.index = r.index;
  out.task.name = r.name;
  out.task.type = r.type;
  out.result = r.cancelled ? foothold::task_record_t::RESULT_CANCELLED
               : r.result == te::TaskResult::Kind::kSucceeded ? foothold::task_record_t::RESULT_SUCCEEDED
               : r.result == te::TaskResult::Kind::kRejected  ? foothold::task_record_t::RESULT_REJECTED
                                                               : foothold::task_record_t::RESULT_FAILED;
  out.message = r.message;
  out.start_utime = r.start_utime;
  out.end_utime = r.end_utime;
  return out;
}

foothold::task_status_t to_status(const te::QueueSnapshot& s, int64_t utime) {
  foothold::task_status_t msg;
  msg.utime = utime;
  msg.sequence_name = s.sequence_name;
  msg.state = s.state == te::QueueState::kRunning  ? foothold::task_status_t::STATE_RUNNING
              : s.state == te::QueueState::kPaused ? foothold::task_status_t::STATE_PAUSED
              : s.state == te::QueueState::kFinished ? foothold::task_status_t::STATE_FINISHED
                                                     : foothold::task_status_t::STATE_IDLE;
  msg.pause_reason = s.pause_reason;
  msg.has_current = s.has_current;
  msg.current.index = s.current_index;
  msg.current.name = s.current_name;
  msg.current.type = s.current_type;
  for (const auto& p : s.pending) {
    foothold::task_info_t info;
    info.index = p.index;
    info.name = p.name;
    info.type = p.type;
    msg.queue.push_back(info);
  }
  msg.n_queue = static_cast<int32_t>(msg.queue.size());
  for (const auto& r : s.history) msg.history.push_back(to_record(r));
  msg.n_history = static_cast<int32_t>(msg.history.size());
  return msg;
}

void report_walk(const te::ContinuousWalkTask& walk) {
  const auto& s = walk.stats();
  auto line = [&](const char* stage, const std::vector<double>& v) {
    foothold::log::info("latency ", stage, ": p50 ", foothold::quantile(v, 0.5), " ms, p95 ",
                        foothold::quantile(v, 0.95), " ms, max ", foothold::quantile(v, 1.0), " ms (", v.size(),
                        " re-plans)");
  };
  foothold::log::info("continuous walking: ", walk.replans(), " re-plans, ", walk.missed_replans(), " missed");
  line("liftoff->snapshot", s.liftoff_to_snapshot);
  line("snapshot->regions", s.snapshot_to_regions);
  line("regions->plan", s.regions_to_plan);
  line("plan->commit", s.plan_to_commit);
  line("liftoff->commit", s.total);
}

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("task-executor");
  const auto args = foothold::Args::parse_or_exit(argc, argv, {"--config", "--sequence", "--goal", "--terrain", "--cloud"}, {}, kUsage);
  try {
    const foothold::Config config =
        foothold::Config::load(args.get("--config", foothold::config_path("task_executor.yaml")));
    te::SequenceDefaults defaults = load_defaults(config);
    if (args.has("--goal")) {
      const auto goal = args.get_doubles("--goal", 2);
      defaults.goal_xy = {goal[0], goal[1]};
    } else if (auto terrain = args.get("--terrain")) {
      const auto goal = foothold::Config::load(*terrain).get_vector("goal", 2);
      defaults.goal_xy = {goal[0], goal[1]};
    }

    const std::string cloud = args.get("--cloud", config.get<std::string>("cloud", "lidar"));
    if (cloud != "lidar" && cloud != "stereo") throw std::invalid_argument("--cloud: expected lidar or stereo, got '" + cloud + "'");
    const bool stereo = cloud == "stereo";
    using Request = foothold::segmentation_request_t;
    const te::LcmStack::CloudChoice lidar{Request::SOURCE_LIDAR, false};
    // Fused stereo is published on request, so wait for the cloud the request triggers.
    const te::LcmStack::CloudChoice fused{Request::SOURCE_STEREO, true};
    // The camera never sees the ground under and just ahead of the feet (the neck looks 40
    // degrees down): before the robot has walked, the fused volume holds nothing it can take
    // its first step on. So from a standstill, stereo walking plans on the LIDAR sweep unless
    // the config says otherwise; once walking, the ground ahead was seen on the way.
    const std::string standstill = config.get<std::string>("walking.standstill_cloud", "lidar");
    if (standstill != "lidar" && standstill != "same") {
      config.fail("walking.standstill_cloud", "expected lidar or same, got '" + standstill + "'");
    }
    foothold::LcmNode node;
    te::LcmStack stack(node, stereo ? fused : lidar, stereo && standstill == "same" ? fused : lidar);
    te::TaskQueue queue;
    std::vector<const te::ContinuousWalkTask*> walks;
    bool changed = true;
    queue.set_listener([&](const std::string& event) {
      foothold::log::info(event);
      changed = true;
    });

    auto start_sequence = [&](const std::string& name) {
      try {
        te::Sequence sequence = te::load_sequence(foothold::Config::load(sequence_path(name)), defaults);
        walks.clear();
        for (const auto& task : sequence.tasks) {
          if (auto* walk = dynamic_cast<const te::ContinuousWalkTask*>(task.get())) walks.push_back(walk);
        }
        queue.load(sequence.name, std::move(sequence.tasks), stack);
      } catch (const foothold::ConfigError& e) {
        foothold::log::error("cannot start sequence: ", e.what());
      }
    };

    node.subscribe<foothold::task_command_t>("TASK_COMMAND", [&](const foothold::task_command_t& cmd, const foothold::Received&) {
      switch (cmd.command) {
        case foothold::task_command_t::COMMAND_PAUSE: queue.pause("paused by the operator"); break;
        case foothold::task_command_t::COMMAND_CONTINUE: queue.resume(); break;
        case foothold::task_command_t::COMMAND_STEP: queue.step(); break;
        case foothold::task_command_t::COMMAND_RESET: queue.reset(stack); break;
        case foothold::task_command_t::COMMAND_START: start_sequence(cmd.argument); break;
        default: throw foothold::InvalidInput("unknown command " + std::to_string(cmd.command));
      }
    });

    te::QueueState last_state = queue.state();
    auto tick = [&] {
      queue.tick(stack);
      if (queue.state() == te::QueueState::kFinished && last_state != te::QueueState::kFinished) {
        for (const auto* walk : walks) report_walk(*walk);
      }
      last_state = queue.state();
      if (changed) {
        node.publish("TASK_STATUS", to_status(queue.snapshot(), foothold::now_utime()));
        changed = false;
      }
    };
    node.every(0.02, tick);
    stack.on_news(tick);
    node.every(0.5, [&] { node.publish("TASK_STATUS", to_status(queue.snapshot(), foothold::now_utime())); });
    node.every(1.0, [&] { stack.republish_pending_prompt(); });

    if (auto name = args.get("--sequence")) start_sequence(*name);
    foothold::log::info("ready");
    const int status = node.run();
    for (const auto* walk : walks) {
      if (walk->replans() > 0) report_walk(*walk);
    }
    return status;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "task-executor: %s\n", e.what());
    return 1;
  }
}
