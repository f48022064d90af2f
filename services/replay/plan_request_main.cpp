// plan-request-extract: one live FOOTSTEP_PLAN_REQUEST of a recorded walk as the one-shot
// planner's files, so a plan the robot walked (or fell on) can be re-planned, rendered and
// changed offline with exactly the regions, stance and goal the service was given.
//   plan-request-extract --log run.lcmlog [--at S | --index N] --output-dir D [--config F]
// Writes D/regions.json (segmentation's format: one entry per iris region, its polygon as
// the only convex piece, id = the region's index in the request), D/start.json,
// D/goal.json, D/footstep_planner.yaml (the service's config with the step limits the
// request set, such as a standing robot's recovery widths), D/request.txt (what the
// request asked, the command to re-plan it) and, when
// the log holds the service's answer, D/response.txt. --at picks the last request at or
// before S seconds after the log's first event; --index the N-th request (0 = first);
// without either, the last request. The newest LIDAR_SWEEP_CLOUD and STEREO_FUSED_CLOUD
// before the request go to D/lidar_sweep.pcd and D/stereo_fused.pcd (world frame), the
// clouds its regions can have come from, for terrain-segmentation's one-shot; request.txt
// gives that command with the service's stance and viewpoint (the MultiSense head of the
// newest EST_ROBOT_STATE, service.sensor_in_pelvis_m of the walking segmentation config).
#include <bot_core/robot_state_t.hpp>
#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <optional>
#include <sstream>
#include <string>
#include <utility>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/eventlog.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/footstep_planner/lcm_convert.hpp"
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/task_executor/stack.hpp"

namespace {

namespace fp = foothold::footstep_planner;

const char* kUsage =
    "usage: plan-request-extract --log run.lcmlog [--at S | --index N] --output-dir D\n"
    "                            [--config footstep_planner.yaml]\n"
    "  Writes D/regions.json, start.json, goal.json (footstep-planner's one-shot files) and\n"
    "  D/request.txt for one FOOTSTEP_PLAN_REQUEST; D/response.txt with the service's answer;\n"
    "  D/lidar_sweep.pcd, D/stereo_fused.pcd: the newest clouds before it.\n";

std::string xyz(const Eigen::Vector3d& p) {
  std::ostringstream out;
  out << std::setprecision(9) << '[' << p.x() << ',' << p.y() << ',' << p.z() << ']';
  return out.str();
}

std::string foot_json(const fp::FootPose& f) {
  std::ostringstream out;
  out << std::setprecision(9) << '[' << f.p_W.x() << ',' << f.p_W.y() << ',' << f.p_W.z() << ',' << f.yaw_rad << ']';
  return out.str();
}

void write_file(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

double seconds(int64_t utime, int64_t first) { return 1e-6 * static_cast<double>(utime - first); }

std::string slurp(const std::string& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  if (!in) throw std::runtime_error(path + ": cannot read");
  return text.str();
}

// `yaml` with the top-level scalar `key` set to `value` (its line replaced, its comment
// kept; appended when absent).
std::string with_key(const std::string& yaml, const std::string& key, double value) {
  std::ostringstream v;
  v << std::setprecision(9) << value;
  std::istringstream in(yaml);
  std::ostringstream out;
  bool found = false;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind(key + ":", 0) == 0) {
      const std::size_t comment = line.find('#');
      line = key + ": " + v.str() + (comment == std::string::npos ? "" : "   " + line.substr(comment));
      found = true;
    }
    out << line << '\n';
  }
  if (!found) out << key << ": " << v.str() << "   # set by the request\n";
  return out.str();
}

}  // namespace

