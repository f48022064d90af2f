// Specification of the TSDF fusion library on analytic scenes (boxes on a ground plane whose
// depth images are rendered exactly, plus Gaussian disparity noise where stated).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <foothold/common/log.hpp>

#include "foothold/fusion/stereo_fusion.hpp"
#include "foothold/fusion/synthetic_scene.hpp"
#include "foothold/fusion/tsdf_fusion.hpp"
#include "foothold/fusion/tsdf_volume.hpp"

namespace ff = foothold::fusion;

namespace {

constexpr double kVoxel = 0.02;

bool inside(const Eigen::Vector3d& p, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, double margin) {
  return (p.array() > lo.array() + margin).all() && (p.array() < hi.array() - margin).all();
}

Eigen::Vector3d point_W(const ff::PinholeCamera& camera, const Eigen::Isometry3d& X_WC, int u, int v, double z) {
  return X_WC * Eigen::Vector3d((u - camera.cx) / camera.fx * z, (v - camera.cy) / camera.fy * z, z);
}

// Pixels whose true depth is continuous over a (2r+1)^2 window (no depth edge nearby).
cv::Mat smooth_mask(const cv::Mat& truth, int r, double jump_m) {
  cv::Mat mask(truth.size(), CV_8UC1, cv::Scalar(0));
  for (int v = r; v < truth.rows - r; ++v)
    for (int u = r; u < truth.cols - r; ++u) {
      const float z = truth.at<float>(v, u);
      if (z <= 0.0f) continue;
      bool ok = true;
      for (int dv = -r; dv <= r && ok; ++dv)
        for (int du = -r; du <= r && ok; ++du) {
          const float n = truth.at<float>(v + dv, u + du);
          ok = n > 0.0f && std::abs(n - z) < jump_m + 0.02 * z;
        }
      mask.at<uint8_t>(v, u) = ok;
    }
  return mask;
}

}  // namespace

TEST(TsdfVolume, ShiftKeepsOverlappingBlocksAndClearsThoseThatLeft) {
  ff::TsdfVolume volume(kVoxel, Eigen::Vector3i(4, 3, 2));
  volume.reset(Eigen::Vector3i(10, -5, 0));
  // Tag one voxel per block with its world block x coordinate (in the weight).
  for (int slot = 0; slot < volume.block_count(); ++slot) {
    const Eigen::Vector3i b = volume.block_of_slot(slot);
    EXPECT_EQ(volume.slot_of_block(b), slot);
    ff::Voxel& tagged = volume.block_voxels(slot)[0];
    tagged.set_tsdf(0.5f);
    tagged.weight = static_cast<uint16_t>(b.x());
    volume.mark_block_observed(slot);
  }
  const int cleared = volume.shift_to(Eigen::Vector3i(12, -4, 0));
  // x keeps blocks 12, 13; y keeps -4, -3: 2 * 2 * 2 = 8 of 24 blocks stay.
  EXPECT_EQ(cleared, 24 - 8);
  for (int bx = 12; bx < 16; ++bx)
    for (int by = -4; by < -1; ++by)
      for (int bz = 0; bz < 2; ++bz) {
        const Eigen::Vector3i b(bx, by, bz);
        const int slot = volume.slot_of_block(b);
        ASSERT_GE(slot, 0);
        EXPECT_EQ(volume.block_of_slot(slot), b);
        const ff::Voxel& v = *volume.voxel(b * 8);
        const bool kept = bx < 14 && by < -2;
        EXPECT_EQ(volume.block_observed(slot), kept) << b.transpose();
        EXPECT_EQ(v.weight, kept ? bx : 0) << b.transpose();
      }
  EXPECT_EQ(volume.slot_of_block(Eigen::Vector3i(11, -4, 0)), -1);
  EXPECT_EQ(volume.voxel(Eigen::Vector3i(16 * 8, -4 * 8, 0)), nullptr);
}

