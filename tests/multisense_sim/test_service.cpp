// multisense-sim as an LCM service (run inside its own network namespace): publishes the
// driver's messages on schedule, follows POSE_BODY and obeys MULTISENSE_COMMAND.
#include <bot_core/images_t.hpp>
#include <bot_core/joint_state_t.hpp>
#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <multisense/command_t.hpp>

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "foothold/common/geometry.hpp"
#include "foothold/common/image_codec.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"

namespace {

pid_t start_simulator() {
  const std::string bin = std::string(FOOTHOLD_BINARY_DIR) + "/bin/multisense-sim";
  const std::string course = std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/flat.yaml";
  const pid_t pid = fork();
  if (pid == 0) {
    execl(bin.c_str(), bin.c_str(), "--terrain", course.c_str(), static_cast<char*>(nullptr));
    _exit(127);
  }
  return pid;
}

double median(std::vector<float> v) {
  v.erase(std::remove(v.begin(), v.end(), 0.0f), v.end());
  if (v.empty()) return 0;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

}  // namespace

TEST(MultisenseService, PublishesOnScheduleFollowsThePoseAndObeysCommands) {
  foothold::LcmNode node;
  std::vector<bot_core::planar_lidar_t> scans;
  std::set<int64_t> transform_utimes;
  int cameras = 0, depths = 0, regions = 0;
  double spindle_velocity = 0;
  node.subscribe<bot_core::planar_lidar_t>("SCAN", [&](const auto& m, const auto&) { scans.push_back(m); });
  node.subscribe<bot_core::rigid_transform_t>("PRE_SPINDLE_TO_POST_SPINDLE",
                                              [&](const auto& m, const auto&) { transform_utimes.insert(m.utime); });
  node.subscribe<bot_core::joint_state_t>("MULTISENSE_STATE", [&](const auto& m, const auto&) {
    ASSERT_EQ(m.num_joints, 1);
    spindle_velocity = m.joint_velocity[0];
  });
  node.subscribe<bot_core::images_t>("CAMERA", [&](const bot_core::images_t& m, const auto&) {
    ASSERT_EQ(m.n_images, 2);
    EXPECT_EQ(m.image_types[0], bot_core::images_t::LEFT);
    EXPECT_EQ(m.image_types[1], bot_core::images_t::DISPARITY_ZIPPED);
    EXPECT_EQ(m.images[0].pixelformat, bot_core::image_t::PIXEL_FORMAT_MJPEG);
    const cv::Mat left = foothold::decode_gray_image(m.images[0]);
    EXPECT_EQ(left.cols, 1024);
    EXPECT_EQ(left.rows, 544);
    const cv::Mat disparity = foothold::decode_uint16_image(m.images[1], true);
    EXPECT_EQ(disparity.cols, 1024);
    EXPECT_EQ(disparity.rows, 544);
    EXPECT_GT(cv::countNonZero(disparity), 50000);
    ++cameras;
  });
  node.subscribe<bot_core::images_t>("SIM_TRUTH_DEPTH", [&](const bot_core::images_t& m, const auto&) {
    EXPECT_EQ(m.image_types[0], bot_core::images_t::DEPTH_MM_ZIPPED);
    ++depths;
  });
  node.subscribe<foothold::planar_region_list_t>("SIM_TRUTH_REGIONS", [&](const auto& m, const auto&) {
    EXPECT_EQ(m.n_regions, 1);  // flat: the ground only
    ++regions;
  });

  const pid_t pid = start_simulator();
  ASSERT_GT(pid, 0);
  auto spin_for = [&](double seconds) {
    foothold::Stopwatch watch;
    while (watch.elapsed_s() < seconds) node.spin_once(0.01);
  };
  // Wait for the simulator to come up, then watch it for 2 s.
  for (int i = 0; i < 1500 && scans.empty(); ++i) node.spin_once(0.01);
  ASSERT_FALSE(scans.empty()) << "no SCAN within 15 s";
  const std::size_t startup_scans = scans.size();
  spin_for(2.0);
  const std::size_t first_scans = scans.size();
  const double first_velocity = spindle_velocity;
  const double standing_range = median(scans.empty() ? std::vector<float>{} : scans.back().ranges);

  // Lift the robot 2 m and double the spindle speed.
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.translation() = Eigen::Vector3d(0, 0, 2.85);
  multisense::command_t command{};
  command.utime = foothold::now_utime();
  command.rpm = 10;
  command.fps = 15;
  node.publish("MULTISENSE_COMMAND", command);
  for (int i = 0; i < 100; ++i) {
    node.publish("POSE_BODY", foothold::to_pose(X_WP, foothold::now_utime()));
    spin_for(0.01);
  }
  std::vector<float> lifted_ranges;
  for (std::size_t k = scans.size() - 20; k < scans.size(); ++k) {
    lifted_ranges.insert(lifted_ranges.end(), scans[k].ranges.begin(), scans[k].ranges.end());
  }
  std::vector<float> standing_ranges;
  for (std::size_t k = first_scans - 20; k < first_scans; ++k) {
    standing_ranges.insert(standing_ranges.end(), scans[k].ranges.begin(), scans[k].ranges.end());
  }

  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);

  // 40 lines a second on a fixed 25 ms schedule, every line with its two spindle transforms.
  // A loaded machine may deliver late or (UDP, next to 700 kB camera messages) lose some
  // messages, but never puts a line off schedule.
  ASSERT_GT(first_scans - startup_scans, 60u);
  int on_schedule = 0, with_transforms = 0;
  for (std::size_t k = 1; k < scans.size(); ++k) {
    const int64_t gap = scans[k].utime - scans[k - 1].utime;
    EXPECT_EQ(gap % 25'000, 0) << gap;
    EXPECT_GT(gap, 0);
    on_schedule += gap == 25'000;
    EXPECT_EQ(scans[k].nranges, 1081);
    with_transforms += transform_utimes.count(scans[k].utime) && transform_utimes.count(scans[k].utime - 18'750);
  }
  EXPECT_GT(on_schedule, 0.8 * scans.size());
  EXPECT_GT(with_transforms, 0.8 * scans.size());
  EXPECT_GT(cameras, 10);
  // Large UDP messages can be lost on a loaded machine, as on the robot: counts, not equality.
  EXPECT_GT(depths, 10);
  EXPECT_GE(regions, 2);
  EXPECT_NEAR(first_velocity, 5.0 / 60 * 2 * M_PI, 1e-5);
  EXPECT_NEAR(spindle_velocity, 10.0 / 60 * 2 * M_PI, 1e-5);
  EXPECT_GT(median(lifted_ranges), median(standing_ranges) * 1.5) << standing_range;
}
