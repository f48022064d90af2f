// The running stereo-filter executable over LCM (in its own network namespace): CAMERA in,
// CAMERA_FILTERED out with the speckles gone, and bad frames cost one log line each while
// the service keeps filtering.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bot_core/images_t.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/common/image_codec.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "process.hpp"

namespace foothold {
namespace {

bot_core::images_t camera_message(const cv::Mat& disparity, int64_t utime) {
  bot_core::images_t msg;
  msg.utime = utime;
  msg.image_types = {bot_core::images_t::LEFT, bot_core::images_t::DISPARITY_ZIPPED};
  msg.images = {encode_gray_image(cv::Mat(disparity.size(), CV_8UC1, cv::Scalar(80)), utime),
                encode_uint16_image(disparity, utime, true)};
  msg.n_images = 2;
  return msg;
}

// Frames of 240 x 120 keep every message a few UDP fragments: a 1024 x 544 frame (1 MB)
// overflows the small default receive buffer of a fresh network namespace.
struct SmallFrame {
  cv::Mat disparity, speckle;
};

SmallFrame small_frame() {
  SmallFrame f;
  f.disparity = cv::Mat(120, 240, CV_16UC1);
  for (int v = 0; v < 120; ++v) f.disparity.row(v).setTo(16 * 20 + v);  // ground, 1/16 px per row
  f.speckle = cv::Mat::zeros(120, 240, CV_8UC1);
  f.speckle(cv::Rect(50, 40, 30, 20)).setTo(255);
  f.disparity(cv::Rect(50, 40, 30, 20)).setTo(16 * 30);  // 600 px, 7 px in front of the ground
  return f;
}

TEST(StereoFilterService, FiltersFramesAndSurvivesBadInput) {
  const std::string base = ::testing::TempDir() + "/stereo_filter_service_" + std::to_string(getpid());
  {
    std::ofstream config(base + ".yaml");
    config << "camera: {width: 240, height: 120, fx_px: 130, fy_px: 130, cx_px: 119.5, cy_px: 59.5, baseline_m: 0.07}\n";
  }
  const std::string log_path = base + ".log";
  testing::LoggedService service({testing::foothold_bin("stereo-filter"), "--config", base + ".yaml"}, log_path);
  ASSERT_TRUE(service.running()) << "cannot start " << testing::foothold_bin("stereo-filter");

  LcmNode node;
  std::vector<bot_core::images_t> filtered;
  node.subscribe<bot_core::images_t>("CAMERA_FILTERED", [&](const bot_core::images_t& m, const Received&) {
    filtered.push_back(m);
  });
  auto pump = [&](double seconds) {
    Stopwatch watch;
    while (watch.elapsed_s() < seconds) node.spin_once(0.005);
  };
  const SmallFrame frame = small_frame();
  int64_t utime = 1'000'000;
  for (int tries = 0; tries < 100 && filtered.empty(); ++tries) {
    node.publish("CAMERA", camera_message(frame.disparity, utime += 66'000));
    pump(0.05);
  }
  ASSERT_FALSE(filtered.empty()) << service.log();
  const bot_core::image_t* disparity = find_image(filtered.back(), bot_core::images_t::DISPARITY_ZIPPED);
  ASSERT_NE(disparity, nullptr);
  const cv::Mat out = decode_uint16_image(*disparity, true);
  EXPECT_EQ(cv::countNonZero((out > 0) & (frame.speckle > 0)), 0) << "speckles survived";
  EXPECT_EQ(cv::countNonZero(out), 240 * 120 - 600);

  // Bad frames, one of each.
  bot_core::images_t truncated = camera_message(frame.disparity, utime += 66'000);
  truncated.images[1].data.resize(50);
  truncated.images[1].size = 50;
  node.publish("CAMERA", truncated);
  pump(0.1);
  node.publish("CAMERA", camera_message(frame.disparity(cv::Rect(0, 0, 200, 100)).clone(), utime += 66'000));
  pump(0.1);
  node.publish("CAMERA", camera_message(frame.disparity, utime - 500'000));  // utime going backwards
  pump(0.1);
  {
    const bot_core::images_t good = camera_message(frame.disparity, utime + 1);
    std::vector<uint8_t> bytes(static_cast<std::size_t>(good.getEncodedSize()));
    good.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    node.lcm().publish("CAMERA", bytes.data(), static_cast<unsigned>(bytes.size() - 100));
  }
  pump(0.1);

  const std::size_t before = filtered.size();
  for (int i = 0; i < 3; ++i) {
    node.publish("CAMERA", camera_message(frame.disparity, utime += 66'000));
    pump(0.3);
  }
  EXPECT_TRUE(service.running());
  EXPECT_EQ(filtered.size(), before + 3) << "the service stopped filtering after bad input\n" << service.log();
  const std::string log = service.log();
  EXPECT_NE(log.find("CAMERA: dropped message: zlib data of 50 bytes is corrupt or truncated"), std::string::npos)
      << log;
  EXPECT_NE(log.find("disparity is 200 x 100, the camera 240 x 120"), std::string::npos) << log;
  EXPECT_NE(log.find("goes back"), std::string::npos) << log;
  EXPECT_NE(log.find("truncated or malformed"), std::string::npos) << log;
}

}  // namespace
}  // namespace foothold
