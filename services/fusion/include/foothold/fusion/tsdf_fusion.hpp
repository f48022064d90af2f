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
  /// Truncation distance per measurement, metres: `truncation_sigmas` times the stereo depth
  /// noise at the measured depth z, sigma_z = z^2 sigma_d / (f b), clamped to [min, max]. A
  /// fixed band too narrow for far noise biases the far surface backwards (measurements in
  /// front of a voxel more than a band away are not averaged in) and one wide enough for 4 m
  /// rounds every near corner: at 0.2 px this gives 4 cm up to 1.6 m, 14 cm at 3 m, 16 cm from 3.2 m.
  double truncation_min_m = 0.04;
  double truncation_max_m = 0.16;
  double truncation_sigmas = 3.0;
  /// Disparity noise of one stereo match, pixels (MultiSense SGM: 0.1-0.3 px).
  double disparity_sigma_px = 0.2;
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
  /// ground 1-4 m ahead of the feet. Surfaces near the camera's own height hold no
  /// footholds (1.3 m above the feet), while those below the feet are where a descent goes:
  /// at 1.2 the 2.08 m volume spans 0.76 m below to 1.32 m above the feet (Atlas, camera
  /// 1.48 m above the stance), at 1.0 only 0.56 m below.
  double lookahead_m = 1.5;
  double center_below_camera_m = 1.2;
  /// The volume moves once the wanted centre is more than recenter_distance_m (metres) from
  /// the current centre along x or y, or more than recenter_vertical_m along z: the camera
  /// left the central region. Vertically the volume must follow closely: walking down a
  /// flight, 0.5 m (up to 0.64 m in whole blocks) left its floor above the next tread down
  /// (stereo stairs, on the third tread down at z 0.32: nothing below 0.27 m fused, neither
  /// the next tread at 0.15 nor the ground). A vertical move clears a layer of blocks.
  double recenter_distance_m = 0.5;
  double recenter_vertical_m = 0.2;

  /// Block culling: one pixel in `block_sample_stride_px` (each direction) marks the blocks
  /// its truncation band crosses; only those blocks are integrated.
  int block_sample_stride_px = 4;
  /// The raycast traces one ray per `raycast_stride_px` pixels in each direction and fills
  /// the pixels between (interpolating where the traced neighbours agree). 2 loses nothing at
  /// 2 cm voxels inside 4 m, where a voxel spans more than 2 pixels.
  int raycast_stride_px = 2;
  /// Trace one ray per 2 x stride pixels first, then the stride lattice only in cells whose
  /// corners do not agree on one surface (depth edges, holes); the rest is interpolated.
  bool raycast_coarse_first = true;
  /// Worker threads including the caller.
  int threads = 2;

  /// Frame-to-model alignment before each integration (see TsdfFusion::align): the frame's
  /// points are moved onto the fused surface by Gauss-Newton on the TSDF, so that a frame
  /// whose pose is a little off (latency, a stale or jittering pose) does not smear the
  /// surfaces; a frame that cannot be brought onto the surface is not integrated.
  bool align_to_model = true;
  /// Integrate with the refined pose (true) or with the given one, using the alignment only
  /// to judge the frame (false).
  bool align_apply_correction = false;
  /// One pixel in this many (each direction) is a sample point.
  int align_stride_px = 12;
  int align_iterations = 5;
  /// Samples needed on observed surface for the frame to be judged (fewer: a new view,
  /// integrated as given).
  int align_min_points = 150;
  /// A frame whose correction moves its samples further than this along the fused surface's
  /// normal (AlignResult::shift_m) is not integrated. Only what the view constrains counts:
  /// the pose change itself is free to drift along a floor or along treads seen from above
  /// (up to 4.6 cm on the stairs' landing with exact poses), where it moves no sample. Exact
  /// poses shift by at most 0.8 cm there; a frame taken 6 cm behind its pose, by 4.8 cm.
  double align_max_shift_m = 0.02;
  /// After alignment, the fraction of judged samples that lie more than
  /// `align_outlier_bands` of their truncation band in front of the fused surface, inside
  /// space the volume has seen empty, may be at most this; a frame above it contradicts what
  /// was fused (typically: it was taken from elsewhere than its pose says).
  double align_max_free_space_fraction = 0.05;
  double align_outlier_bands = 0.9;
  /// This many frames rejected in a row restart the volume: it is then the volume that is
  /// wrong (or the world changed), not the frames. 10 s at 15 Hz: the stack's simulator
  /// rendered from stale poses for up to 64 frames in a row (README), and restarting on such
  /// a run rebuilds the volume from the stale frames.
  int align_reset_after = 150;
};

/// The truncation band half-width for a measurement at depth_m, metres (see FusionOptions).
double truncation_at_m(const FusionOptions& options, const PinholeCamera& camera, double depth_m);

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