TEST(TsdfFusion, KnownPlaneIntegratesToThatPlane) {
  const ff::PinholeCamera camera;
  ff::FusionOptions options;
  options.min_weight = 1.0f;
  ff::TsdfFusion fusion(camera, options);
  ff::SyntheticScene ground;  // the plane z = 0 alone
  ground.ground_z = 0.0;
  const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.0, 0.0, 0.3);
  cv::Mat truth;
  ground.render_depth(camera, X_WC, &truth);
  cv::Mat depth = truth.clone();
  depth.setTo(0.0f, depth > options.max_depth_m);
  fusion.integrate(depth, X_WC);

  // Every observed voxel column crosses zero at z = 0: locate the crossing between the two
  // voxel centres that bracket it.
  const ff::TsdfVolume& volume = fusion.volume();
  const Eigen::Vector3i g_lo = volume.origin_block() * 8;
  const Eigen::Vector3i g_hi = (volume.origin_block() + volume.blocks()) * 8;
  int columns = 0;
  double worst_m = 0.0;
  for (int gx = g_lo.x(); gx < g_hi.x(); gx += 3)
    for (int gy = g_lo.y(); gy < g_hi.y(); gy += 3)
      for (int gz = g_lo.z(); gz + 1 < g_hi.z(); ++gz) {
        const ff::Voxel* a = volume.voxel({gx, gy, gz});
        const ff::Voxel* b = volume.voxel({gx, gy, gz + 1});
        if (a->weight == 0 || b->weight == 0 || !(a->tsdf() < 0 && b->tsdf() >= 0)) continue;
        const double z_a = (gz + 0.5) * kVoxel;
        const double z0 = z_a + kVoxel * (-a->tsdf()) / (b->tsdf() - a->tsdf());
        worst_m = std::max(worst_m, std::abs(z0));
        ++columns;
      }
  // The visible ground inside the volume spans several square metres: thousands of columns.
  EXPECT_GT(columns, 2000);
  // Projective distances along a slanted view are linear in z on a plane, so the crossing is
  // exact up to float rounding and the voxel's nearest-pixel lookup.
  EXPECT_LT(worst_m, 0.25 * kVoxel);

  cv::Mat rendered;
  fusion.raycast(X_WC, &rendered);
  int compared = 0;
  double worst_ray_m = 0.0;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const float r = rendered.at<float>(v, u);
      if (r <= 0.0f) continue;
      ++compared;
      // The rendered point lies on the plane.
      worst_ray_m = std::max(worst_ray_m, std::abs(point_W(camera, X_WC, u, v, r).z()));
    }
  EXPECT_GT(compared, camera.width * camera.height / 3);
  EXPECT_LT(worst_ray_m, 0.5 * kVoxel);
}

TEST(TsdfFusion, RaycastDepthMatchesAnalyticDepthWithinOneVoxel) {
  const ff::PinholeCamera camera;
  ff::FusionOptions options;
  ff::TsdfFusion fusion(camera, options);
  const ff::SyntheticScene scene = ff::block_field_scene();
  const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.2, 0.1, 0.1);
  cv::Mat truth;
  scene.render_depth(camera, X_WC, &truth);
  cv::Mat depth = truth.clone();
  depth.setTo(0.0f, depth > options.max_depth_m);
  for (int i = 0; i < 2; ++i) fusion.integrate(depth, X_WC);  // reach min_weight = 2
  cv::Mat rendered;
  const ff::RaycastStats stats = fusion.raycast(X_WC, &rendered);
  EXPECT_GT(stats.pixels_with_depth, 0);

  const cv::Mat smooth = smooth_mask(truth, 3, 0.05);
  const Eigen::Vector3d lo = fusion.volume().min_corner_W(), hi = fusion.volume().max_corner_W();
  int expected = 0, found = 0, within_voxel = 0;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const float z = truth.at<float>(v, u);
      if (!smooth.at<uint8_t>(v, u) || z > options.max_depth_m) continue;
      if (!inside(point_W(camera, X_WC, u, v, z), lo, hi, options.truncation_max_m)) continue;
      ++expected;
      const float r = rendered.at<float>(v, u);
      if (r <= 0.0f) continue;
      ++found;
      within_voxel += std::abs(r - z) <= kVoxel;
    }
  ASSERT_GT(expected, 50000);
  EXPECT_GT(found, 0.98 * expected);
  EXPECT_GT(within_voxel, 0.995 * found);
}

