// The LCM service: clouds and robot state in, TERRAIN_REGIONS out, requests answered with their
// id. Runs the executable in this test's private network namespace (NETNS).
#include <gtest/gtest.h>

#include <lcm/lcm-cpp.hpp>

#include <bot_core/robot_state_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/segmentation_request_t.hpp>

#include <foothold/common/pointcloud.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "synthetic_terrain.hpp"

namespace foothold::terrain_segmentation {
namespace {

class Service : public ::testing::Test {
 protected:
  void SetUp() override {
    const char* bin = std::getenv("FOOTHOLD_BIN");
    const std::string path = std::string(bin ? bin : FOOTHOLD_BINARY_DIR "/bin") + "/terrain-segmentation";
    pid_ = fork();
    if (pid_ == 0) {
      execl(path.c_str(), path.c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    ASSERT_GT(pid_, 0);
    ASSERT_TRUE(lcm_.good());
    lcm_.subscribe("TERRAIN_REGIONS", &Service::on_regions, this);
  }
  void TearDown() override {
    if (pid_ > 0) {
      kill(pid_, SIGTERM);
      int status = 0;
      waitpid(pid_, &status, 0);
      EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the service exits cleanly on SIGTERM";
    }
  }
  void on_regions(const lcm::ReceiveBuffer*, const std::string&, const foothold::planar_region_list_t* msg) {
    received_.push_back(*msg);
  }
  /// Handles messages until one with request_id arrives (or timeout_s passes).
  std::optional<foothold::planar_region_list_t> wait_for(int64_t request_id, double timeout_s) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    for (;;) {
      for (std::size_t i = 0; i < received_.size(); ++i) {
        if (received_[i].request_id == request_id) {
          const foothold::planar_region_list_t found = received_[i];
          received_.erase(received_.begin(), received_.begin() + static_cast<std::ptrdiff_t>(i) + 1);
          return found;
        }
      }
      if (std::chrono::steady_clock::now() > deadline) return std::nullopt;
      lcm_.handleTimeout(50);
    }
  }

  static bot_core::pointcloud_t course_cloud(int64_t utime) {
    PointCloud cloud;
    cloud.utime = utime;
    for (const Eigen::Vector3f& p : testing::sample_terrain(course(), 1.5f, 0.01f, 0.002f)) cloud.push_back(p);
    return to_lcm(cloud);
  }
  static std::vector<testing::Box> course() {
    return {{{0.5f, 0.0f, 0.15f}, 0.0f, 0.0f, {0.4f, 0.4f}},
            {{-0.5f, 0.4f, 0.20f}, 0.5f, 0.0f, {0.4f, 0.3f}},
            {{0.3f, -0.6f, 0.10f}, -0.4f, 0.0f, {0.6f, 0.3f}}};
  }
  static foothold::segmentation_request_t request(int64_t id, int64_t min_cloud_utime, double yaw_rad) {
    foothold::segmentation_request_t r;
    r.utime = 1;
    r.request_id = id;
    r.source = foothold::segmentation_request_t::SOURCE_LIDAR;
    r.purpose = foothold::segmentation_request_t::PURPOSE_ANSWER;
    r.min_cloud_utime = min_cloud_utime;
    r.stance_frame.translation.x = 0.1;
    r.stance_frame.translation.y = 0.0;
    r.stance_frame.translation.z = 0.0;
    r.stance_frame.rotation.w = std::cos(yaw_rad / 2);
    r.stance_frame.rotation.x = 0;
    r.stance_frame.rotation.y = 0;
    r.stance_frame.rotation.z = std::sin(yaw_rad / 2);
    return r;
  }

  /// Publishes the course cloud until the service's unsolicited answer shows it is up.
  void start_with_cloud(int64_t utime) {
    const bot_core::pointcloud_t cloud = course_cloud(utime);
    std::optional<foothold::planar_region_list_t> unsolicited;
    for (int attempt = 0; attempt < 40 && !unsolicited; ++attempt) {
      lcm_.publish("LIDAR_SWEEP_CLOUD", &cloud);
      unsolicited = wait_for(0, 0.5);
    }
    ASSERT_TRUE(unsolicited) << "no TERRAIN_REGIONS after LIDAR_SWEEP_CLOUD";
  }

  lcm::LCM lcm_;
  pid_t pid_ = -1;
  std::vector<foothold::planar_region_list_t> received_;
};

TEST_F(Service, SegmentsEveryCloudAndAnswersRequests) {
  // The executable needs a moment to start: publish until the first unsolicited answer.
  const bot_core::pointcloud_t cloud = course_cloud(1000);
  std::optional<foothold::planar_region_list_t> unsolicited;
  for (int attempt = 0; attempt < 40 && !unsolicited; ++attempt) {
    lcm_.publish("LIDAR_SWEEP_CLOUD", &cloud);
    unsolicited = wait_for(0, 0.5);
  }
  ASSERT_TRUE(unsolicited) << "no TERRAIN_REGIONS after LIDAR_SWEEP_CLOUD";
  EXPECT_EQ(unsolicited->cloud_utime, 1000);
  EXPECT_EQ(unsolicited->n_regions, 3) << "one region per box top";
  ASSERT_EQ(unsolicited->regions.size(), static_cast<std::size_t>(unsolicited->n_regions));
  for (const auto& region : unsolicited->regions) {
    EXPECT_GT(region.normal[2], 0.99);
    EXPECT_EQ(region.n_hull, static_cast<int32_t>(region.hull.size()));
    EXPECT_GE(region.n_convex_pieces, 1);
    EXPECT_GT(region.n_outline, 2);
  }

  // A request is answered with its id and its stance frame; rectangles follow the stance X.
  const double yaw_rad = 0.5;
  const foothold::segmentation_request_t asked = request(42, 0, yaw_rad);
  lcm_.publish("SEGMENTATION_REQUEST", &asked);
  const auto answer = wait_for(42, 10.0);
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->cloud_utime, 1000);
  EXPECT_NEAR(answer->stance_frame.rotation.z, std::sin(yaw_rad / 2), 1e-9);
  EXPECT_EQ(answer->n_regions, 3);
  for (const auto& region : answer->regions) {
    const Eigen::Quaterniond q(region.rectangle_frame.rotation.w, region.rectangle_frame.rotation.x,
                               region.rectangle_frame.rotation.y, region.rectangle_frame.rotation.z);
    const Eigen::Vector3d x = q.toRotationMatrix().col(0);
    const Eigen::Vector3d stance_x(std::cos(yaw_rad), std::sin(yaw_rad), 0);
    EXPECT_GT(x.dot(stance_x), std::cos(45.5 * testing::kPi / 180)) << "rectangle X is the edge closest to stance X";
  }