/// What TsdfFusion::align found for one frame.
struct AlignResult {
  Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();  // the refined pose
  int points = 0;             // samples on observed surface (judged)
  bool judged = false;        // points >= align_min_points
  bool consistent = true;     // judged and within the limits, or not judged
  double correction_m = 0.0, correction_deg = 0.0;  // refined pose against the given one
  // How far the correction moves the samples along the fused surface's normal (weighted
  // rms, metres): its part in the directions the view constrains. Sliding along a floor, or
  // along treads seen only from above, moves nothing.
  double shift_m = 0.0;
  double free_space_fraction = 0.0;  // judged samples in fused free space (after alignment)
  double rms_m = 0.0;         // residual of the inlier samples after alignment
  int iterations = 0;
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

  /// Aligns a depth image (as for integrate()) taken from about X_WC_guess with the fused
  /// surface: Gauss-Newton on the fused TSDF sampled at one pixel in align_stride_px^2,
  /// with a Huber weight and a small prior toward the guess (directions the view does not
  /// constrain, such as sliding along flat ground, stay where the guess put them). Only
  /// samples whose 8 trilinear corners have weight >= min_weight count. The result is
  /// `consistent` unless enough samples were judged and the correction moves them more
  /// than align_max_shift_m along the surface (shift_m) or too many samples still lie in
  /// fused free space.
  /// Reads the volume only.
  AlignResult align(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC_guess);

  /// Renders the fused surface seen from X_WC into *depth_m (CV_32FC1, the camera's size,
  /// 0 where no surface of weight >= min_weight lies within the depth range): the first
  /// positive-to-negative zero crossing along each ray, located by trilinear interpolation.
  /// `hint_depth_m` (optional, CV_32FC1 metres, 0 = none), usually the frame just integrated
  /// from the same pose, lets each ray look for the crossing around its measured depth first
  /// (when the voxel a band in front of it is observed free space) instead of marching.
  RaycastStats raycast(const Eigen::Isometry3d& X_WC, cv::Mat* depth_m, const cv::Mat* hint_depth_m = nullptr);

  /// Every surface point the volume holds, world frame: one point per zero crossing between
  /// two neighbouring voxels (along x, y and z) that both have weight >= min_weight and lie
  /// within the truncation band, placed by linear interpolation. Where a top was seen only from
  /// above (the voxel under it unseen, at the border of every view that saw it), the crossing
  /// is continued from the two voxels above it, at most one voxel down and only level with a
  /// neighbouring column's crossing. Unlike a raycast this keeps what the camera no longer sees
  /// (the blocks under the feet). *points_W is overwritten.
  void extract_surface_W(std::vector<Eigen::Vector3f>* points_W);

 private:
  struct Ray;
  void mark_blocks(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC);
  void integrate_block(int slot, const cv::Mat& depth_m, const Eigen::Isometry3d& X_CW);
  void compute_ray_ranges(const Eigen::Isometry3d& X_WC);
  // The raycaster works in voxel units relative to the volume's minimum corner (q = p_W / s -
  // 8 origin_block), where the volume's axis tables give addresses without the ring wrap.
  // t_measured: the frame's depth on this ray (0 = none), band: its truncation.
  float trace(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float metres_per_t, float t_near, float t_far,
              float t_measured, float band) const;
  float crossing_near_measurement(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float t_measured, float band,
                                  float voxel_step) const;
  float refine_crossing(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float ta, float fa, float tb, float fb,
                        float voxel_step) const;
  float regula_falsi(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float ta, float fa, float tb,
                     float fb) const;
  const Voxel& nearest_voxel(const Eigen::Vector3f& q) const;

  bool sample_trilinear(const Eigen::Vector3f& q, float* tsdf) const;
  /// The 8 voxels around q (voxel units): corner k is data()[tx[k & 1] + ty[(k >> 1) & 1] +
  /// tz[k >> 2]], and frac the position inside the cell. False when the cell leaves the volume.
  bool trilinear_cell(const Eigen::Vector3f& q, const int32_t** tx, const int32_t** ty, const int32_t** tz,
                      float frac[3]) const;
  // Trilinear value and gradient (per voxel) where all 8 corners have weight >= min_weight.
  bool sample_with_gradient(const Eigen::Vector3f& q, uint16_t min_weight, float* tsdf, Eigen::Vector3f* gradient) const;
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
  std::vector<Eigen::Vector3f> align_points_C_;
  std::vector<float> align_band_;
  // One alignment pass's normal equations and counts, per thread.
  struct AlignSums {
    Eigen::Matrix<double, 6, 6> H;
    Eigen::Matrix<double, 6, 1> b;
    int points = 0;      // samples on observed surface
    int free_space = 0;  // of those, far in front of the fused surface
    int inliers = 0;
    double inlier_sq = 0.0;
    double weight_sum = 0.0;  // of the samples in H
    void clear() {
      H.setZero();
      b.setZero();
      points = free_space = inliers = 0;
      inlier_sq = weight_sum = 0.0;
    }
  };
  std::vector<AlignSums> align_sums_;
};

}  // namespace foothold::fusion
