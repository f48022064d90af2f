// The LCM service end to end inside a private network namespace: POSE_BODY + CAMERA_FILTERED
// in, CAMERA_FUSED + STEREO_FUSED_CLOUD out.
#include <gtest/gtest.h>

#include <bot_core/images_t.hpp>
#include <bot_core/pointcloud_t.hpp>
#include <bot_core/pose_t.hpp>
#include <foothold/segmentation_request_t.hpp>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <optional>
#include <random>
#include <string>
#include <vector>

#include <foothold/common/geometry.hpp>
#include <foothold/common/image_codec.hpp>
#include <foothold/common/lcm_node.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/time.hpp>

#include "foothold/fusion/fusion_service.hpp"
#include "foothold/fusion/synthetic_scene.hpp"

namespace ff = foothold::fusion;

namespace {

// Frames of the synthetic block field seen by a pelvis walking forward at 0.5 m/s, 15 Hz.
struct FrameSender {
  FrameSender(const ff::FusionConfig& c, foothold::LcmNode* n) : config(c), node(n) {}
  int64_t utime(int k) const { return t0 + k * 66'667; }
  /// POSE_BODY 10 ms either side of frame k.
  void poses(int k) {
    for (const int64_t pose_utime : {utime(k) - 10'000, utime(k) + 10'000}) {
      node->publish("POSE_BODY", foothold::to_pose(X_WP(pose_utime), pose_utime));
    }
  }
  /// CAMERA_FILTERED of frame k (its truth depth left in `truth`).
  void image(int k) {
    const Eigen::Isometry3d X_WC = X_WP(utime(k)) * config.X_PH * config.X_HC;
    scene.render_depth(config.camera, X_WC, &truth);
    ff::noisy_disparity(truth, config.camera, 0.1, &rng, &disparity);
    bot_core::images_t images;
    images.utime = utime(k);
    images.n_images = 1;
    images.image_types = {bot_core::images_t::DISPARITY_ZIPPED};
    images.images = {foothold::encode_uint16_image(disparity, utime(k), true)};
    node->publish("CAMERA_FILTERED", images);
  }
  Eigen::Isometry3d X_WP(int64_t at) const {
    return foothold::make_isometry(0.5 * static_cast<double>(at - t0) * 1e-6, 0.0, 0.95, 0.0, 0.0, 0.0);
  }

  const ff::FusionConfig& config;
  foothold::LcmNode* node;
  const ff::SyntheticScene scene = ff::block_field_scene();
  std::mt19937 rng{3};
  cv::Mat truth, disparity;
  const int64_t t0 = 1'000'000'000;
};

std::string lcm_url_with_large_buffers() {
  // Images and clouds are hundreds of kilobytes: a receive buffer larger than the kernel's
  // default 208 KiB keeps the loopback from dropping their fragments while a node is busy.
  const char* default_url = std::getenv("LCM_DEFAULT_URL");
  return default_url ? std::string(default_url) + "&recv_buf_size=4194304" : std::string();
}

}  // namespace

TEST(FusionService, FusesCameraFramesAtThePoseOfTheirTimeAndPublishes) {
  std::vector<std::string> warnings;
  foothold::log::set_sink([&](foothold::log::Level level, const std::string& line) {
    if (level >= foothold::log::Level::kWarn) warnings.push_back(line);
  });
  const ff::FusionConfig config = ff::load_fusion_config(std::nullopt);
  const std::string url = lcm_url_with_large_buffers();
  ASSERT_FALSE(url.empty()) << "run inside scripts/netns-run";
  ff::FusionService service(config, url);
  foothold::LcmNode test_node(url);
  std::optional<bot_core::images_t> fused;
  std::optional<bot_core::pointcloud_t> cloud;
  int fused_count = 0;
  test_node.subscribe<bot_core::images_t>("CAMERA_FUSED", [&](const bot_core::images_t& msg, const foothold::Received&) {
    fused = msg;
    ++fused_count;
  });
  test_node.subscribe<bot_core::pointcloud_t>(
      "STEREO_FUSED_CLOUD", [&](const bot_core::pointcloud_t& msg, const foothold::Received&) { cloud = msg; });
  const auto pump = [&](double seconds, const std::function<bool()>& done) {
    const foothold::Stopwatch clock;
    while (clock.elapsed_s() < seconds && !done()) {
      service.node().spin_once(0.005);
      test_node.spin_once(0.005);
    }
  };

  FrameSender frames(config, &test_node);
  const int64_t t0 = frames.t0;
  cv::Mat& truth = frames.truth;
  cv::Mat& disparity = frames.disparity;
  for (int k = 0; k < 3; ++k) {
    frames.poses(k);
    pump(0.5, [] { return false; });  // let the poses arrive first
    frames.image(k);
    pump(5.0, [&] { return fused_count == k + 1; });
    ASSERT_EQ(fused_count, k + 1) << "no CAMERA_FUSED for frame " << k << (warnings.empty() ? "" : ": " + warnings.back());
  }
  ASSERT_TRUE(fused && cloud);
  EXPECT_EQ(fused->utime, t0 + 2 * 66'667);
  const foothold::PointCloud points = foothold::from_lcm(*cloud);
  EXPECT_EQ(points.frame_id, "local");
  EXPECT_GT(points.size(), 10000u);

  // The published depth is the raycast from the camera pose at the image time: compare with
  // the truth rendered from that pose.
  const bot_core::image_t* depth_image = foothold::find_image(*fused, bot_core::images_t::DEPTH_MM_ZIPPED);
  ASSERT_NE(depth_image, nullptr);
  const cv::Mat depth_mm = foothold::decode_uint16_image(*depth_image, true);
  ASSERT_EQ(depth_mm.cols, config.camera.width);
  int compared = 0, close = 0;
  for (int v = 0; v < depth_mm.rows; v += 4)
    for (int u = 0; u < depth_mm.cols; u += 4) {
      const uint16_t mm = depth_mm.at<uint16_t>(v, u);
      if (mm == 0) continue;
      ++compared;
      close += std::abs(mm * 1e-3 - truth.at<float>(v, u)) < 0.05;
    }
  EXPECT_GT(compared, 5000);
  EXPECT_GT(close, 0.95 * compared);

  // A LIDAR sweep goes into the OctoMap on its own thread; frames keep being fused.
  foothold::PointCloud ground;
  ground.utime = t0 + 2 * 66'667;
  for (int i = 0; i < 200; ++i)
    for (int j = 0; j < 100; ++j) ground.push_back(Eigen::Vector3f(0.5f + 0.02f * i, -1.0f + 0.02f * j, 0.0f));
  test_node.publish("LIDAR_SWEEP_CLOUD", foothold::to_lcm(ground, 0));
  pump(5.0, [&] { return service.sweeps_inserted() == 1; });
  EXPECT_EQ(service.sweeps_inserted(), 1u) << (warnings.empty() ? "" : warnings.back());

  // A frame long after the last pose has no pose: dropped with a warning, nothing published.
  warnings.clear();
  bot_core::images_t late;
  late.utime = t0 + 10'000'000;
  late.n_images = 1;
  late.image_types = {bot_core::images_t::DISPARITY_ZIPPED};
  late.images = {foothold::encode_uint16_image(disparity, late.utime, true)};
  test_node.publish("CAMERA_FILTERED", late);
  pump(1.0, [&] { return !warnings.empty(); });
  foothold::log::set_sink({});
  ASSERT_FALSE(warnings.empty());
  EXPECT_NE(warnings[0].find("no camera pose"), std::string::npos) << warnings[0];
  EXPECT_EQ(fused_count, 3);
}

// On request (the walking stack's setting): an answer request renders a cloud, unless the
// last one is as new as it wants; a PREPARE renders once a frame that new is fused.
TEST(FusionService, RendersForAPreparedRequestOnceAFrameIsNewEnough) {
  ff::FusionConfig config = ff::load_fusion_config(std::nullopt);
  config.publish_every_frame = false;
  const std::string url = lcm_url_with_large_buffers();
  ASSERT_FALSE(url.empty()) << "run inside scripts/netns-run";
  ff::FusionService service(config, url);
  foothold::LcmNode test_node(url);
  std::vector<int64_t> clouds;
  test_node.subscribe<bot_core::pointcloud_t>("STEREO_FUSED_CLOUD", [&](const bot_core::pointcloud_t& msg,
                                                                         const foothold::Received&) {
    clouds.push_back(msg.utime);
  });
  const auto pump = [&](double seconds, const std::function<bool()>& done) {
    const foothold::Stopwatch clock;
    while (clock.elapsed_s() < seconds && !done()) {
      service.node().spin_once(0.005);
      test_node.spin_once(0.005);
    }
  };
  const auto request = [&](int8_t purpose, int64_t min_cloud_utime) {
    foothold::segmentation_request_t r{};
    r.utime = foothold::now_utime();
    r.request_id = 1;
    r.source = foothold::segmentation_request_t::SOURCE_STEREO;
    r.purpose = purpose;
    r.min_cloud_utime = min_cloud_utime;
    r.stance_frame.rotation.w = 1;
    test_node.publish("SEGMENTATION_REQUEST", r);
    pump(0.3, [] { return false; });
  };
  FrameSender frames(config, &test_node);
  const auto fuse = [&](int k) {
    frames.poses(k);
    pump(0.3, [] { return false; });
    frames.image(k);
    pump(5.0, [&] { return service.frames_fused() == static_cast<std::size_t>(k + 1); });
    ASSERT_EQ(service.frames_fused(), static_cast<std::size_t>(k + 1)) << "frame " << k << " not fused";
    pump(0.3, [] { return false; });  // and whatever it published arrives
  };

  fuse(0);
  EXPECT_TRUE(clouds.empty()) << "on request: no cloud per frame";
  // Prepared for a request that wants frame 2's data: nothing until frame 2 is fused.
  request(foothold::segmentation_request_t::PURPOSE_PREPARE, frames.utime(2));
  fuse(1);
  EXPECT_TRUE(clouds.empty()) << "rendered before a frame was as new as the PREPARE wanted";
  fuse(2);
  pump(2.0, [&] { return !clouds.empty(); });
  ASSERT_EQ(clouds.size(), 1u);
  EXPECT_EQ(clouds[0], frames.utime(2));
  // The answer request wanting that frame's data is served by that cloud: no second render.
  request(foothold::segmentation_request_t::PURPOSE_ANSWER, frames.utime(2) - 100'000);
  EXPECT_EQ(clouds.size(), 1u);
  // One wanting newer data gets a new render from the newest frame.
  fuse(3);
  request(foothold::segmentation_request_t::PURPOSE_ANSWER, frames.utime(3));
  pump(2.0, [&] { return clouds.size() == 2; });
  ASSERT_EQ(clouds.size(), 2u);
  EXPECT_EQ(clouds[1], frames.utime(3));
}

