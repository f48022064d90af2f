// The real LCM tools interoperate with foothold's types and wrapper: lcm-logger records
// what LcmNode publishes, lcm-logplayer replays it into an LcmNode subscriber.
// Runs in its own network namespace.
#include <gtest/gtest.h>

#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <foothold/planar_region_list_t.hpp>

#include <cstdio>
#include <string>
#include <vector>

#include "foothold/common/eventlog.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"

extern char** environ;

namespace foothold {
namespace {

pid_t spawn(std::vector<std::string> argv) {
  std::vector<char*> raw;
  for (auto& a : argv) raw.push_back(a.data());
  raw.push_back(nullptr);
  pid_t pid = -1;
  if (posix_spawnp(&pid, raw[0], nullptr, nullptr, raw.data(), environ) != 0) return -1;
  return pid;
}

int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

foothold::planar_region_list_t make_regions(int64_t request_id) {
  foothold::planar_region_list_t list{};
  list.utime = now_utime();
  list.cloud_utime = list.utime - 1000;
  list.request_id = request_id;
  list.stance_frame.rotation.w = 1.0;
  list.n_regions = 1;
  foothold::planar_region_t region{};
  region.id = 3;
  region.normal[2] = 1.0;
  region.offset = -0.14;
  region.num_points = 812;
  region.rms_m = 0.004f;
  region.n_hull = 4;
  region.hull = {{0, 0, 0.14f}, {0.4f, 0, 0.14f}, {0.4f, 0.39f, 0.14f}, {0, 0.39f, 0.14f}};
  region.rectangle_frame.rotation.w = 1.0;
  region.n_outline = 0;
  region.n_convex_pieces = 0;
  list.regions = {region};
  return list;
}

TEST(LcmTools, LoggerRecordsAndLogplayerReplays) {
  const std::string log_path = ::testing::TempDir() + "/foothold_tools_" + std::to_string(getpid()) + ".lcmlog";
  std::remove(log_path.c_str());

  // 1. lcm-logger records what we publish.
  const pid_t logger = spawn({"lcm-logger", "--quiet", log_path});
  ASSERT_GT(logger, 0) << "lcm-logger not found";
  LcmNode publisher;
  usleep(700'000);  // let the logger subscribe
  constexpr int kMessages = 20;
  for (int i = 1; i <= kMessages; ++i) {
    ASSERT_TRUE(publisher.publish("TERRAIN_REGIONS", make_regions(i)));
    usleep(10'000);
  }
  usleep(300'000);
  kill(logger, SIGINT);
  wait_exit(logger);

  LogReader reader(log_path);
  LogEvent event;
  std::vector<int64_t> logged;
  while (reader.next(&event)) {
    if (event.channel != "TERRAIN_REGIONS") continue;
    const auto regions = event.decode<foothold::planar_region_list_t>();
    ASSERT_EQ(regions.n_regions, 1);
    EXPECT_EQ(regions.regions[0].n_hull, 4);
    logged.push_back(regions.request_id);
  }
  ASSERT_EQ(logged.size(), static_cast<std::size_t>(kMessages));
  for (int i = 0; i < kMessages; ++i) EXPECT_EQ(logged[i], i + 1);

  // 2. lcm-logplayer replays the log into a subscriber.
  LcmNode subscriber;
  std::vector<int64_t> replayed;
  subscriber.subscribe<foothold::planar_region_list_t>(
      "TERRAIN_REGIONS", [&](const foothold::planar_region_list_t& msg, const Received&) {
        EXPECT_FLOAT_EQ(msg.regions.at(0).hull.at(2)[1], 0.39f);
        replayed.push_back(msg.request_id);
      });
  const pid_t player = spawn({"lcm-logplayer", log_path});
  ASSERT_GT(player, 0) << "lcm-logplayer not found";
  Stopwatch watch;
  while (replayed.size() < logged.size() && watch.elapsed_s() < 10.0) subscriber.spin_once(0.05);
  EXPECT_EQ(wait_exit(player), 0);
  EXPECT_EQ(replayed, logged);
  std::remove(log_path.c_str());
}

}  // namespace
}  // namespace foothold