TEST(TsdfFusion, MovingVolumeKeepsSurfacesThatStayInside) {
  const ff::PinholeCamera camera;
  ff::FusionOptions options;
  options.min_weight = 1.0f;
  ff::TsdfFusion fusion(camera, options);
  const ff::SyntheticScene scene = ff::block_field_scene();
  const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.0, 0.0, 0.0);
  cv::Mat truth;
  scene.render_depth(camera, X_WC, &truth);
  cv::Mat depth = truth.clone();
  depth.setTo(0.0f, depth > options.max_depth_m);
  fusion.integrate(depth, X_WC);
  cv::Mat before;
  fusion.raycast(X_WC, &before);
  const Eigen::Vector3i origin_before = fusion.volume().origin_block();

  // Walk 2 m forward without looking: the volume must follow, dropping what is behind.
  int cleared = 0;
  ASSERT_TRUE(fusion.follow_camera(ff::head_camera_pose(2.0, 0.0, 0.0), &cleared));
  const Eigen::Vector3i moved = fusion.volume().origin_block() - origin_before;
  EXPECT_GT(moved.x(), 0);
  EXPECT_EQ(moved.y(), 0);
  EXPECT_EQ(moved.z(), 0);
  EXPECT_GT(cleared, 0);
  EXPECT_LE(cleared, moved.x() * fusion.volume().blocks().y() * fusion.volume().blocks().z());

  cv::Mat after;
  fusion.raycast(X_WC, &after);
  const Eigen::Vector3d lo = fusion.volume().min_corner_W(), hi = fusion.volume().max_corner_W();
  // Surfaces, not their edges: where a ray grazes a block edge the crossing it finds depends
  // on where its march starts, which the move changes.
  const cv::Mat smooth = smooth_mask(truth, 3, 0.05);
  int kept = 0, kept_same = 0, left = 0, left_gone = 0;
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const float b = before.at<float>(v, u);
      if (b <= 0.0f || !smooth.at<uint8_t>(v, u)) continue;
      const Eigen::Vector3d p = point_W(camera, X_WC, u, v, b);
      // Kept: the ray's approach to the surface (where the raycast reads the field) stayed in.
      const double approach = 2.0 * options.truncation_max_m;
      if (inside(point_W(camera, X_WC, u, v, b - approach), lo, hi, kVoxel) &&
          inside(point_W(camera, X_WC, u, v, b + approach), lo, hi, kVoxel)) {
        ++kept;
        // Same surface; the crossing may move by under half a voxel where the ray grazes it
        // (the big box's top at 19 degrees): with the blocks in front gone the march starts elsewhere.
        kept_same += std::abs(after.at<float>(v, u) - b) < 0.5 * kVoxel;
      } else if (p.x() < lo.x() - kVoxel) {
        ++left;
        left_gone += after.at<float>(v, u) == 0.0f;
      }
    }
  ASSERT_GT(kept, 10000);
  ASSERT_GT(left, 10000);
  EXPECT_EQ(kept_same, kept);
  EXPECT_EQ(left_gone, left);
}

TEST(StereoFusion, GarbageFramesAndMissingPosesAreDroppedWithALogLine) {
  std::vector<std::string> lines;
  foothold::log::set_sink([&](foothold::log::Level, const std::string& line) { lines.push_back(line); });
  const ff::PinholeCamera camera;
  ff::StereoFusion fusion(camera, ff::FusionOptions{});
  const ff::SyntheticScene scene = ff::block_field_scene();
  const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.0, 0.0, 0.0);
  cv::Mat truth, disparity;
  scene.render_depth(camera, X_WC, &truth);
  std::mt19937 rng(1);
  ff::noisy_disparity(truth, camera, 0.0, &rng, &disparity);

  Eigen::Isometry3d nan_pose = X_WC;
  nan_pose.translation().x() = std::numeric_limits<double>::quiet_NaN();
  Eigen::Isometry3d sheared = X_WC;
  sheared.linear()(0, 1) += 0.2;
  const cv::Mat all_zero(camera.height, camera.width, CV_16UC1, cv::Scalar(0));
  const cv::Mat small(camera.height / 2, camera.width / 2, CV_16UC1, cv::Scalar(100));
  const cv::Mat wrong_type(camera.height, camera.width, CV_8UC1, cv::Scalar(100));
  struct Case {
    std::string name;
    cv::Mat image;
    std::optional<Eigen::Isometry3d> pose;
    std::string reason_part;
  };
  const std::vector<Case> cases = {
      {"wrong-size", small, X_WC, "512x272"},
      {"wrong-type", wrong_type, X_WC, "16-bit"},
      {"all-zero", all_zero, X_WC, "no valid depth"},
      {"nan-pose", disparity, nan_pose, "not finite"},
      {"sheared-pose", disparity, sheared, "not a rotation"},
      {"no-pose", disparity, std::nullopt, "no camera pose"},
  };
  for (const Case& c : cases) {
    lines.clear();
    const ff::FrameOutcome outcome = fusion.process_disparity(c.image, c.pose, c.name);
    EXPECT_FALSE(outcome.fused) << c.name;
    EXPECT_NE(outcome.dropped_reason.find(c.reason_part), std::string::npos) << outcome.dropped_reason;
    ASSERT_EQ(lines.size(), 1u) << c.name;
    EXPECT_NE(lines[0].find(c.name + ": dropped frame"), std::string::npos) << lines[0];
  }
  foothold::log::set_sink({});
  EXPECT_FALSE(fusion.has_fused());
  for (int slot = 0; slot < fusion.fusion().volume().block_count(); ++slot)
    ASSERT_FALSE(fusion.fusion().volume().block_observed(slot));
  // The stream goes on: a good frame afterwards is fused.
  EXPECT_TRUE(fusion.process_disparity(disparity, X_WC, "good").fused);
}