int main(int argc, char** argv) {
  const foothold::Args args =
      foothold::Args::parse_or_exit(argc, argv, {"--log", "--at", "--index", "--output-dir", "--config"}, {}, kUsage);
  const std::optional<std::string> log_path = args.get("--log");
  const std::optional<std::string> out_dir = args.get("--output-dir");
  if (!log_path || !out_dir || (args.has("--at") && args.has("--index"))) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  try {
    const double at_s = std::stod(args.get("--at", std::string("1e300")));
    const long index = std::stol(args.get("--index", std::string("-1")));

    // The chosen request, then the first response after it whose utime answers it.
    foothold::LogReader reader(*log_path);
    foothold::LogEvent event;
    std::optional<int64_t> first;
    std::optional<foothold::LogEvent> chosen;
    std::optional<drc::footstep_plan_t> response;
    // The newest clouds so far, and those the chosen request had.
    std::optional<foothold::LogEvent> lidar, stereo, chosen_lidar, chosen_stereo, state, chosen_state;
    int64_t chosen_utime = 0;
    long chosen_index = -1;
    long seen = 0;
    while (reader.next(&event)) {
      if (!first) first = event.timestamp;
      if (event.channel == "LIDAR_SWEEP_CLOUD") {
        lidar = event;
      } else if (event.channel == "STEREO_FUSED_CLOUD") {
        stereo = event;
      } else if (event.channel == "EST_ROBOT_STATE") {
        state = event;
      } else if (event.channel == "FOOTSTEP_PLAN_REQUEST") {
        const long this_index = seen++;
        if (index >= 0 ? this_index != index : seconds(event.timestamp, *first) > at_s) continue;
        chosen = event;
        chosen_lidar = lidar;
        chosen_stereo = stereo;
        chosen_state = state;
        chosen_index = this_index;
        chosen_utime = event.decode<drc::footstep_plan_request_t>().utime;
        response.reset();
      } else if (event.channel == "FOOTSTEP_PLAN_RESPONSE" && chosen && !response) {
        const auto plan = event.decode<drc::footstep_plan_t>();
        if (plan.utime == chosen_utime) response = plan;
      }
    }
    if (!chosen) {
      std::fprintf(stderr, "plan-request-extract: %s: no FOOTSTEP_PLAN_REQUEST %s\n", log_path->c_str(),
                   index >= 0 ? ("with index " + std::to_string(index)).c_str() : "at or before that time");
      return 1;
    }

    const std::string config_file = args.get("--config", foothold::config_path("footstep_planner.yaml"));
    const foothold::Config config = foothold::Config::load(config_file);
    const fp::PlannerParams defaults = fp::params_from_config(config);
    const auto request = chosen->decode<drc::footstep_plan_request_t>();
    fp::PlannerParams params;
    const fp::Problem problem = fp::problem_from_request(request, defaults, &params);

    const std::filesystem::path dir(*out_dir);
    std::filesystem::create_directories(dir);
    std::ostringstream regions;
    regions << std::setprecision(9) << "{\"regions\":[";
    for (std::size_t i = 0; i < problem.regions.size(); ++i) {
      const fp::RegionInput& r = problem.regions[i];
      regions << (i ? "," : "") << "\n{\"id\":" << r.id << ",\"plane\":[" << r.plane_W[0] << ',' << r.plane_W[1] << ','
              << r.plane_W[2] << ',' << r.plane_W[3] << "],\"convex_pieces\":[[";
      for (std::size_t k = 0; k < r.polygon_W.size(); ++k) regions << (k ? "," : "") << xyz(r.polygon_W[k]);
      regions << "]]}";
    }
    regions << "\n]}\n";
    write_file(dir / "regions.json", regions.str());
    // The foot that must move first (the other one is in swing when the request was made).
    const std::string first_foot =
        problem.first_foot ? std::string(",\"first_foot\":\"") + (*problem.first_foot == fp::Foot::kLeft ? "left" : "right") + "\""
                           : std::string();
    write_file(dir / "start.json", "{\"left\":" + foot_json(problem.start_left) +
                                       ",\"right\":" + foot_json(problem.start_right) + first_foot + "}\n");
    std::ostringstream goal;
    goal << std::setprecision(9) << "{\"position\":" << xyz(problem.goal.p_W) << ",\"yaw\":" << problem.goal.yaw_rad
         << "}\n";
    write_file(dir / "goal.json", goal.str());
    // The limits the request's params override (problem_from_request), as the service used them.
    std::string planner_yaml = slurp(config_file);
    const std::pair<const char*, double fp::PlannerParams::*> limits[] = {
        {"min_width_m", &fp::PlannerParams::min_width_m},         {"nominal_width_m", &fp::PlannerParams::nominal_width_m},
        {"max_width_m", &fp::PlannerParams::max_width_m},         {"nominal_forward_m", &fp::PlannerParams::nominal_forward_m},
        {"max_forward_m", &fp::PlannerParams::max_forward_m},     {"max_step_up_m", &fp::PlannerParams::max_step_up_m},
        {"max_step_down_m", &fp::PlannerParams::max_step_down_m}};
    for (const auto& [key, field] : limits) {
      if (params.*field != defaults.*field) planner_yaml = with_key(planner_yaml, key, params.*field);
    }
    write_file(dir / "footstep_planner.yaml", planner_yaml);
    // terrain-segmentation's one-shot as the service ran it: cropped around the request's
    // stance, polygons along the beams from the head.
    std::ostringstream segment_args;
    {
      const fp::FootPose& l = problem.start_left;
      const fp::FootPose& r = problem.start_right;
      foothold::task_executor::Stance stance;  // the frame the executor sent with its request
      stance.left_W = foothold::make_isometry(l.p_W.x(), l.p_W.y(), l.p_W.z(), 0, 0, l.yaw_rad);
      stance.right_W = foothold::make_isometry(r.p_W.x(), r.p_W.y(), r.p_W.z(), 0, 0, r.yaw_rad);
      const Eigen::Isometry3d X_WS = stance.frame_W();
      const Eigen::Vector3d& o = X_WS.translation();
      segment_args << std::setprecision(6) << " --up 0,0,1 --stance " << o.x() << ',' << o.y() << ',' << o.z() << ','
                   << foothold::yaw_of(X_WS.linear());
      // The walking overlay holds only what differs from the service's own config.
      std::optional<Eigen::Vector3d> sensor_P;
      for (const char* file : {"walking/terrain_segmentation.yaml", "terrain_segmentation.yaml"}) {
        const foothold::Config seg = foothold::Config::load(foothold::config_path(file));
        if (sensor_P || !seg.has("service.sensor_in_pelvis_m")) continue;
        const std::vector<double> v = seg.get_vector("service.sensor_in_pelvis_m", 3);
        sensor_P = Eigen::Vector3d(v[0], v[1], v[2]);
      }
      if (chosen_state && sensor_P) {
        const auto robot = chosen_state->decode<bot_core::robot_state_t>();
        const Eigen::Quaterniond q(robot.pose.rotation.w, robot.pose.rotation.x, robot.pose.rotation.y, robot.pose.rotation.z);
        const Eigen::Vector3d p(robot.pose.translation.x, robot.pose.translation.y, robot.pose.translation.z);
        const Eigen::Vector3d head_W = p + q.normalized() * *sensor_P;
        if (head_W.allFinite()) segment_args << " --viewpoint " << head_W.x() << ',' << head_W.y() << ',' << head_W.z();
      }
      segment_args << " --config " << foothold::config_path("walking/terrain_segmentation.yaml");
    }
    std::ostringstream clouds;
    for (const auto& [cloud_event, name] : {std::pair{&chosen_lidar, "lidar_sweep.pcd"}, std::pair{&chosen_stereo, "stereo_fused.pcd"}}) {
      if (!*cloud_event) continue;
      const foothold::PointCloud cloud = foothold::from_lcm((*cloud_event)->decode<bot_core::pointcloud_t>());
      foothold::write_pcd((dir / name).string(), cloud);
      clouds << "  " << (dir / name).string() << ": " << (*cloud_event)->channel << " of "
             << seconds((*cloud_event)->timestamp, *first) << " s, " << cloud.points.size() << " points\n"
             << "    terrain-segmentation --input " << (dir / name).string() << " --output "
             << (dir / (std::string(name) + ".regions.json")).string() << segment_args.str() << "\n";
    }

    std::ostringstream summary;
    summary << std::setprecision(6) << "FOOTSTEP_PLAN_REQUEST " << chosen_index << " of " << *log_path << " at "
            << seconds(chosen->timestamp, *first) << " s (utime " << request.utime << "): " << problem.regions.size()
            << " regions, max " << params.max_steps << " steps, first foot "
            << (problem.first_foot ? (*problem.first_foot == fp::Foot::kLeft ? "left" : "right") : "either")
            << "\nre-plan it with the service's margins, limits and deadline:\n"
            << "  footstep-planner --regions " << (dir / "regions.json").string() << " --start "
            << (dir / "start.json").string() << " --goal " << (dir / "goal.json").string() << " --max-steps "
            << params.max_steps << " --config " << (dir / "footstep_planner.yaml").string()
            << " --output plan.json --render plan.png\n"
            << (clouds.str().empty() ? "" : "the newest clouds before it, and how the service segmented them:\n")
            << clouds.str();
    write_file(dir / "request.txt", summary.str());
    if (response) {
      std::ostringstream answer;
      answer << std::setprecision(6) << "FOOTSTEP_PLAN_RESPONSE: " << response->num_steps << " footsteps\n";
      for (const auto& step : response->footsteps) {
        const auto& t = step.pos.translation;
        answer << (step.is_right_foot ? "right " : "left ") << t.x << ' ' << t.y << ' ' << t.z << '\n';
      }
      write_file(dir / "response.txt", answer.str());
    }
    std::fputs(summary.str().c_str(), stdout);
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "plan-request-extract: %s\n", e.what());
    return 1;
  }
}
