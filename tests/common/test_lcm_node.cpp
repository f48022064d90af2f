// LcmNode over real UDP multicast (this test runs in its own network namespace).
#include <gtest/gtest.h>

#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>

#include <chrono>
#include <csignal>
#include <mutex>
#include <thread>
#include <vector>

#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

class CapturedLog {
 public:
  CapturedLog() {
    log::set_sink([this](log::Level level, const std::string& line) {
      std::lock_guard<std::mutex> lock(mutex_);
      if (level >= log::Level::kWarn) lines_.push_back(line);
    });
  }
  ~CapturedLog() { log::set_sink({}); }
  std::vector<std::string> lines() {
    std::lock_guard<std::mutex> lock(mutex_);
    return lines_;
  }

 private:
  std::mutex mutex_;
  std::vector<std::string> lines_;
};

bot_core::pose_t make_pose(int64_t utime, double x) {
  bot_core::pose_t pose{};
  pose.utime = utime;
  pose.pos[0] = x;
  pose.orientation[0] = 1.0;
  return pose;
}

// Spins `node` until `done` or the timeout.
template <class Done>
bool spin_until(LcmNode& node, Done done, double timeout_s = 3.0) {
  Stopwatch watch;
  while (!done() && watch.elapsed_s() < timeout_s) node.spin_once(0.01);
  return done();
}

TEST(LcmNode, PublishSubscribeRoundTripOverMulticast) {
  LcmNode publisher;
  LcmNode subscriber;
  std::vector<double> received;
  subscriber.subscribe<bot_core::pose_t>("POSE_BODY", [&](const bot_core::pose_t& pose, const Received& info) {
    EXPECT_EQ(info.channel, "POSE_BODY");
    EXPECT_GT(info.bytes, 0u);
    received.push_back(pose.pos[0]);
  });
  for (int i = 0; i < 5; ++i) ASSERT_TRUE(publisher.publish("POSE_BODY", make_pose(now_utime(), i)));
  ASSERT_TRUE(spin_until(subscriber, [&] { return received.size() == 5; }));
  EXPECT_EQ(received, (std::vector<double>{0, 1, 2, 3, 4}));
  EXPECT_EQ(subscriber.dropped(), 0u);
}

// A timer sees every message that arrived before it ran: a node whose timer renders from
// the latest pose must not work from a pose that is still queued behind older ones.
TEST(LcmNode, ATimerRunsAfterEveryQueuedMessage) {
  LcmNode publisher;
  LcmNode subscriber;
  double latest_x = -1.0;
  int received = 0;
  subscriber.subscribe<bot_core::pose_t>("POSE_BODY", [&](const bot_core::pose_t& pose, const Received&) {
    latest_x = pose.pos[0];
    ++received;
  });
  std::vector<double> seen_by_timer;
  std::vector<int> received_by_timer;
  subscriber.every(0.02, [&] {
    seen_by_timer.push_back(latest_x);
    received_by_timer.push_back(received);
  });
  constexpr int kPoses = 20;  // few enough for the socket buffer: a burst of 50 loses some on loopback
  for (int i = 0; i < kPoses; ++i) ASSERT_TRUE(publisher.publish("POSE_BODY", make_pose(now_utime(), i)));
  // The timer falls due while every pose waits in the socket: the spin that runs it must
  // hand it the newest pose, not the first.
  std::this_thread::sleep_for(std::chrono::milliseconds(60));
  ASSERT_TRUE(spin_until(subscriber, [&] { return !seen_by_timer.empty(); }));
  EXPECT_EQ(received_by_timer.front(), kPoses) << "the timer ran with poses still queued";
  EXPECT_EQ(seen_by_timer.front(), kPoses - 1.0);
}