TEST(StereoFusion, PoseJumpResetsTheVolume) {
  const ff::PinholeCamera camera;
  ff::StereoFusion fusion(camera, ff::FusionOptions{}, 0.5);
  const ff::SyntheticScene scene = ff::block_field_scene();
  cv::Mat truth, disparity;
  std::mt19937 rng(2);
  const Eigen::Isometry3d X_a = ff::head_camera_pose(0.0, 0.0, 0.0);
  scene.render_depth(camera, X_a, &truth);
  ff::noisy_disparity(truth, camera, 0.0, &rng, &disparity);
  EXPECT_TRUE(fusion.process_disparity(disparity, X_a, "a").volume_reset);  // first frame places it
  const Eigen::Isometry3d X_b = ff::head_camera_pose(0.3, 0.0, 0.0);
  scene.render_depth(camera, X_b, &truth);
  ff::noisy_disparity(truth, camera, 0.0, &rng, &disparity);
  EXPECT_FALSE(fusion.process_disparity(disparity, X_b, "b").volume_reset);
  const Eigen::Isometry3d X_c = ff::head_camera_pose(0.3, 0.7, 0.0);
  scene.render_depth(camera, X_c, &truth);
  ff::noisy_disparity(truth, camera, 0.0, &rng, &disparity);
  std::vector<std::string> lines;
  foothold::log::set_sink([&](foothold::log::Level, const std::string& line) { lines.push_back(line); });
  const ff::FrameOutcome jumped = fusion.process_disparity(disparity, X_c, "c");
  foothold::log::set_sink({});
  EXPECT_TRUE(jumped.fused);
  EXPECT_TRUE(jumped.volume_reset);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("c: camera moved 0.7"), std::string::npos) << lines[0];
  EXPECT_NE(lines[0].find("volume reset"), std::string::npos) << lines[0];
}

TEST(StereoFusion, FusedNoisyWalkBeatsARawFrameAndKeepsEdgesSharp) {
  // 12 frames walking 5 cm per frame over the block field, disparity noise 0.2 px (the
  // simulator's range is 0.1-0.3 px), compared on the last view against the exact depth.
  const ff::PinholeCamera camera;
  const ff::FusionOptions options;
  ff::StereoFusion fusion(camera, options);
  const ff::SyntheticScene scene = ff::block_field_scene();
  std::mt19937 rng(11);
  cv::Mat truth, disparity;
  Eigen::Isometry3d X_WC;
  for (int k = 0; k < 12; ++k) {
    X_WC = ff::head_camera_pose(0.05 * k, 0.02 * k, 0.01 * k);
    scene.render_depth(camera, X_WC, &truth);
    ff::noisy_disparity(truth, camera, 0.2, &rng, &disparity);
    ASSERT_TRUE(fusion.process_disparity(disparity, X_WC, "frame " + std::to_string(k)).fused);
  }
  cv::Mat raw;
  ff::disparity_to_depth(disparity, camera, options.min_depth_m, options.max_depth_m, &raw);

  const Eigen::Vector3d lo = fusion.fusion().volume().min_corner_W(), hi = fusion.fusion().volume().max_corner_W();
  cv::Mat in_volume(truth.size(), CV_8UC1, cv::Scalar(0));
  for (int v = 0; v < camera.height; ++v)
    for (int u = 0; u < camera.width; ++u) {
      const float z = truth.at<float>(v, u);
      in_volume.at<uint8_t>(v, u) = z > 0.0f && z <= options.max_depth_m &&
                                 inside(point_W(camera, X_WC, u, v, z), lo, hi, options.truncation_max_m);
    }
  const cv::Mat surfaces = in_volume & (ff::depth_edge_band(truth, 2, 0.05) == 0);
  const ff::DepthErrors raw_errors = ff::depth_errors(raw, truth, surfaces, 0.05);
  const ff::DepthErrors fused_errors = ff::depth_errors(fusion.fused_depth_m(), truth, surfaces, 0.05);
  ASSERT_GT(raw_errors.pixels, 100000);
  EXPECT_GT(fused_errors.pixels, 0.97 * raw_errors.pixels);  // fusion covers what the camera sees
  EXPECT_LT(fused_errors.rms_m, 0.5 * raw_errors.rms_m);
  EXPECT_LT(fused_errors.rms_m, 0.015);

  // Block edges: on average the fused edge lies within one voxel of the true one.
  const ff::EdgeErrors edges = ff::edge_errors(fusion.fused_depth_m(), truth, in_volume, camera.fx, 3, 0.05);
  ASSERT_GT(edges.edge_pixels, 1000);
  EXPECT_LT(edges.mean_width_m, kVoxel);
  RecordProperty("raw_rms_m", std::to_string(raw_errors.rms_m));
  RecordProperty("fused_rms_m", std::to_string(fused_errors.rms_m));
  RecordProperty("edge_width_m", std::to_string(edges.mean_width_m));
}

