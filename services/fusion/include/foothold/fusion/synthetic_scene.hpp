// An analytic scene of boxes on a ground plane with exact depth rendering and a stereo noise
// model, for the tests and the benchmark (the simulator is not a dependency of fusion).
#pragma once

#include <Eigen/Geometry>
#include <opencv2/core.hpp>

#include <random>
#include <vector>

#include "foothold/fusion/camera.hpp"

namespace foothold::fusion {

struct SceneBox {
  Eigen::Vector3d center_W = Eigen::Vector3d::Zero();  // metres
  Eigen::Vector3d size = Eigen::Vector3d::Ones();      // full extents, metres
  double yaw_rad = 0.0;                                // about world z
};

struct SyntheticScene {
  double ground_z = 0.0;  // the ground plane z = ground_z, metres
  std::vector<SceneBox> boxes;

  /// Exact depth (metres along the optical axis, 0 = nothing within max_range_m) of the first
  /// surface each pixel centre's ray meets, seen from X_WC (camera frame as in camera.hpp).
  void render_depth(const PinholeCamera& camera, const Eigen::Isometry3d& X_WC, cv::Mat* depth_m,
                    double max_range_m = 20.0) const;
  /// Depth along the unit-z ray direction dir_W from origin_W (dir_W need not be unit:
  /// the result is in multiples of it), or 0 when nothing is hit.
  double ray_depth(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W, double max_t) const;
};

/// Ground plus a cinder-block field (single and stacked blocks, some yawed) 1-4 m ahead of
/// the origin along +x.
SyntheticScene block_field_scene();

/// The head camera of a walking robot: at height_m above (x, y), looking along yaw_rad,
/// pitched down by pitch_down_rad.
Eigen::Isometry3d head_camera_pose(double x_m, double y_m, double yaw_rad, double height_m = 1.65,
                                   double pitch_down_rad = 0.7);

/// One half-revolution sweep of a spinning planar LIDAR at origin_W whose spindle points along
/// world +x (the MultiSense SL's Hokuyo: `beams` over 270 degrees per line, `lines` lines
/// evenly over 180 degrees of spindle), exact returns within max_range_m, world frame.
std::vector<Eigen::Vector3f> lidar_sweep(const SyntheticScene& scene, const Eigen::Vector3d& origin_W, int lines,
                                         int beams, double max_range_m);

/// Disparity (CV_16UC1, 1/16 px) of a true depth image with Gaussian disparity noise of
/// sigma_px pixels, rounded to 1/16 px; 0 where the depth is 0.
void noisy_disparity(const cv::Mat& depth_m, const PinholeCamera& camera, double sigma_px, std::mt19937* rng,
                     cv::Mat* disparity16);

/// Pixels whose true depth jumps by more than jump_m (plus 2 % of the depth) to a neighbour
/// within radius_px, or that border a pixel without depth: CV_8UC1, 1 = near an edge.
cv::Mat depth_edge_band(const cv::Mat& truth_m, int radius_px, double jump_m);

/// Depth error of an estimate against the truth over the pixels where mask != 0 and both have
/// depth: RMS, the fraction beyond `outlier_m`, and how many pixels were compared.
struct DepthErrors {
  int pixels = 0;
  double rms_m = 0.0;
  double outlier_fraction = 0.0;
};
DepthErrors depth_errors(const cv::Mat& estimate_m, const cv::Mat& truth_m, const cv::Mat& mask, double outlier_m);

/// Edge sharpness. Edge pixels: pixels with mask != 0 whose true depth is more than jump_m
/// nearer than a 4-neighbour's (the foreground side of a depth edge). Misplaced pixels:
/// pixels within radius_px of an edge pixel whose estimate is off by more than jump_m (the
/// surface bled across the edge or was eaten back). mean_width_m = the misplaced pixels'
/// footprints on the surface (depth / fx) summed, per edge pixel: how far, on average, the
/// estimated edge lies from the true one. Pixels without an estimate are not counted.
struct EdgeErrors {
  int edge_pixels = 0;
  int misplaced_pixels = 0;
  double mean_width_m = 0.0;
};
EdgeErrors edge_errors(const cv::Mat& estimate_m, const cv::Mat& truth_m, const cv::Mat& mask, double fx_px,
                       int radius_px, double jump_m);

/// The quality figures of a fused view against the truth, as fusion-bench prints them and the
/// tests assert them. Compared pixels: true depth in (0, max_depth_m] and the true point more
/// than margin_m inside the box [lo_W, hi_W] (the volume; nearer its faces the truncation band
/// is cut off). `surface`: those more than 2 px from a depth edge of over 5 cm
/// (depth_edge_band); `edges`: edge_errors over all compared pixels, radius 3 px, jump 5 cm.
struct FusionQuality {
  DepthErrors raw_surface, fused_surface;
  EdgeErrors raw_edges, fused_edges;
  cv::Mat compared;  // CV_8UC1, 1 = compared pixel
  cv::Mat surface;   // CV_8UC1, 1 = compared and away from edges
};
FusionQuality compare_with_truth(const cv::Mat& raw_m, const cv::Mat& fused_m, const cv::Mat& truth_m,
                                 const PinholeCamera& camera, const Eigen::Isometry3d& X_WC,
                                 const Eigen::Vector3d& lo_W, const Eigen::Vector3d& hi_W, double margin_m,
                                 double max_depth_m);

}  // namespace foothold::fusion