  // A request for a newer cloud waits for it.
  const foothold::segmentation_request_t later = request(43, 2000, 0.0);
  lcm_.publish("SEGMENTATION_REQUEST", &later);
  EXPECT_FALSE(wait_for(43, 0.5)) << "answered before a new enough cloud arrived";
  // Clouds are large datagrams that the namespace's small socket buffers may drop: resend.
  const bot_core::pointcloud_t newer = course_cloud(2000);
  std::optional<foothold::planar_region_list_t> late_answer;
  for (int attempt = 0; attempt < 20 && !late_answer; ++attempt) {
    lcm_.publish("LIDAR_SWEEP_CLOUD", &newer);
    late_answer = wait_for(43, 0.5);
  }
  ASSERT_TRUE(late_answer);
  EXPECT_EQ(late_answer->cloud_utime, 2000);

  // A malformed cloud is dropped; the service keeps answering.
  bot_core::pointcloud_t bad = course_cloud(3000);
  bad.points[5][1] = std::numeric_limits<float>::quiet_NaN();
  lcm_.publish("LIDAR_SWEEP_CLOUD", &bad);
  const foothold::segmentation_request_t again = request(44, 0, 0.0);
  lcm_.publish("SEGMENTATION_REQUEST", &again);
  const auto after_bad = wait_for(44, 10.0);
  ASSERT_TRUE(after_bad);
  EXPECT_EQ(after_bad->cloud_utime, 2000) << "the NaN cloud must not replace the last good one";
}

// A PREPARE request gets no answer; the answer request for its stance gets the regions
// segmented then (they carry the prepared stance: 2 cm from the asked one, within
// service.prepared_match_m), one for another stance a fresh segmentation for that stance.
TEST_F(Service, AnswersAPreparedStanceWithTheRegionsSegmentedForIt) {
  start_with_cloud(1000);
  foothold::segmentation_request_t prepare = request(60, 0, 0.3);
  prepare.purpose = foothold::segmentation_request_t::PURPOSE_PREPARE;
  lcm_.publish("SEGMENTATION_REQUEST", &prepare);
  EXPECT_FALSE(wait_for(60, 0.5)) << "a PREPARE request is not answered";

  foothold::segmentation_request_t asked = request(61, 0, 0.3);
  asked.stance_frame.translation.x += 0.02;
  lcm_.publish("SEGMENTATION_REQUEST", &asked);
  const auto answer = wait_for(61, 10.0);
  ASSERT_TRUE(answer);
  EXPECT_EQ(answer->cloud_utime, 1000);
  EXPECT_NEAR(answer->stance_frame.translation.x, prepare.stance_frame.translation.x, 1e-9)
      << "segmented again instead of answering with the prepared regions";
  EXPECT_EQ(answer->n_regions, 3);

  // The prepared regions answer one request only; the next is segmented for its own stance.
  const foothold::segmentation_request_t again = request(62, 0, 0.3);
  foothold::segmentation_request_t moved = again;
  moved.stance_frame.translation.x += 0.02;
  lcm_.publish("SEGMENTATION_REQUEST", &moved);
  const auto fresh = wait_for(62, 10.0);
  ASSERT_TRUE(fresh);
  EXPECT_NEAR(fresh->stance_frame.translation.x, moved.stance_frame.translation.x, 1e-9);

  // Prepared for one stance, asked for another 10 cm away: segmented for the one asked.
  lcm_.publish("SEGMENTATION_REQUEST", &prepare);
  foothold::segmentation_request_t far = request(63, 0, 0.3);
  far.stance_frame.translation.x += 0.10;
  lcm_.publish("SEGMENTATION_REQUEST", &far);
  const auto elsewhere = wait_for(63, 10.0);
  ASSERT_TRUE(elsewhere);
  EXPECT_NEAR(elsewhere->stance_frame.translation.x, far.stance_frame.translation.x, 1e-9);

  // A newer cloud after the PREPARE is segmented for it as well: the answer is for that cloud.
  lcm_.publish("SEGMENTATION_REQUEST", &prepare);
  const bot_core::pointcloud_t newer = course_cloud(2000);
  std::optional<foothold::planar_region_list_t> unsolicited;
  for (int attempt = 0; attempt < 20 && !unsolicited; ++attempt) {
    lcm_.publish("LIDAR_SWEEP_CLOUD", &newer);
    unsolicited = wait_for(0, 0.5);
  }
  ASSERT_TRUE(unsolicited);
  foothold::segmentation_request_t after_cloud = asked;
  after_cloud.request_id = 64;
  lcm_.publish("SEGMENTATION_REQUEST", &after_cloud);
  const auto newer_answer = wait_for(64, 10.0);
  ASSERT_TRUE(newer_answer);
  EXPECT_EQ(newer_answer->cloud_utime, 2000);
  EXPECT_NEAR(newer_answer->stance_frame.translation.x, prepare.stance_frame.translation.x, 1e-9);

  // Prepared regions of a cloud older than the request wants do not answer it: it waits.
  lcm_.publish("SEGMENTATION_REQUEST", &prepare);
  foothold::segmentation_request_t wants_newer = asked;
  wants_newer.request_id = 67;
  wants_newer.min_cloud_utime = 2500;
  lcm_.publish("SEGMENTATION_REQUEST", &wants_newer);
  EXPECT_FALSE(wait_for(67, 0.5)) << "answered with a cloud older than min_cloud_utime";
  const bot_core::pointcloud_t newest = course_cloud(3000);
  std::optional<foothold::planar_region_list_t> waited;
  for (int attempt = 0; attempt < 20 && !waited; ++attempt) {
    lcm_.publish("LIDAR_SWEEP_CLOUD", &newest);
    waited = wait_for(67, 0.5);
  }
  ASSERT_TRUE(waited);
  EXPECT_EQ(waited->cloud_utime, 3000);

  // A request with an unknown purpose is dropped with a log line; the service keeps going.
  foothold::segmentation_request_t odd = request(65, 0, 0.0);
  odd.purpose = 7;
  lcm_.publish("SEGMENTATION_REQUEST", &odd);
  EXPECT_FALSE(wait_for(65, 0.5));
  const foothold::segmentation_request_t last = request(66, 0, 0.0);
  lcm_.publish("SEGMENTATION_REQUEST", &last);
  EXPECT_TRUE(wait_for(66, 10.0));
}

}  // namespace
}  // namespace foothold::terrain_segmentation
