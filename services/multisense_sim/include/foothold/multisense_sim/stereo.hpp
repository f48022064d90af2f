// The stereo head: renders the true depth of the course from the left camera (and the right,
// for occlusions) by rasterising the box faces, then turns it into the disparity an SGM
// matcher would give: sub-pixel noise that grows on slanted surfaces, wavy fattened edges,
// occlusion holes, blobs without a match and small speckle blobs of spurious disparity.
#pragma once

#include <Eigen/Geometry>

#include <opencv2/core.hpp>

#include <cstdint>
#include <vector>

#include "foothold/common/terrain_course.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"

namespace foothold::multisense_sim {

/// Why a disparity pixel differs from the truth (StereoFrame::error_label).
enum PixelError : uint8_t {
  kPixelTrue = 0,      // truth plus sub-pixel noise
  kPixelSpeckle = 1,   // spurious disparity blob
  kPixelHole = 2,      // no-match blob
  kPixelOccluded = 3,  // not visible from the right camera, or outside its image
  kPixelEdge = 4,      // foreground bled over an edge
  kPixelEmpty = 5,     // nothing within the disparity range
};

struct StereoFrame {
  cv::Mat left;             // CV_8UC1 gray image
  cv::Mat disparity;        // CV_16UC1 in 1/16 px, 0 = no match (all errors included)
  cv::Mat depth_mm;         // CV_16UC1 true depth along the optical axis, mm, 0 = none
  cv::Mat true_disparity;   // CV_32FC1 true disparity, px, 0 = none
  cv::Mat error_label;      // CV_8UC1 PixelError
  std::vector<int> speckle_areas_px;  // the speckle blobs of this frame, pixels each
};

class StereoSimulator {
 public:
  StereoSimulator(const terrain::World& world, const StereoOptions& options, uint64_t seed);

  /// Renders one frame seen from the left camera at X_WC (z forward, x right, y down).
  /// Reuses the frame's buffers.
  void render(const Eigen::Isometry3d& X_WC, StereoFrame* frame);

  const StereoOptions& options() const { return options_; }

 private:
  // Inverse depth (1/z, 1/m; 0 = nothing) and face id per pixel for one camera.
  void rasterise(const Eigen::Isometry3d& X_WC, std::vector<float>* inv_depth,
                 std::vector<int32_t>* face_id) const;
  void add_wavy_edges(std::vector<float>* disparity, std::vector<uint8_t>* label);
  void add_holes(std::vector<float>* disparity, std::vector<uint8_t>* label);
  void add_speckles(std::vector<float>* disparity, std::vector<uint8_t>* label,
                    std::vector<int>* areas);
  // Grows a random connected blob of `area` pixels from `seed` over pixels where
  // allowed(pixel) holds and no blob is yet; returns its pixels.
  template <class Allowed>
  void grow_blob(int seed, int area, Allowed&& allowed, std::vector<int>* pixels);
  uint64_t next_random();
  double uniform01() { return static_cast<double>(next_random() >> 11) * 0x1.0p-53; }
  int poisson(double mean);

  const terrain::World& world_;
  StereoOptions options_;
  uint64_t rng_state_;
  std::vector<float> gauss_table_;
  std::vector<float> inv_depth_left_, inv_depth_right_, disparity_, truth_;
  std::vector<int> column_width_;
  std::vector<int32_t> face_left_, face_right_;
  std::vector<uint8_t> label_;
  std::vector<uint32_t> blob_stamp_;
  uint32_t stamp_ = 0;
  std::vector<int> frontier_, blob_pixels_;
};

}  // namespace foothold::multisense_sim
