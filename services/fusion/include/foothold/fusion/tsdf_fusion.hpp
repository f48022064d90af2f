// Projective TSDF fusion of depth images into a TsdfVolume that follows the camera, and
// raycasting of the fused surface back into a depth image (KinectFusion / Kintinuous, on CPU).
//
// Frames: W world (z up), C the left camera (z forward, x right, y down; see camera.hpp).
// X_WC maps p_C to p_W.
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <atomic>
#include <memory>
#include <vector>

#include "foothold/fusion/camera.hpp"
#include "foothold/fusion/tsdf_volume.hpp"
#include "foothold/fusion/worker_pool.hpp"

namespace foothold::fusion {

struct FusionOptions {
  double voxel_size_m = 0.02;
  /// Volume extent, metres; rounded up to whole blocks of 8 voxels (2 cm: 4.00 x 4.00 x 2.08 m).
  Eigen::Vector3d volume_size_m{4.0, 4.0, 2.0};
  /// Truncation distance, metres: a few sigma of the stereo depth noise at 2-3 m
  /// (sigma_z = z^2 sigma_d / (f b), about 2 cm at 2 m for sigma_d = 0.2 px).
  double truncation_m = 0.08;
  /// Cap on a voxel's weight (one per observation): the running average then forgets at
  /// this rate, so the surface follows changes.
  float max_weight = 64.0f;
  /// Raycast accepts a surface only where the weight reaches this (frames that saw it).
  float min_weight = 2.0f;
  /// Depths outside [min, max] metres are ignored on input and not searched by the raycast.
  double min_depth_m = 0.3;
  double max_depth_m = 5.0;

  /// The volume is centred `lookahead_m` ahead of the camera along its horizontal viewing
  /// direction and `center_below_camera_m` below it: the head camera looks down at the
  /// ground 1-4 m ahead of the feet.
  double lookahead_m = 1.5;
  double center_below_camera_m = 1.0;
  /// The volume moves once the wanted centre is more than this far (metres, on any axis)
  /// from the current centre: the camera left the central region.
  double recenter_distance_m = 0.5;

  /// Block culling: one pixel in `block_sample_stride_px` (each direction) marks the blocks
  /// its truncation band crosses; only those blocks are integrated.
  int block_sample_stride_px = 4;
  /// The raycast traces one ray per `raycast_stride_px` pixels in each direction and fills
  /// the pixels between (interpolating where the traced neighbours agree). 2 loses nothing at
  /// 2 cm voxels inside 4 m, where a voxel spans more than 2 pixels.
  int raycast_stride_px = 2;
  /// Worker threads including the caller.
  int threads = 2;
};

/// Per-frame counters and timings.
struct IntegrateStats {
  int blocks_integrated = 0;
  int blocks_cleared = 0;  // by a volume move this frame
  bool volume_moved = false;
  double ms = 0.0;
};
struct RaycastStats {
  int pixels_with_depth = 0;
  double ms = 0.0;
};

class TsdfFusion {
 public:
  /// Throws std::invalid_argument for an invalid camera or non-positive sizes.
  TsdfFusion(const PinholeCamera& camera, const FusionOptions& options);

  const PinholeCamera& camera() const { return camera_; }
  const FusionOptions& options() const { return options_; }
  const TsdfVolume& volume() const { return volume_; }
  TsdfVolume& volume() { return volume_; }

  /// Clears the volume; the next integrate() places it around that frame's camera.
  void reset();
  /// Moves the volume (by whole blocks) when the camera at X_WC left the central region.
  /// Called by integrate(); public for tests.
  bool follow_camera(const Eigen::Isometry3d& X_WC, int* blocks_cleared);

  /// Fuses one depth image (CV_32FC1, metres along the optical axis, 0 = no depth, the
  /// camera's size) taken from X_WC. Voxels within the truncation band of a measured depth
  /// get the running-average update; voxels more than a truncation behind are untouched.
  /// Preconditions (the caller validates input): size matches, X_WC finite and rigid.
  IntegrateStats integrate(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC);

  /// Renders the fused surface seen from X_WC into *depth_m (CV_32FC1, the camera's size,
  /// 0 where no surface of weight >= min_weight lies within the depth range): the first
  /// positive-to-negative zero crossing along each ray, located by trilinear interpolation.
  /// `hint_depth_m` (optional, CV_32FC1 metres, 0 = none), usually the frame just integrated
  /// from the same pose, lets each ray start its march just in front of the measured depth.
  RaycastStats raycast(const Eigen::Isometry3d& X_WC, cv::Mat* depth_m, const cv::Mat* hint_depth_m = nullptr);

  /// Every surface point the volume holds, world frame: one point per zero crossing between
  /// two neighbouring voxels (along x, y and z) that both have weight >= min_weight and lie
  /// within the truncation band, placed by linear interpolation. Unlike a raycast this keeps
  /// what the camera no longer sees (the blocks under the feet). *points_W is overwritten.
  void extract_surface_W(std::vector<Eigen::Vector3f>* points_W);

 private:
  struct Ray;
  void mark_blocks(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC);
  void integrate_block(int slot, const cv::Mat& depth_m, const Eigen::Isometry3d& X_CW);
  void compute_ray_ranges(const Eigen::Isometry3d& X_WC);
  float trace(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float t_near, float t_far,
              float t_hint) const;
  float refine_crossing(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float ta, float fa, float tb,
                        float fb, float voxel_step) const;
  bool sample_trilinear(const Eigen::Vector3f& p_W, float* tsdf) const;
  void fill_between_rays(cv::Mat* depth_m);
  Eigen::Vector3i wanted_origin_block(const Eigen::Isometry3d& X_WC) const;

  PinholeCamera camera_;
  FusionOptions options_;
  TsdfVolume volume_;
  WorkerPool pool_;
  bool placed_ = false;

  // Per-frame scratch, sized once.
  std::unique_ptr<std::atomic<uint32_t>[]> mark_stamp_;  // per slot: frame that marked it
  uint32_t frame_stamp_ = 0;
  std::vector<std::vector<int>> marked_per_thread_;
  std::vector<int> marked_slots_;
  static constexpr int kTilePx = 16;
  int tiles_x_ = 0, tiles_y_ = 0;
  std::vector<float> tile_near_, tile_far_;
  std::vector<std::vector<Eigen::Vector3f>> surface_per_thread_;
};

}  // namespace foothold::fusion
