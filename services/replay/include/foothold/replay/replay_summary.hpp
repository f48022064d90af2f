// What the perception services made of a replayed log: the clouds they built and the
// regions they segmented, read back from a log of their output.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>

#include <foothold/planar_region_list_t.hpp>

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace foothold::replay {

/// The regions of one cloud, with that cloud.
struct RegionSnapshot {
  std::string cloud_channel;              // LIDAR_SWEEP_CLOUD or STEREO_FUSED_CLOUD
  foothold::planar_region_list_t regions;
  std::vector<Eigen::Vector3f> points_W;  // the segmented cloud, world frame
};

struct ReplaySummary {
  std::map<std::string, int> clouds;      // cloud channel -> clouds seen
  std::vector<int> regions_per_list;      // every TERRAIN_REGIONS, in order
  std::map<std::string, RegionSnapshot> last;  // cloud channel -> its last segmented snapshot
  std::size_t undecodable = 0;
};

/// Reads a log recorded during a replay. TERRAIN_REGIONS are matched to their cloud by
/// cloud_utime; regions whose cloud is not in the log count, but have no snapshot.
/// Throws std::runtime_error when the log cannot be read.
ReplaySummary summarize_replay(const std::string& log_path);

/// The regions in terrain-segmentation's one-shot format ({"regions":[{"id", "plane",
/// "num_points", "rms_m", "hull", "rectangle", "convex_pieces"}]}), so footstep-planner
/// --regions can plan on what a replay saw.
nlohmann::json regions_to_json(const foothold::planar_region_list_t& regions);

/// Top view: the cloud's points shaded by height, each region's hull outlined and filled in
/// its own colour, a 1 m scale bar. Image up = world +y.
cv::Mat render_snapshot(const RegionSnapshot& snapshot, double pixels_per_m = 100.0);

}  // namespace foothold::replay
