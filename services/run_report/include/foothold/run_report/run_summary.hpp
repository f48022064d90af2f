// What happened in one demo run, read back from its LCM log: falls, steps, re-plans and
// their latencies, the regions the robot saw and the footsteps it planned and took.
#pragma once

#include <Eigen/Geometry>

#include <string>
#include <vector>

#include "foothold/common/eventlog.hpp"

namespace foothold::run_report {

struct Percentiles {
  double p50 = 0, p95 = 0, max = 0;
  std::size_t count = 0;
};
Percentiles percentiles(std::vector<double> values);

struct Footprint {
  Eigen::Vector3d position_W = Eigen::Vector3d::Zero();
  double yaw_rad = 0;
  bool right = false;
};

struct Fall {
  std::string reason;
  Eigen::Vector3d pelvis_W = Eigen::Vector3d::Zero();
};

struct RunSummary {
  // Robot
  int steps = 0;                        // touchdowns
  std::vector<Fall> falls;
  std::vector<Footprint> executed;      // where the feet landed
  Eigen::Vector3d final_stance_W = Eigen::Vector3d::Zero();
  bool have_robot_state = false;
  double duration_s = 0;                // first commit to last touchdown
  // Continuous walking
  int replans = 0;
  int missed_replans = 0;
  int committed = 0;
  // Re-plans at lift-off (what continuous walking waits for), by stage.
  std::vector<double> replan_ms, snapshot_ms, segmentation_ms, planning_ms, commit_ms;
  std::vector<double> standstill_plan_ms;  // plans from a standstill (the robot waits, nothing is missed)
  std::vector<double> regions_per_snapshot;
  std::vector<std::string> replan_failures;  // detail of the re-plans that did not commit
  // For the picture
  std::vector<Footprint> planned;                    // every committed step
  std::vector<std::vector<Eigen::Vector3d>> last_regions;  // hulls of the last snapshots
  // Every command's output as procman forwarded it (PMD_PRINTF), in order.
  std::string console;
  // One line per snapshot, committed plan, touchdown and fall, in log order: what an
  // engineer reads first when a walk goes wrong ("t=12.3 s plan: L (1.02 0.13 0.15) ...").
  std::vector<std::string> timeline;
  // Bookkeeping
  std::size_t events = 0;
  std::size_t undecodable = 0;
};

/// Reads the log; messages that do not decode are counted, not fatal. Throws
/// std::runtime_error when the log cannot be read.
RunSummary summarize_log(const std::string& log_path, int last_snapshots = 3);

}  // namespace foothold::run_report
