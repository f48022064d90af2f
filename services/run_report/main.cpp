// run-report: the report of one demo run, from its LCM log.
//   run-report --log run.lcmlog --terrain COURSE.yaml --output-dir D [--mode lidar|stereo]
// Writes D/report.json, D/report.png, D/console.log (every command's output) and
// D/timeline.txt (snapshots, committed plans, touchdowns, falls in order), prints a summary; exits 0 when the robot reached
// the goal without falling, 1 when it did not, 2 on bad arguments or an unreadable log.
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "foothold/common/args.hpp"
#include "foothold/common/terrain_course.hpp"
#include "foothold/common/terrain_render.hpp"
#include "foothold/run_report/run_summary.hpp"

namespace rr = foothold::run_report;
using nlohmann::json;

namespace {

const char* kUsage =
    "usage: run-report --log run.lcmlog --terrain COURSE.yaml --output-dir D [--mode lidar|stereo]\n"
    "                  [--replan-goal-ms 200]\n";

json stats(const std::vector<double>& values) {
  const rr::Percentiles p = rr::percentiles(values);
  return {{"p50", p.p50}, {"p95", p.p95}, {"max", p.max}, {"n", p.count}};
}

void draw_foot(cv::Mat& image, const foothold::terrain::TopView& view, const rr::Footprint& f,
               const cv::Scalar& colour, int thickness) {
  const double c = std::cos(f.yaw_rad), s = std::sin(f.yaw_rad);
  std::vector<cv::Point> sole;
  for (auto [a, b] : {std::pair{0.125, 0.075}, {0.125, -0.075}, {-0.125, -0.075}, {-0.125, 0.075}}) {
    sole.push_back(view.to_pixel(f.position_W.x() + c * a - s * b, f.position_W.y() + s * a + c * b));
  }
  if (thickness < 0) {
    cv::fillConvexPoly(image, sole, colour, cv::LINE_AA);
  } else {
    cv::polylines(image, sole, true, colour, thickness, cv::LINE_AA);
  }
}

}  // namespace

int main(int argc, char** argv) {
  const auto args = foothold::Args::parse_or_exit(argc, argv, {"--log", "--terrain", "--output-dir", "--mode", "--replan-goal-ms"}, {}, kUsage);
  if (!args.has("--log") || !args.has("--terrain") || !args.has("--output-dir")) {
    std::fprintf(stderr, "run-report: --log, --terrain and --output-dir are required\n%s", kUsage);
    return 2;
  }
  const std::string out_dir = *args.get("--output-dir");
  std::filesystem::create_directories(out_dir);
  try {
    const foothold::terrain::Course course = foothold::terrain::load_course(*args.get("--terrain"));
    const rr::RunSummary s = rr::summarize_log(*args.get("--log"));
    const double to_goal_m = (s.final_stance_W.head<2>() - Eigen::Vector2d(course.goal_x, course.goal_y)).norm();
    const bool reached = s.have_robot_state && to_goal_m <= course.goal_tolerance_m && s.falls.empty();
    const double replan_goal_ms = args.get_double("--replan-goal-ms", 200.0);

    json report;
    report["course"] = course.name;
    report["mode"] = args.get("--mode", "lidar");
    report["reached_goal"] = reached;
    report["distance_to_goal_m"] = to_goal_m;
    report["falls"] = s.falls.size();
    report["fall_reasons"] = json::array();
    for (const auto& f : s.falls) report["fall_reasons"].push_back(f.reason);
    report["steps"] = s.steps;
    report["duration_s"] = s.duration_s;
    report["replans"] = s.replans;
    report["committed_replans"] = s.committed;
    report["missed_replans"] = s.missed_replans;
    report["replan_ms"] = stats(s.replan_ms);
    report["standstill_plan_ms"] = stats(s.standstill_plan_ms);
    report["stage_ms"] = {{"snapshot", stats(s.snapshot_ms)},
                          {"segmentation", stats(s.segmentation_ms)},
                          {"planning", stats(s.planning_ms)},
                          {"commit", stats(s.commit_ms)}};
    report["regions_per_snapshot"] = stats(s.regions_per_snapshot);
    report["replan_failures"] = s.replan_failures;
    const rr::Percentiles replan = rr::percentiles(s.replan_ms);
    report["goals"] = {{"reach_goal_without_falls", reached},
                       {"no_missed_replans", s.missed_replans == 0},
                       {"replan_p95_ms_at_most", replan_goal_ms},
                       {"replan_p95_met", replan.count > 0 && replan.p95 <= replan_goal_ms}};
    report["log_events"] = s.events;
    report["undecodable_events"] = s.undecodable;
    std::ofstream(out_dir + "/report.json") << report.dump(2) << "\n";
    std::ofstream(out_dir + "/console.log") << s.console;
    {
      std::ofstream timeline(out_dir + "/timeline.txt");
      for (const auto& line : s.timeline) timeline << line << '\n';
    }

    foothold::terrain::World world(course);
    foothold::terrain::TopView view = foothold::terrain::render_top_view(world, 120.0);
    cv::Mat& image = view.image;
    for (const auto& hull : s.last_regions) {
      std::vector<cv::Point> poly;
      for (const auto& v : hull) poly.push_back(view.to_pixel(v.x(), v.y()));
      if (poly.size() >= 3) cv::polylines(image, poly, true, cv::Scalar(40, 200, 40), 2, cv::LINE_AA);
    }
    for (const auto& f : s.planned) draw_foot(image, view, f, cv::Scalar(255, 160, 60), 1);
    for (const auto& f : s.executed) draw_foot(image, view, f, f.right ? cv::Scalar(40, 40, 220) : cv::Scalar(220, 60, 40), -1);
    for (const auto& f : s.falls) {
      const cv::Point p = view.to_pixel(f.pelvis_W.x(), f.pelvis_W.y());
      cv::drawMarker(image, p, cv::Scalar(0, 0, 255), cv::MARKER_TILTED_CROSS, 40, 5, cv::LINE_AA);
      cv::putText(image, "fall: " + f.reason, p + cv::Point(20, -10), cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
    }
    cv::putText(image,
                course.name + ": " + (reached ? "reached the goal" : "did NOT reach the goal") + ", " +
                    std::to_string(s.steps) + " steps, " + std::to_string(s.falls.size()) + " falls",
                cv::Point(10, image.rows - 40), cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 2, cv::LINE_AA);
    cv::imwrite(out_dir + "/report.png", image);

    std::printf("course %s: %s, %d steps in %.1f s, %zu falls%s\n", course.name.c_str(),
                reached ? "reached the goal" : "did not reach the goal", s.steps, s.duration_s, s.falls.size(),
                s.falls.empty() ? "" : (" (" + s.falls.front().reason + ")").c_str());
    std::printf("re-plans: %d (%d committed, %d missed the deadline); latency p50 %.0f ms, p95 %.0f ms, max %.0f ms (goal p95 <= %.0f ms)\n",
                s.replans, s.committed, s.missed_replans, replan.p50, replan.p95, replan.max, replan_goal_ms);
    return reached ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "run-report: %s\n", e.what());
    return 2;
  }
}
