#include <gtest/gtest.h>

#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>

#include "foothold/common/eventlog.hpp"

namespace foothold {
namespace {

TEST(EventLog, WriteThenReadTypedEvents) {
  const std::string path = ::testing::TempDir() + "/foothold_eventlog.lcmlog";
  {
    LogWriter writer(path);
    for (int i = 0; i < 10; ++i) {
      bot_core::planar_lidar_t scan{};
      scan.utime = 1000 + i;
      scan.nranges = 3;
      scan.ranges = {1.0f, 2.0f, float(i)};
      scan.nintensities = 0;
      scan.rad0 = -2.356f;
      scan.radstep = 0.00436f;
      writer.write("SCAN", scan.utime, scan);
    }
    bot_core::pose_t pose{};
    pose.utime = 2000;
    pose.orientation[0] = 1;
    writer.write("POSE_BODY", pose.utime, pose);
  }
  LogReader reader(path);
  LogEvent event;
  int scans = 0;
  while (reader.next(&event)) {
    if (event.channel == "SCAN") {
      const auto scan = event.decode<bot_core::planar_lidar_t>();
      EXPECT_EQ(scan.ranges[2], float(scans));
      ++scans;
    } else {
      EXPECT_EQ(event.channel, "POSE_BODY");
      EXPECT_EQ(event.decode<bot_core::pose_t>().utime, 2000);
      // The wrong type for these bytes is reported, not mis-decoded.
      EXPECT_THROW(event.decode<bot_core::planar_lidar_t>(), InvalidInput);
    }
  }
  EXPECT_EQ(scans, 10);
}

TEST(EventLog, MissingFileNamesThePath) {
  try {
    LogReader reader("/nonexistent/run.lcmlog");
    FAIL();
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/run.lcmlog"), std::string::npos);
  }
}

}  // namespace
}  // namespace foothold
