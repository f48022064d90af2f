// The running lidar-filter executable over LCM (in its own network namespace): it filters
// lines into SCAN_FREE and LIDAR_SWEEP_CLOUD, and every kind of bad input costs one log line
// and that message only.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pointcloud_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>

#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "process.hpp"

namespace foothold {
namespace {

constexpr int kBeams = 1081;
constexpr int64_t kLine_us = 25'000;
constexpr double kSpindle_rad_s = 20.0;  // fast, so a half turn takes a few lines

int64_t line_end(int k) { return 1'000'000 + k * kLine_us; }

bot_core::planar_lidar_t scan(int64_t utime) {
  bot_core::planar_lidar_t msg{};
  msg.utime = utime;
  msg.nranges = kBeams;
  msg.ranges.assign(kBeams, 3.0f);
  msg.ranges[500] = 0.05f;  // too close: rejected into SCAN_FREE as 0
  msg.nintensities = 0;
  msg.rad0 = static_cast<float>(-0.75 * M_PI);
  msg.radstep = static_cast<float>(1.5 * M_PI / (kBeams - 1));
  return msg;
}

bot_core::rigid_transform_t spindle(int64_t utime) {
  bot_core::rigid_transform_t msg{};
  msg.utime = utime;
  const double a = std::remainder(kSpindle_rad_s * utime * 1e-6, 2 * M_PI);
  msg.quat[0] = std::cos(a / 2);
  msg.quat[3] = std::sin(a / 2);
  return msg;
}

bot_core::pose_t pose(int64_t utime) {
  bot_core::pose_t msg{};
  msg.utime = utime;
  msg.pos[2] = 0.85;
  msg.orientation[0] = 1.0;
  return msg;
}

TEST(LidarFilterService, FiltersLinesAndSurvivesBadInput) {
  const std::string log_path = ::testing::TempDir() + "/lidar_filter_service_" + std::to_string(getpid()) + ".log";
  testing::LoggedService service({testing::foothold_bin("lidar-filter")}, log_path);
  ASSERT_TRUE(service.running()) << "cannot start " << testing::foothold_bin("lidar-filter");

  LcmNode node;
  std::vector<bot_core::planar_lidar_t> free;
  std::vector<bot_core::pointcloud_t> sweeps;
  node.subscribe<bot_core::planar_lidar_t>("SCAN_FREE", [&](const bot_core::planar_lidar_t& m, const Received&) {
    free.push_back(m);
  });
  node.subscribe<bot_core::pointcloud_t>("LIDAR_SWEEP_CLOUD", [&](const bot_core::pointcloud_t& m, const Received&) {
    sweeps.push_back(m);
  });
  auto pump = [&](double seconds) {
    Stopwatch watch;
    while (watch.elapsed_s() < seconds) node.spin_once(0.005);
  };
  int k = 0;
  auto send_line = [&](bool with_pose) {
    ++k;
    const int64_t end = line_end(k);
    const int64_t start = end - 18'750;
    if (with_pose) node.publish("POSE_BODY", pose(start - 1000));
    node.publish("PRE_SPINDLE_TO_POST_SPINDLE", spindle(start));
    node.publish("SCAN", scan(end));
    node.publish("PRE_SPINDLE_TO_POST_SPINDLE", spindle(end));
    if (with_pose) node.publish("POSE_BODY", pose(end + 1000));
  };

  // Until the service has subscribed, lines are lost; keep sending until one comes back.
  for (int tries = 0; tries < 200 && free.empty(); ++tries) {
    send_line(true);
    pump(0.02);
  }
  ASSERT_FALSE(free.empty()) << service.log();
  for (int i = 0; i < 20; ++i) {
    send_line(true);
    pump(0.005);
  }
  pump(0.2);
  ASSERT_GE(free.size(), 20u);
  EXPECT_EQ(free.back().ranges[500], 0.0f);
  EXPECT_EQ(free.back().ranges[10], 3.0f);
  ASSERT_FALSE(sweeps.empty()) << "no LIDAR_SWEEP_CLOUD after " << k << " lines (" << kSpindle_rad_s << " rad/s)";
  EXPECT_EQ(sweeps[0].frame_id, "local");
  EXPECT_GT(sweeps[0].n_points, 1000);

  // Bad input, each followed by nothing else: the service must log it and carry on.
  bot_core::planar_lidar_t nan_line = scan(line_end(++k));
  nan_line.ranges[7] = std::numeric_limits<float>::quiet_NaN();
  node.publish("SCAN", nan_line);
  bot_core::planar_lidar_t negative = scan(line_end(++k));
  negative.ranges[9] = -2.0f;
  node.publish("SCAN", negative);
  node.publish("SCAN", scan(line_end(3)));  // utime going backwards
  {  // truncated bytes
    const bot_core::planar_lidar_t good = scan(line_end(++k));
    std::vector<uint8_t> bytes(static_cast<std::size_t>(good.getEncodedSize()));
    good.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
    node.lcm().publish("SCAN", bytes.data(), static_cast<unsigned>(bytes.size() / 2));
  }
  bot_core::rigid_transform_t bad_quat = spindle(line_end(k) + 10);
  bad_quat.quat[0] = 0.2;
  bad_quat.quat[3] = 0.2;
  node.publish("PRE_SPINDLE_TO_POST_SPINDLE", bad_quat);
  // A line whose body pose never comes: dropped once the spindle stream is 0.25 s past it.
  send_line(false);
  for (int i = 0; i < 12; ++i) node.publish("PRE_SPINDLE_TO_POST_SPINDLE", spindle(line_end(k) + (i + 1) * 25'000));
  k += 13;
  pump(0.3);
  const std::size_t before = free.size();
  for (int i = 0; i < 10; ++i) {
    send_line(true);
    pump(0.005);
  }
  pump(0.3);
  EXPECT_TRUE(service.running());
  EXPECT_GE(free.size(), before + 9) << "the service stopped filtering after bad input\n" << service.log();

  const std::string log = service.log();
  EXPECT_NE(log.find("SCAN: dropped message: ranges[7] is NaN"), std::string::npos) << log;
  EXPECT_NE(log.find("ranges[9] is negative"), std::string::npos) << log;
  EXPECT_NE(log.find("goes back"), std::string::npos) << log;
  EXPECT_NE(log.find("truncated"), std::string::npos) << log;
  EXPECT_NE(log.find("PRE_SPINDLE_TO_POST_SPINDLE: dropped message: quat"), std::string::npos) << log;
  EXPECT_NE(log.find("missing transforms: no body pose"), std::string::npos) << log;
}

}  // namespace
}  // namespace foothold
