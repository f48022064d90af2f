// Whole CAMERA frames: the libdeflate codec against common's zlib one, and every kind of bad
// frame refused with a reason.
#include <gtest/gtest.h>

#include <fstream>

#include "foothold/common/image_codec.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/stereo_filter/frame_filter.hpp"
#include "synthetic_frame.hpp"

namespace foothold::stereo_filter {
namespace {

bot_core::images_t camera_message(const cv::Mat& disparity, int64_t utime, bool with_left = true) {
  bot_core::images_t msg;
  msg.utime = utime;
  if (with_left) {
    msg.image_types.push_back(bot_core::images_t::LEFT);
    msg.images.push_back(encode_gray_image(cv::Mat(disparity.size(), CV_8UC1, cv::Scalar(90)), utime));
  }
  msg.image_types.push_back(bot_core::images_t::DISPARITY_ZIPPED);
  msg.images.push_back(encode_uint16_image(disparity, utime, true));  // common's zlib encoder
  msg.n_images = static_cast<int32_t>(msg.images.size());
  return msg;
}

void expect_invalid(FrameFilter& filter, const bot_core::images_t& msg, const std::string& needle) {
  bot_core::images_t out;
  try {
    filter.filter(msg, &out);
    ADD_FAILURE() << "accepted a frame that should fail with '" << needle << "'";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(DisparityDecoding, RefusesBrokenImages) {
  const cv::Mat disparity = testing::make_frame(4).disparity;
  cv::Mat out;
  bot_core::image_t image = encode_uint16_image(disparity, 1, true);
  auto expect_throw = [&](bot_core::image_t broken, const std::string& needle) {
    try {
      decode_uint16_image(broken, /*zipped=*/true, &out);
      ADD_FAILURE() << "decoded an image that should fail with '" << needle << "'";
    } catch (const InvalidInput& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  bot_core::image_t truncated = image;
  truncated.data.resize(truncated.data.size() / 2);
  truncated.size = static_cast<int32_t>(truncated.data.size());
  expect_throw(truncated, "corrupt or truncated");
  bot_core::image_t corrupt = image;
  for (std::size_t i = 100; i < 200; ++i) corrupt.data[i] ^= 0x5a;
  expect_throw(corrupt, "corrupt");
  bot_core::image_t narrower = image;  // claims fewer pixels than the stream holds
  narrower.width = 1000;
  narrower.row_stride = 2000;
  expect_throw(narrower, "inflates to more than");
  bot_core::image_t taller = image;
  taller.height = 600;
  expect_throw(taller, "inflates to");
  bot_core::image_t bad_size = image;
  bad_size.size += 10;
  expect_throw(bad_size, "data");
  bot_core::image_t huge = image;
  huge.width = 100000;
  expect_throw(huge, "outside 1..8192");
  bot_core::image_t bad_stride = image;
  bad_stride.row_stride = 100;
  expect_throw(bad_stride, "row_stride");
}

TEST(FrameFilter, FiltersFramesAndPassesLeftThrough) {
  const testing::SyntheticFrame frame = testing::make_frame(5);
  StereoFilterOptions options;
  options.camera = CameraModel{};
  FrameFilter filter(options);
  bot_core::images_t out;
  const FrameStats stats = filter.filter(camera_message(frame.disparity, 100), &out);
  EXPECT_GT(stats.cleared_px, 20000u);
  ASSERT_EQ(out.n_images, 2);
  EXPECT_EQ(out.image_types[0], bot_core::images_t::LEFT);
  EXPECT_EQ(out.image_types[1], bot_core::images_t::DISPARITY_ZIPPED);
  EXPECT_EQ(out.utime, 100);
  const cv::Mat filtered = decode_uint16_image(out.images[1], true);
  EXPECT_EQ(cv::countNonZero((filtered > 0) & (frame.speckle > 0)), 0) << "speckle pixels survived";
  EXPECT_EQ(static_cast<std::size_t>(cv::countNonZero(frame.disparity) - cv::countNonZero(filtered)), stats.cleared_px);
}

TEST(FrameFilter, RefusesBadFrames) {
  const cv::Mat disparity = testing::make_frame(6).disparity;
  StereoFilterOptions options;
  options.camera = CameraModel{};
  FrameFilter filter(options);
  bot_core::images_t out;
  filter.filter(camera_message(disparity, 1000), &out);

  expect_invalid(filter, camera_message(disparity, 900), "goes back");
  expect_invalid(filter, camera_message(disparity(cv::Rect(0, 0, 640, 480)).clone(), 2000), "the camera 1024 x 544");
  bot_core::images_t no_disparity = camera_message(disparity, 2000);
  no_disparity.image_types.pop_back();
  no_disparity.images.pop_back();
  no_disparity.n_images = 1;
  expect_invalid(filter, no_disparity, "no DISPARITY_ZIPPED");
  bot_core::images_t wrong_left = camera_message(disparity, 2000);
  wrong_left.images[0] = encode_gray_image(cv::Mat(480, 640, CV_8UC1, cv::Scalar(1)), 2000);
  expect_invalid(filter, wrong_left, "LEFT is 640 x 480");
  bot_core::images_t truncated = camera_message(disparity, 2000);
  truncated.images[1].data.resize(1000);
  truncated.images[1].size = 1000;
  expect_invalid(filter, truncated, "truncated");
  bot_core::images_t miscounted = camera_message(disparity, 2000);
  miscounted.n_images = 3;
  expect_invalid(filter, miscounted, "image_types");
  // Rejected frames leave the filter as it was.
  EXPECT_NO_THROW(filter.filter(camera_message(disparity, 2000, false), &out));
  EXPECT_EQ(out.n_images, 1);
}

TEST(StereoFilterConfig, ShippedConfigLoadsAndMatchesTheSimulatorsCamera) {
  const StereoFilterOptions options = load_options(Config::load(config_path("stereo_filter.yaml")));
  EXPECT_EQ(options.speckle.min_component_px, 4000);
  ASSERT_TRUE(options.camera.has_value());
  EXPECT_EQ(options.camera->width, 1024);
  EXPECT_THROW(load_options(Config::parse("speckle:\n  step_px: 0\n", "bad.yaml")), ConfigError);
  EXPECT_THROW(load_camera(Config::parse("fx_px: -5\n", "camera.yaml"), ""), ConfigError);
  const std::string sim_config = config_path("multisense_sim.yaml");
  if (!std::ifstream(sim_config).good()) GTEST_SKIP() << sim_config << " does not exist yet";
  const CameraModel sim = load_camera(Config::load(sim_config), "camera");
  EXPECT_EQ(sim.width, options.camera->width);
  EXPECT_EQ(sim.height, options.camera->height);
  EXPECT_DOUBLE_EQ(sim.fx_px, options.camera->fx_px);
  EXPECT_DOUBLE_EQ(sim.fy_px, options.camera->fy_px);
  EXPECT_DOUBLE_EQ(sim.cx_px, options.camera->cx_px);
  EXPECT_DOUBLE_EQ(sim.cy_px, options.camera->cy_px);
  EXPECT_DOUBLE_EQ(sim.baseline_m, options.camera->baseline_m);
}

TEST(DisparityToCloud, BackProjectsThroughThePinhole) {
  CameraModel camera;
  cv::Mat d = cv::Mat::zeros(camera.height, camera.width, CV_16UC1);
  d.at<uint16_t>(271, 611) = static_cast<uint16_t>(16 * 556.0 * 0.07 / 2.0);  // 2 m, 100 px right of centre
  const PointCloud cloud = disparity_to_cloud(d, camera);
  ASSERT_EQ(cloud.size(), 1u);
  EXPECT_NEAR(cloud.points[0].z(), 2.0, 0.01);
  EXPECT_NEAR(cloud.points[0].x(), 99.5 * 2.0 / 556.0, 0.01);
}

}  // namespace
}  // namespace foothold::stereo_filter