TEST(LcmNode, TruncatedAndForeignMessagesAreDroppedWithOneLogLine) {
  CapturedLog captured;
  LcmNode publisher;
  LcmNode subscriber;
  std::vector<double> received;
  subscriber.subscribe<bot_core::pose_t>("POSE_BODY", [&](const bot_core::pose_t& pose, const Received&) {
    received.push_back(pose.pos[0]);
  });

  const bot_core::pose_t good = make_pose(now_utime(), 1.0);
  std::vector<uint8_t> bytes(static_cast<std::size_t>(good.getEncodedSize()));
  good.encode(bytes.data(), 0, static_cast<int>(bytes.size()));
  publisher.publish_raw("POSE_BODY", bytes.data(), bytes.size() / 2);  // truncated
  bot_core::planar_lidar_t scan{};
  scan.utime = 1;
  publisher.publish("POSE_BODY", scan);  // a foreign type on the channel
  publisher.publish_raw("POSE_BODY", bytes.data(), 3);  // not even a fingerprint
  publisher.publish("POSE_BODY", make_pose(now_utime(), 2.0));  // good data after the bad

  ASSERT_TRUE(spin_until(subscriber, [&] { return received.size() == 1 && subscriber.dropped() == 3; }));
  EXPECT_EQ(received, std::vector<double>{2.0});
  const auto lines = captured.lines();
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_NE(lines[0].find("POSE_BODY: dropped message: truncated or malformed"), std::string::npos) << lines[0];
  EXPECT_NE(lines[1].find("POSE_BODY: dropped message: foreign message"), std::string::npos) << lines[1];
  EXPECT_NE(lines[2].find("POSE_BODY: dropped message: truncated or malformed"), std::string::npos) << lines[2];
}

TEST(LcmNode, HandlerValidationFailureDropsTheMessageAndKeepsRunning) {
  CapturedLog captured;
  LcmNode publisher;
  LcmNode subscriber;
  int accepted = 0;
  subscriber.subscribe<bot_core::planar_lidar_t>("SCAN", [&](const bot_core::planar_lidar_t& scan, const Received&) {
    require_finite(scan.ranges.data(), scan.ranges.size(), "ranges");
    ++accepted;
  });
  bot_core::planar_lidar_t scan{};
  scan.utime = 10;
  scan.nranges = 3;
  scan.ranges = {1.0f, std::nanf(""), 3.0f};
  scan.nintensities = 0;
  publisher.publish("SCAN", scan);
  scan.ranges[1] = 2.0f;
  publisher.publish("SCAN", scan);
  ASSERT_TRUE(spin_until(subscriber, [&] { return accepted == 1 && subscriber.dropped() == 1; }));
  const auto lines = captured.lines();
  ASSERT_EQ(lines.size(), 1u);
  EXPECT_NE(lines[0].find("SCAN: dropped message: ranges[1] is NaN"), std::string::npos) << lines[0];
}

TEST(LcmNode, OversizeMessagesAreDroppedBeforeDecoding) {
  CapturedLog captured;
  LcmNode publisher;
  LcmNode subscriber;
  int accepted = 0;
  SubscribeOptions options;
  options.max_bytes = 1000;
  subscriber.subscribe<bot_core::planar_lidar_t>(
      "SCAN", [&](const bot_core::planar_lidar_t&, const Received&) { ++accepted; }, options);
  bot_core::planar_lidar_t scan{};
  scan.utime = 10;
  scan.nranges = 1081;
  scan.ranges.assign(1081, 1.0f);
  scan.nintensities = 0;
  publisher.publish("SCAN", scan);
  scan.nranges = 10;
  scan.ranges.resize(10);
  publisher.publish("SCAN", scan);
  ASSERT_TRUE(spin_until(subscriber, [&] { return accepted == 1 && subscriber.dropped() == 1; }));
  EXPECT_NE(captured.lines().at(0).find("oversize"), std::string::npos);
}

TEST(LcmNode, TimersFireOnTheirPeriodWithoutBursts) {
  LcmNode node;
  int ticks = 0, once = 0;
  node.every(0.02, [&] { ++ticks; });
  node.after(0.05, [&] { ++once; });
  node.after(0.3, [&] { node.stop(); });
  Stopwatch watch;
  EXPECT_EQ(node.run(), 0);
  const double elapsed_s = watch.elapsed_s();
  EXPECT_GE(elapsed_s, 0.29);
  EXPECT_GE(ticks, 1);
  // Missed periods are skipped, never replayed: at most one tick per elapsed period.
  EXPECT_LE(ticks, static_cast<int>(elapsed_s / 0.02) + 1);
  EXPECT_EQ(once, 1);
}

TEST(LcmNodeDeathTest, SigtermMakesRunReturnCleanly) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_EXIT(
      {
        LcmNode node;
        node.after(0.1, [] { std::raise(SIGTERM); });
        const int status = node.run();
        std::exit(status == 0 && LcmNode::signalled() ? 0 : 1);
      },
      ::testing::ExitedWithCode(0), "");
}

}  // namespace
}  // namespace foothold
