// The LCM face of terrain segmentation.
//   in:  LIDAR_SWEEP_CLOUD and/or STEREO_FUSED_CLOUD (bot_core.pointcloud_t, world frame),
//        EST_ROBOT_STATE (bot_core.robot_state_t), SEGMENTATION_REQUEST
//        (foothold.segmentation_request_t)
//   out: TERRAIN_REGIONS (foothold.planar_region_list_t): after every new cloud (request_id 0)
//        when segment_every_cloud, and once per request, with its request_id.
// A PREPARE request names the stance of an answer request expected soon (the continuous
// walker knows it a step ahead): the latest cloud, and each newer one, is segmented for that
// stance as it arrives, and the answer request then gets those regions at once instead of
// waiting a whole segmentation. Same cloud, same stance, same regions: only earlier.
#pragma once

#include <foothold/common/config.hpp>
#include <foothold/common/lcm_node.hpp>

#include <bot_core/pointcloud_t.hpp>
#include <bot_core/robot_state_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/segmentation_request_t.hpp>

#include <Eigen/Geometry>

#include <cmath>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "foothold/terrain_segmentation/options.hpp"

namespace foothold::terrain_segmentation {

struct ServiceOptions {
  enum class Source { kLidar, kStereo, kBoth };
  Source source = Source::kLidar;          // which clouds to segment unsolicited, and by default
  std::string lidar_channel = "LIDAR_SWEEP_CLOUD";
  std::string stereo_channel = "STEREO_FUSED_CLOUD";
  std::string state_channel = "EST_ROBOT_STATE";
  std::string request_channel = "SEGMENTATION_REQUEST";
  std::string output_channel = "TERRAIN_REGIONS";
  bool segment_every_cloud = true;
  std::size_t max_cloud_points = 10'000'000;  // larger clouds are dropped at the boundary
  /// Where the sensors sit in the pelvis frame (metres): the MultiSense spindle on Atlas's
  /// head, 40 deg pitched neck (config/multisense_sim.yaml's head chain). Segmentation
  /// fits polygons along the beams from there (segment_terrain's viewpoint); a few cm off,
  /// or the robot a step further on since the cloud was taken, moves a point ~1 mm.
  Eigen::Vector3d sensor_in_pelvis_m = Eigen::Vector3d(0.14, 0.0, 0.73);
  bool use_viewpoint = true;  // false: polygons from orthogonal projection
  /// How close an answer request's stance must be to a prepared one for the prepared
  /// regions to answer it. The stance moves the crop and turns the rectangles: 3 cm and 3 deg
  /// move a 2 m crop's edge by 3 cm, about what the robot's landing differs from its plan.
  double prepared_match_m = 0.03;
  double prepared_match_rad = 3.0 * M_PI / 180.0;
  std::string lcm_url;                        // empty: LCM_DEFAULT_URL
};

/// Reads `service.` keys (source: lidar | stereo | both, channel names, segment_every_cloud,
/// sensor_in_pelvis_m: [x, y, z], use_viewpoint).
ServiceOptions service_options_from_config(const Config& config);

class SegmentationService {
 public:
  SegmentationService(const SegmentationOptions& options, const ServiceOptions& service);
  /// Runs until SIGINT/SIGTERM; returns the exit status.
  int run();

 private:
  struct StoredCloud {
    int64_t utime = 0;
    std::vector<Eigen::Vector3f> points_W;
  };
  void CloudReceived(ServiceOptions::Source source, const bot_core::pointcloud_t& msg);
  void StateReceived(const bot_core::robot_state_t& msg);
  void RequestReceived(const foothold::segmentation_request_t& msg);
  /// Answers the pending request if a cloud new enough for it has arrived.
  void AnswerPendingRequest();
  void SegmentAndPublish(const StoredCloud& cloud, int64_t request_id, const Eigen::Isometry3d& X_WS);
  foothold::planar_region_list_t Segment(const StoredCloud& cloud, const Eigen::Isometry3d& X_WS);
  const StoredCloud* LatestCloud(int8_t request_source) const;
  /// Whether the prepared regions are those of `cloud` as it is now.
  bool PreparedFor(const StoredCloud* cloud) const;
  /// Segments the latest cloud for the prepared stance unless that is done already.
  void Prepare();
  /// The prepared regions, when they answer `request` (same cloud as it would get, stance
  /// within prepared_match_*).
  const foothold::planar_region_list_t* PreparedAnswer(const foothold::segmentation_request_t& request) const;

  SegmentationOptions options_;
  ServiceOptions service_;
  LcmNode node_;
  StoredCloud lidar_, stereo_;
  std::optional<Eigen::Isometry3d> X_WS_from_state_;  // pelvis position, heading only
  std::optional<Eigen::Vector3d> sensor_W_;          // from the latest robot state
  std::optional<foothold::segmentation_request_t> pending_;
  std::optional<foothold::segmentation_request_t> prepare_;  // the stance an answer is expected for
  struct Prepared {
    const StoredCloud* cloud = nullptr;  // lidar_ or stereo_, as it was at cloud_utime
    Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
    foothold::planar_region_list_t regions;
  };
  std::optional<Prepared> prepared_;
};

}  // namespace foothold::terrain_segmentation
