// The per-frame fusion pipeline shared by the LCM service and the one-shot mode: validate a
// stereo frame and its camera pose, reset on pose jumps, integrate, raycast.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <optional>
#include <string>
#include <vector>

#include "foothold/fusion/tsdf_fusion.hpp"

namespace foothold::fusion {

/// What happened to one frame.
struct FrameOutcome {
  bool fused = false;
  std::string dropped_reason;  // set when !fused
  bool volume_reset = false;   // a pose jump (or the first frame) restarted the volume
  AlignResult align;           // frame-to-model alignment (iterations 0: not run)
  IntegrateStats integrate;
  RaycastStats raycast;        // zero when the frame was not raycast
};

/// Empty when X_WC is usable (finite, rotation orthonormal with det +1 within 1e-3, position
/// under 1e6 m), else the reason.
std::string check_camera_pose(const Eigen::Isometry3d& X_WC);

class StereoFusion {
 public:
  /// reset_jump_m: a camera move larger than this between consecutive fused frames is a pose
  /// jump (relocalisation, simulator restart): the volume restarts instead of smearing.
  StereoFusion(const PinholeCamera& camera, const FusionOptions& options, double reset_jump_m = 0.5);

  /// Fuses one disparity frame (CV_16UC1, 1/16 px) seen from X_WC and, when `raycast`, renders
  /// fused_depth_m() from the same pose. A frame of the wrong size or type, with no valid
  /// disparity, or without a usable pose is dropped: one warning naming `frame_name` and the
  /// reason is logged and the volume is unchanged. So is a frame the frame-to-model check
  /// (FusionOptions::align_to_model, TsdfFusion::align) finds inconsistent with the volume,
  /// unless it is the align_reset_after-th in a row: then the volume restarts with that frame.
  FrameOutcome process_disparity(const cv::Mat& disparity16, const std::optional<Eigen::Isometry3d>& X_WC,
                                 const std::string& frame_name, bool raycast = true);
  /// Same for a depth image in uint16 millimetres (CV_16UC1).
  FrameOutcome process_depth_mm(const cv::Mat& depth_mm, const std::optional<Eigen::Isometry3d>& X_WC,
                                const std::string& frame_name, bool raycast = true);

  /// Raycasts from X_WC now (for on-request publishing).
  RaycastStats render(const Eigen::Isometry3d& X_WC);

  /// The last raycast depth image (CV_32FC1 metres, 0 = no surface).
  const cv::Mat& fused_depth_m() const { return fused_depth_m_; }
  /// Pose of the last fused frame.
  const Eigen::Isometry3d& last_X_WC() const { return last_X_WC_; }
  bool has_fused() const { return has_last_pose_; }
  /// Forgets everything (the next frame starts a new volume).
  void reset();

  TsdfFusion& fusion() { return fusion_; }
  const TsdfFusion& fusion() const { return fusion_; }

 private:
  std::string check_frame(const cv::Mat& image, const std::optional<Eigen::Isometry3d>& X_WC) const;
  FrameOutcome fuse(const Eigen::Isometry3d& X_WC, const std::string& frame_name, bool raycast);
  FrameOutcome drop(const std::string& frame_name, const std::string& reason) const;

  TsdfFusion fusion_;
  double reset_jump_m_;
  cv::Mat input_depth_m_;
  cv::Mat fused_depth_m_;
  Eigen::Isometry3d last_X_WC_ = Eigen::Isometry3d::Identity();
  bool has_last_pose_ = false;
  int rejected_in_row_ = 0;
};

/// Back-projects every `stride`-th pixel with depth into world points (p_W = X_WC p_C),
/// appending to *points_W (which is cleared first; its capacity is reused).
void depth_to_points_W(const cv::Mat& depth_m, const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                       int stride, std::vector<Eigen::Vector3f>* points_W);

}  // namespace foothold::fusion