TEST(TsdfFusion, TruncationFollowsTheStereoNoiseWithinItsBounds) {
  const ff::PinholeCamera camera;
  const ff::FusionOptions options;
  // 3 sigma of z^2 * 0.2 px / (556 px * 0.07 m), clamped to [4, 16] cm.
  const double c = 3.0 * 0.2 / (camera.fx * camera.baseline_m);
  EXPECT_NEAR(ff::truncation_at_m(options, camera, 0.5), 0.04, 1e-6);
  EXPECT_NEAR(ff::truncation_at_m(options, camera, 2.0), c * 4.0, 1e-6);
  EXPECT_NEAR(ff::truncation_at_m(options, camera, 3.0), c * 9.0, 1e-6);
  EXPECT_NEAR(ff::truncation_at_m(options, camera, 5.0), 0.16, 1e-6);
}

TEST(TsdfFusion, CoarseFirstRaycastIsAsAccurateAsTracingEveryStridePixel) {
  const ff::PinholeCamera camera;
  ff::FusionOptions options;
  ff::TsdfFusion fusion(camera, options);
  const ff::SyntheticScene scene = ff::block_field_scene();
  std::mt19937 rng(3);
  cv::Mat truth, disparity, depth;
  Eigen::Isometry3d X_WC;
  for (int k = 0; k < 4; ++k) {
    X_WC = ff::head_camera_pose(0.05 * k, 0.0, 0.05 * k);
    scene.render_depth(camera, X_WC, &truth);
    ff::noisy_disparity(truth, camera, 0.2, &rng, &disparity);
    ff::disparity_to_depth(disparity, camera, options.min_depth_m, options.max_depth_m, &depth);
    fusion.integrate(depth, X_WC);
  }
  cv::Mat coarse_first, every_ray;
  fusion.raycast(X_WC, &coarse_first, &depth);
  options.raycast_coarse_first = false;
  ff::TsdfFusion reference(camera, options);
  reference.integrate(depth, X_WC);  // places the volume where `fusion` has it
  reference.volume() = fusion.volume();
  reference.raycast(X_WC, &every_ray, &depth);

  // Against the truth the interpolated cells are as good as traced ones: on one surface a
  // 4-pixel cell spans under two voxels, and where its corners disagree it is traced.
  const cv::Mat surfaces = ff::depth_edge_band(truth, 2, 0.05) == 0;
  const ff::DepthErrors coarse_errors = ff::depth_errors(coarse_first, truth, surfaces, 0.05);
  const ff::DepthErrors every_errors = ff::depth_errors(every_ray, truth, surfaces, 0.05);
  ASSERT_GT(every_errors.pixels, 100000);
  EXPECT_GT(coarse_errors.pixels, 0.999 * every_errors.pixels);
  EXPECT_LT(coarse_errors.rms_m, 1.05 * every_errors.rms_m);
  EXPECT_LT(coarse_errors.outlier_fraction, every_errors.outlier_fraction + 1e-3);
  std::printf("coarse-first rms %.4f m (%d px), every ray %.4f m (%d px)\n", coarse_errors.rms_m, coarse_errors.pixels,
              every_errors.rms_m, every_errors.pixels);
}

