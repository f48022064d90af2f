// The LCM service end to end inside a private network namespace: POSE_BODY + CAMERA_FILTERED
// in, CAMERA_FUSED + STEREO_FUSED_CLOUD out.
#include <gtest/gtest.h>

#include <bot_core/images_t.hpp>
#include <bot_core/pointcloud_t.hpp>
#include <bot_core/pose_t.hpp>

#include <cmath>
#include <cstdlib>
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

TEST(FusionService, FusesCameraFramesAtThePoseOfTheirTimeAndPublishes) {
  std::vector<std::string> warnings;
  foothold::log::set_sink([&](foothold::log::Level level, const std::string& line) {
    if (level >= foothold::log::Level::kWarn) warnings.push_back(line);
  });
  const ff::FusionConfig config = ff::load_fusion_config(std::nullopt);
  // Images and clouds are hundreds of kilobytes: a receive buffer larger than the kernel's
  // default 208 KiB keeps the loopback from dropping their fragments while a node is busy.
  const char* default_url = std::getenv("LCM_DEFAULT_URL");
  ASSERT_NE(default_url, nullptr) << "run inside scripts/netns-run";
  const std::string url = std::string(default_url) + "&recv_buf_size=4194304";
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

  const ff::SyntheticScene scene = ff::block_field_scene();
  std::mt19937 rng(3);
  cv::Mat truth, disparity;
  const int64_t t0 = 1'000'000'000;
  for (int k = 0; k < 3; ++k) {
    const int64_t utime = t0 + k * 66'667;
    // The pelvis walks forward; poses bracket the image time 10 ms either side.
    for (const int64_t pose_utime : {utime - 10'000, utime + 10'000}) {
      const double x = 0.5 * static_cast<double>(pose_utime - t0) * 1e-6;
      const Eigen::Isometry3d X_WP = foothold::make_isometry(x, 0.0, 0.95, 0.0, 0.0, 0.0);
      test_node.publish("POSE_BODY", foothold::to_pose(X_WP, pose_utime));
    }
    const double x = 0.5 * static_cast<double>(utime - t0) * 1e-6;
    const Eigen::Isometry3d X_WC = foothold::make_isometry(x, 0.0, 0.95, 0.0, 0.0, 0.0) * config.X_PH * config.X_HC;
    scene.render_depth(config.camera, X_WC, &truth);
    ff::noisy_disparity(truth, config.camera, 0.1, &rng, &disparity);
    bot_core::images_t images;
    images.utime = utime;
    images.n_images = 1;
    images.image_types = {bot_core::images_t::DISPARITY_ZIPPED};
    images.images = {foothold::encode_uint16_image(disparity, utime, true)};
    pump(0.5, [] { return false; });  // let the poses arrive first
    test_node.publish("CAMERA_FILTERED", images);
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
