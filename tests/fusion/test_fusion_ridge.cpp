// The fused surface at the ridge of the DRC course's 15 deg ramp-down pallet (issue 11): the
// robot walks the flat top toward the ridge with the head pitched 55 deg down, as
// `./foothold demo --stereo` did until session 7 (65 deg since), on multisense-sim's stereo (all its error models) through
// stereo-filter's speckle filter, and the whole-volume cloud (the STEREO_FUSED_CLOUD the stack
// segments) is compared with the course's boxes.
//
// Truth at the ridge (y = -0.3): the flat top (z 0.35) ends at x 5.195; the ramp block's back
// face rises from (5.206, 0.355) to the ridge at (5.245, 0.500), then the top falls at 15 deg.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <foothold/common/config.hpp>
#include <foothold/common/geometry.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/terrain_course.hpp>

#include "foothold/fusion/stereo_fusion.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/multisense_sim/stereo.hpp"
#include "foothold/stereo_filter/speckle_filter.hpp"

namespace ff = foothold::fusion;
namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;

namespace {

// Signed distance to the course's solid (boxes and the ground half-space), metres, > 0 outside.
// Inside touching boxes it is that of the box reaching furthest (a lower bound of the depth).
double course_sdf(const ft::World& world, const Eigen::Vector3d& p_W) {
  double sdf = p_W.z() - world.course().ground_z;
  for (const ft::Box& box : world.course().boxes) {
    const Eigen::Vector3d q = (box.X_WB.inverse() * p_W).cwiseAbs() - 0.5 * box.size;
    const double outside = q.cwiseMax(0.0).norm();
    const double inside = std::min(0.0, q.maxCoeff());
    sdf = std::min(sdf, outside + inside);
  }
  return sdf;
}

struct Walk {
  int frames = 0;
  int dropped = 0;
  std::vector<Eigen::Vector3f> cloud_W;
};

// Stands `frames_per_stance` frames at each stance from x0 to x1 (y = -0.23, the right foot on
// the ramp row's blocks) and moves `step_m` in `swing_frames` frames between stances. The
// simulator renders frame k from the pose of frame k - lag, lag drawn in [0, max_lag] for one
// frame in three (0 otherwise), while fusion is given frame k's pose: a renderer that lags its
// pose stream (see README, Measured: the simulator's stale poses).
Walk walk_to_ridge(double x0, double x1, double step_m, int frames_per_stance, int swing_frames, int max_lag,
                   bool align) {
  const ft::World world(ft::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/drc_finals_like.yaml"));
  fm::SimOptions sim =
      fm::SimOptions::from_config(foothold::Config::load(FOOTHOLD_SOURCE_DIR "/config/multisense_sim.yaml"));
  sim.robot.X_PH.linear() = foothold::rotation_from_rpy(0.0, 55.0 * M_PI / 180.0, 0.0);  // the stereo-mode neck until session 7
  fm::StereoSimulator stereo(world, sim.stereo, 7);
  ff::PinholeCamera camera;
  camera.width = sim.stereo.width, camera.height = sim.stereo.height;
  camera.fx = sim.stereo.fx_px, camera.fy = sim.stereo.fy_px;
  camera.cx = sim.stereo.cx_px, camera.cy = sim.stereo.cy_px;
  camera.baseline_m = sim.stereo.baseline_m;
  ff::FusionOptions options;
  options.align_to_model = align;
  ff::StereoFusion fusion(camera, options);
  foothold::stereo_filter::SpeckleFilter speckle_filter;

  std::vector<double> xs;
  for (double x = x0; x <= x1 + 1e-9; x += step_m) {
    for (int r = 0; r < frames_per_stance; ++r) xs.push_back(x);
    for (int i = 1; i < swing_frames && x + step_m <= x1 + 1e-9; ++i) xs.push_back(x + step_m * i / swing_frames);
  }
  const auto camera_at = [&](double x) {
    const Eigen::Isometry3d X_WS = fm::stance_on_course(world, sim.robot, x, -0.23, 0.0);
    return fm::left_camera_from_pelvis(sim.robot, fm::pelvis_from_stance(sim.robot, X_WS));
  };
  std::mt19937 rng(5);
  fm::StereoFrame frame;
  cv::Mat filtered;
  Walk walk;
  foothold::log::set_sink([](foothold::log::Level, const std::string&) {});  // one line per dropped frame
  for (std::size_t k = 0; k < xs.size(); ++k) {
    const int lag = max_lag > 0 && rng() % 3 == 0 ? static_cast<int>(rng() % (max_lag + 1)) : 0;
    stereo.render(camera_at(xs[k >= static_cast<std::size_t>(lag) ? k - lag : 0]), &frame);
    filtered = frame.disparity.clone();
    speckle_filter.apply(&filtered);
    const ff::FrameOutcome outcome =
        fusion.process_disparity(filtered, camera_at(xs[k]), "frame " + std::to_string(k), false);
    ++walk.frames;
    if (!outcome.fused) ++walk.dropped;
  }
  foothold::log::set_sink({});
  fusion.fusion().extract_surface_W(&walk.cloud_W);
  std::printf("%d of %d frames dropped\n", walk.dropped, walk.frames);
  return walk;
}

struct RidgeFigures {
  int points = 0;              // fused points on the right pallets, x 4.6 .. 5.8
  double within_2cm = 0.0;     // fraction of those within 2 cm of the course's surface
  double max_inside_m = 0.0;   // deepest fused point inside a solid box
  int inside_2cm = 0;          // fused points more than 2 cm inside a box
  double max_top_error_m = 0;  // slice y -0.38 .. -0.22, per 2 cm of x in 4.9 .. 5.45: highest fused z - truth top
  int top_bins = 0;
};

RidgeFigures ridge_figures(const std::vector<Eigen::Vector3f>& cloud_W) {
  const ft::World world(ft::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/drc_finals_like.yaml"));
  RidgeFigures f;
  int within = 0;
  std::map<int, float> top;
  for (const Eigen::Vector3f& p : cloud_W) {
    if (p.x() < 4.6 || p.x() > 5.8 || p.y() < -1.19 || p.y() > 0.0 || p.z() < 0.2) continue;
    ++f.points;
    const double sdf = course_sdf(world, p.cast<double>());
    within += std::abs(sdf) <= 0.02;
    f.max_inside_m = std::max(f.max_inside_m, -sdf);
    f.inside_2cm += sdf < -0.02;
    if (p.y() > -0.38 && p.y() < -0.22 && p.x() >= 4.9 && p.x() < 5.45) {
      const int bin = static_cast<int>(std::floor(p.x() / 0.02));
      auto it = top.find(bin);
      if (it == top.end()) top.emplace(bin, p.z());
      else it->second = std::max(it->second, p.z());
    }
  }
  f.within_2cm = f.points > 0 ? static_cast<double>(within) / f.points : 0.0;
  for (const auto& [bin, z] : top) {
    // The truth top over the bin: the highest surface anywhere in it (the back face rises
    // 15 cm within 4 cm of x).
    double truth = -1.0;
    for (int i = 0; i <= 4; ++i) {
      ft::RayHit hit;
      if (world.surface_below(0.02 * (bin + i / 4.0), -0.3, 10.0, &hit)) truth = std::max(truth, hit.point_W.z());
    }
    f.max_top_error_m = std::max(f.max_top_error_m, std::abs(z - truth));
    ++f.top_bins;
  }
  std::printf("%d points, %.1f %% within 2 cm of the course, %d more than 2 cm inside a box (deepest %.3f m); "
              "ridge top error over %d bins: max %.3f m\n",
              f.points, 100.0 * f.within_2cm, f.inside_2cm, f.max_inside_m, f.top_bins, f.max_top_error_m);
  return f;
}

void expect_ridge_within_tolerance(const RidgeFigures& f) {
  ASSERT_GT(f.points, 3000);
  ASSERT_GE(f.top_bins, 25);  // 4.90 .. 5.44 in 2 cm
  // The surface: 98 % of the points within a voxel of the truth, none more than 2 cm inside a
  // block (the stack's eroded ridge had points 7 cm inside the ramp block).
  EXPECT_GE(f.within_2cm, 0.98);
  EXPECT_EQ(f.inside_2cm, 0);
  // The ridge profile: the flat top ends, the back face and the 15 deg slope are where the
  // boxes put them, within 2.5 cm in height in every 2 cm of x (the eroded ridge was 15 cm low
  // at x 5.25).
  EXPECT_LE(f.max_top_error_m, 0.025);
}

}  // namespace

TEST(FusionAtTheRampRidge, StereoWalkKeepsTheRidgeAndBlockEdgesWithinAVoxel) {
  const Walk walk = walk_to_ridge(3.5, 5.05, 0.05, 3, 1, 0, true);
  EXPECT_EQ(walk.dropped, 0);
  expect_ridge_within_tolerance(ridge_figures(walk.cloud_W));
}

TEST(FusionAtTheRampRidge, FramesRenderedFromStalePosesAreNotFusedIntoTheRidge) {
  // 0.3 m steps over 12 frames (0.8 s at 15 Hz) with stances of 8 frames; the lag reaches
  // 12 frames, as the simulator's did in the stack (up to 0.8 s).
  const Walk aligned = walk_to_ridge(3.55, 5.05, 0.3, 8, 12, 12, true);
  const RidgeFigures with_alignment = ridge_figures(aligned.cloud_W);
  expect_ridge_within_tolerance(with_alignment);
  // Lags of a frame or two move the camera by under the correction limit and are fused.
  EXPECT_LT(aligned.dropped, aligned.frames / 4);
  EXPECT_GT(aligned.dropped, 5);
  // Without the alignment the same walk erodes the ridge as the stack did.
  const RidgeFigures without = ridge_figures(walk_to_ridge(3.55, 5.05, 0.3, 8, 12, 12, false).cloud_W);
  EXPECT_GT(without.inside_2cm, 50);
  EXPECT_GT(without.max_inside_m, 0.04);
}