namespace {

// Six frames of the block field with 0.2 px disparity noise, fused into *fusion.
void fuse_block_field_walk(ff::StereoFusion* fusion, std::mt19937* rng) {
  const ff::PinholeCamera& camera = fusion->fusion().camera();
  const ff::SyntheticScene scene = ff::block_field_scene();
  cv::Mat truth, disparity;
  for (int k = 0; k < 6; ++k) {
    const Eigen::Isometry3d X_WC = ff::head_camera_pose(0.05 * k, 0.02 * k, 0.01 * k);
    scene.render_depth(camera, X_WC, &truth);
    ff::noisy_disparity(truth, camera, 0.2, rng, &disparity);
    ASSERT_TRUE(fusion->process_disparity(disparity, X_WC, "walk " + std::to_string(k)).fused);
  }
}

uint64_t volume_checksum(const ff::TsdfVolume& volume) {
  uint64_t sum = 0;
  const std::size_t n = static_cast<std::size_t>(volume.block_count()) * ff::TsdfVolume::kBlockVoxels;
  for (std::size_t i = 0; i < n; ++i)
    sum = sum * 1099511628211ull + static_cast<uint16_t>(volume.data()[i].tsdf_q) * 65536ull + volume.data()[i].weight;
  return sum;
}

}  // namespace

TEST(StereoFusion, FrameWhosePoseIsNotThatOfItsImageIsNotIntegrated) {
  const ff::PinholeCamera camera;
  ff::FusionOptions options;
  options.align_reset_after = 3;
  ff::StereoFusion fusion(camera, options);
  std::mt19937 rng(7);
  fuse_block_field_walk(&fusion, &rng);
  const ff::SyntheticScene scene = ff::block_field_scene();
  cv::Mat truth, disparity, depth;

  // The image was taken 6 cm behind where its pose says (a pose newer than the image, as a
  // renderer that lags its pose stream produces): the alignment needs cm to bring it onto the
  // fused surface, so the frame is dropped with one log line and the volume is untouched.
  const Eigen::Isometry3d X_taken = ff::head_camera_pose(0.25, 0.1, 0.05);
  Eigen::Isometry3d X_claimed = X_taken;
  X_claimed.translation() += X_taken.linear() * Eigen::Vector3d(0.0, 0.0, 0.06);
  scene.render_depth(camera, X_taken, &truth);
  ff::noisy_disparity(truth, camera, 0.2, &rng, &disparity);
  ff::disparity_to_depth(disparity, camera, options.min_depth_m, options.max_depth_m, &depth);
  const ff::AlignResult stale = fusion.fusion().align(depth, X_claimed);
  ASSERT_TRUE(stale.judged);
  EXPECT_FALSE(stale.consistent);
  EXPECT_GT(stale.correction_m, 0.03);
  // The refined pose is nearer the true one than the claimed pose was.
  EXPECT_LT((stale.X_WC.translation() - X_taken.translation()).norm(), 0.04);

  std::vector<std::string> lines;
  foothold::log::set_sink([&](foothold::log::Level, const std::string& line) { lines.push_back(line); });
  const uint64_t before = volume_checksum(fusion.fusion().volume());
  const ff::FrameOutcome dropped = fusion.process_disparity(disparity, X_claimed, "stale");
  EXPECT_FALSE(dropped.fused);
  EXPECT_EQ(volume_checksum(fusion.fusion().volume()), before);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("stale: dropped frame: disagrees with the fused surface"), std::string::npos) << lines[0];

  // The same image with its true pose needs under a centimetre and is fused.
  const ff::AlignResult right = fusion.fusion().align(depth, X_taken);
  ASSERT_TRUE(right.judged);
  EXPECT_TRUE(right.consistent);
  EXPECT_LT(right.correction_m, 0.01);
  EXPECT_LT(right.free_space_fraction, 0.01);
  lines.clear();
  EXPECT_TRUE(fusion.process_disparity(disparity, X_taken, "right").fused);
  EXPECT_TRUE(lines.empty());

  // Frames that keep disagreeing mean the volume is what is wrong: after align_reset_after in
  // a row it restarts (and that frame is fused).
  for (int k = 0; k < 2; ++k) EXPECT_FALSE(fusion.process_disparity(disparity, X_claimed, "stale").fused);
  lines.clear();
  const ff::FrameOutcome third = fusion.process_disparity(disparity, X_claimed, "stale 3");
  foothold::log::set_sink({});
  EXPECT_TRUE(third.fused);
  EXPECT_TRUE(third.volume_reset);
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("3 frames in a row disagreed with the fused surface: volume reset"), std::string::npos)
      << lines[0];
}
