// The fusion LCM service (the thin layer over StereoFusion and LidarOctomap).
//
//   CAMERA_FILTERED    bot_core.images_t with DISPARITY_ZIPPED (or DISPARITY)  -> fused
//   POSE_BODY          bot_core.pose_t, pelvis P in world; camera X_WC = X_WP X_PH X_HC,
//                      interpolated to the image utime
//   SEGMENTATION_REQUEST  foothold.segmentation_request_t: publish now (service.publish:
//                      on_request) from the last camera pose, unless the last cloud is as
//                      new as the request wants; a PREPARE: publish once a frame that new
//                      is fused
//   LIDAR_SWEEP_CLOUD  bot_core.pointcloud_t, world frame -> the OctoMap (sensor origin: the
//                      head at the cloud's utime), on a thread of its own: an insert takes
//                      0.2-2 s, which on the LCM thread stalled frames and requests as long
// Publishes CAMERA_FUSED (images_t, one DEPTH_MM_ZIPPED image, uint16 mm, the image's utime)
// and STEREO_FUSED_CLOUD (pointcloud_t, frame "local" = world).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <bot_core/images_t.hpp>
#include <bot_core/pointcloud_t.hpp>
#include <bot_core/pose_t.hpp>
#include <foothold/segmentation_request_t.hpp>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <optional>
#include <thread>
#include <vector>

#include <foothold/common/lcm_node.hpp>
#include <foothold/common/pointcloud.hpp>

#include "foothold/fusion/lidar_octomap.hpp"
#include "foothold/fusion/options_config.hpp"
#include "foothold/fusion/stereo_fusion.hpp"

namespace foothold::fusion {

/// Recent pelvis poses, for the camera pose at an image's time.
class PoseHistory {
 public:
  explicit PoseHistory(std::size_t capacity = 512) : capacity_(capacity) {}
  /// Appends a pose; one older than the newest held restarts the history (a log rewind).
  void add(int64_t utime, const Eigen::Isometry3d& X_WP);
  /// The pose at `utime`: interpolated between the poses around it when both are within
  /// max_gap_s of it, else the nearest when that one is; nothing otherwise.
  std::optional<Eigen::Isometry3d> at(int64_t utime, double max_gap_s) const;
  bool empty() const { return poses_.empty(); }

 private:
  std::size_t capacity_;
  std::deque<std::pair<int64_t, Eigen::Isometry3d>> poses_;
};

class FusionService {
 public:
  explicit FusionService(const FusionConfig& config, const std::string& lcm_url = "");
  ~FusionService();
  FusionService(const FusionService&) = delete;
  FusionService& operator=(const FusionService&) = delete;
  int run();
  LcmNode& node() { return node_; }
  /// Camera frames fused so far.
  std::size_t frames_fused() const { return frames_fused_; }
  /// LIDAR sweeps the OctoMap thread has inserted so far.
  std::size_t sweeps_inserted() const { return sweeps_inserted_; }

 private:
  void PoseReceived(const bot_core::pose_t& msg);
  void CameraReceived(const bot_core::images_t& msg);
  void RequestReceived(const foothold::segmentation_request_t& msg);
  void SweepReceived(const bot_core::pointcloud_t& msg);
  void Publish(int64_t utime);
  /// The OctoMap thread: inserts the newest sweep handed over, one at a time (a sweep that
  /// arrives while another is inserted replaces any still waiting).
  void InsertSweeps();

  FusionConfig config_;
  LcmNode node_;
  StereoFusion fusion_;
  LidarOctomap octomap_;
  PoseHistory poses_;
  cv::Mat disparity_;
  cv::Mat depth_mm_;
  struct Sweep {
    std::vector<Eigen::Vector3f> points_W;
    Eigen::Vector3d origin_W;
  };
  std::mutex sweep_mutex_;
  std::condition_variable sweep_ready_;
  std::optional<Sweep> next_sweep_;  // guarded by sweep_mutex_
  bool stopping_ = false;            // guarded by sweep_mutex_
  std::atomic<std::size_t> sweeps_inserted_{0};
  std::thread octomap_thread_;       // the only user of octomap_; declared last: starts after the rest
  PointCloud cloud_;
  bot_core::images_t fused_msg_;
  int64_t last_fused_utime_ = 0;
  std::size_t frames_fused_ = 0;
  int64_t last_published_utime_ = 0;  // STEREO_FUSED_CLOUD's utime (its newest frame's)
  int64_t render_from_utime_ = 0;     // a PREPARE's: render after fusing a frame this new (0: none)
  int32_t cloud_seq_ = 0;
};

}  // namespace foothold::fusion
