// Fusion quality on the simulator's stereo: walks toward the thesis' lab course and the DRC
// finals-like course (multisense-sim's StereoSimulator with all its error models, each frame
// through stereo-filter's speckle filter as in the stack), compared with the simulator's true
// depth on the last view.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <foothold/common/config.hpp>
#include <foothold/common/terrain_course.hpp>

#include "foothold/fusion/stereo_fusion.hpp"
#include "foothold/fusion/synthetic_scene.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/multisense_sim/stereo.hpp"
#include "foothold/stereo_filter/speckle_filter.hpp"

namespace ff = foothold::fusion;
namespace fm = foothold::multisense_sim;

namespace {

struct WalkResult {
  ff::FusionQuality quality;
  int frames = 0;
  // The whole-volume cloud (STEREO_FUSED_CLOUD) against the course's boxes; "near": within
  // 2.5 m of the last camera (the next footholds; beyond, one frame's noise is 4-8 cm).
  int cloud_points = 0, near_points = 0;
  double cloud_within_2cm = 0.0, near_within_2cm = 0.0;  // fractions within 2 cm of the course's surface
  double deepest_inside_m = 0.0, near_deepest_inside_m = 0.0;  // inside a box or the ground
};

// Signed distance to the course's solid (boxes and the ground half-space), metres, > 0 outside.
double course_sdf(const foothold::terrain::World& world, const Eigen::Vector3d& p_W) {
  double sdf = p_W.z() - world.course().ground_z;
  for (const foothold::terrain::Box& box : world.course().boxes) {
    const Eigen::Vector3d q = (box.X_WB.inverse() * p_W).cwiseAbs() - 0.5 * box.size;
    sdf = std::min(sdf, q.cwiseMax(0.0).norm() + std::min(0.0, q.maxCoeff()));
  }
  return sdf;
}

// Like `multisense-sim --stereo-walk X,0,0 --frames N` (5 cm per frame along +x), then
// stereo-filter, then fusion.
WalkResult fuse_walk(const std::string& course, double start_x_m, int frames, uint64_t seed) {
  const foothold::terrain::World world(foothold::terrain::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/" + course));
  const fm::SimOptions sim =
      fm::SimOptions::from_config(foothold::Config::load(FOOTHOLD_SOURCE_DIR "/config/multisense_sim.yaml"));
  fm::StereoSimulator stereo(world, sim.stereo, seed);
  ff::PinholeCamera camera;
  camera.width = sim.stereo.width, camera.height = sim.stereo.height;
  camera.fx = sim.stereo.fx_px, camera.fy = sim.stereo.fy_px;
  camera.cx = sim.stereo.cx_px, camera.cy = sim.stereo.cy_px;
  camera.baseline_m = sim.stereo.baseline_m;
  const ff::FusionOptions options;
  ff::StereoFusion fusion(camera, options);
  foothold::stereo_filter::SpeckleFilter speckle_filter;

  fm::StereoFrame frame;
  cv::Mat filtered;
  Eigen::Isometry3d X_WC;
  WalkResult result;
  for (int k = 0; k < frames; ++k) {
    const Eigen::Isometry3d X_WS = fm::stance_on_course(world, sim.robot, start_x_m + 0.05 * k, 0.0, 0.0);
    X_WC = fm::left_camera_from_pelvis(sim.robot, fm::pelvis_from_stance(sim.robot, X_WS));
    stereo.render(X_WC, &frame);
    filtered = frame.disparity.clone();
    speckle_filter.apply(&filtered);
    if (fusion.process_disparity(filtered, X_WC, course + " frame " + std::to_string(k)).fused) ++result.frames;
  }
  cv::Mat raw, truth;
  ff::disparity_to_depth(filtered, camera, options.min_depth_m, options.max_depth_m, &raw);
  ff::depth_mm_to_m(frame.depth_mm, 1e-3, 1e3, &truth);
  const ff::TsdfVolume& volume = fusion.fusion().volume();
  std::vector<Eigen::Vector3f> cloud_W;
  fusion.fusion().extract_surface_W(&cloud_W);
  int within = 0, near_within = 0;
  for (const Eigen::Vector3f& p : cloud_W) {
    const double sdf = course_sdf(world, p.cast<double>());
    const bool near = (p.cast<double>() - X_WC.translation()).norm() <= 2.5;
    ++result.cloud_points;
    within += std::abs(sdf) <= 0.02;
    result.deepest_inside_m = std::max(result.deepest_inside_m, -sdf);
    if (!near) continue;
    ++result.near_points;
    near_within += std::abs(sdf) <= 0.02;
    result.near_deepest_inside_m = std::max(result.near_deepest_inside_m, -sdf);
  }
  result.cloud_within_2cm = static_cast<double>(within) / std::max(1, result.cloud_points);
  result.near_within_2cm = static_cast<double>(near_within) / std::max(1, result.near_points);
  result.quality = ff::compare_with_truth(raw, fusion.fused_depth_m(), truth, camera, X_WC, volume.min_corner_W(),
                                          volume.max_corner_W(), 0.08, options.max_depth_m);
  return result;
}

void expect_issue_figures(const WalkResult& walk) {
  const ff::FusionQuality& q = walk.quality;
  ASSERT_GE(walk.frames, 10);
  ASSERT_GT(q.raw_surface.pixels, 100000);
  // Fusion covers what the filtered frame shows (it also fills the frame's holes).
  EXPECT_GT(q.fused_surface.pixels, 0.97 * q.raw_surface.pixels);
  // Issue 10: fused RMS <= 1.5 cm and at least 2x lower than a raw filtered frame.
  EXPECT_LE(q.fused_surface.rms_m, 0.015);
  EXPECT_LE(q.fused_surface.rms_m, 0.5 * q.raw_surface.rms_m);
  // Block edges stay sharp: no more surface misplaced across a depth edge than in one raw
  // frame (whose edges the simulator fattens by up to 3 px), and under a voxel per edge pixel.
  ASSERT_GT(q.fused_edges.edge_pixels, 1000);
  EXPECT_LE(q.fused_edges.mean_width_m, q.raw_edges.mean_width_m);
  EXPECT_LT(q.fused_edges.mean_width_m, 0.02);
  // The cloud the stack segments, block edges and risers included: near the robot within a
  // voxel of the boxes (the rest lies in front of them, not inside) and never more than
  // 2.5 cm inside one; everywhere, inside by no more than the far stereo noise.
  ASSERT_GT(walk.near_points, 5000);
  EXPECT_GE(walk.near_within_2cm, 0.975);
  EXPECT_LE(walk.near_deepest_inside_m, 0.025);
  EXPECT_GE(walk.cloud_within_2cm, 0.97);
  EXPECT_LE(walk.deepest_inside_m, 0.06);
  std::printf("cloud: %d points, %.2f %% within 2 cm of the course, deepest %.3f m inside; within 2.5 m: %d points, "
              "%.2f %%, deepest %.3f m\n",
              walk.cloud_points, 100.0 * walk.cloud_within_2cm, walk.deepest_inside_m, walk.near_points,
              100.0 * walk.near_within_2cm, walk.near_deepest_inside_m);
  ::testing::Test::RecordProperty("raw_rms_m", std::to_string(q.raw_surface.rms_m));
  ::testing::Test::RecordProperty("fused_rms_m", std::to_string(q.fused_surface.rms_m));
  ::testing::Test::RecordProperty("raw_edge_width_m", std::to_string(q.raw_edges.mean_width_m));
  ::testing::Test::RecordProperty("fused_edge_width_m", std::to_string(q.fused_edges.mean_width_m));
  std::printf("fused rms %.4f m, raw rms %.4f m (%.2fx); edge width fused %.4f m, raw %.4f m\n",
              q.fused_surface.rms_m, q.raw_surface.rms_m, q.raw_surface.rms_m / q.fused_surface.rms_m,
              q.fused_edges.mean_width_m, q.raw_edges.mean_width_m);
}

}  // namespace

TEST(FusionOnSimulatedStereo, LabCourseWalkMeetsTheQualityFigures) {
  expect_issue_figures(fuse_walk("thesis_lab_course.yaml", 0.5, 12, 3));
}

TEST(FusionOnSimulatedStereo, DrcFinalsCourseWalkMeetsTheQualityFigures) {
  expect_issue_figures(fuse_walk("drc_finals_like.yaml", -0.5, 12, 4));
}
