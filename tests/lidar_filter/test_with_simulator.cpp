// End to end on multisense-sim's one-shot sweep: lidar-filter places every return where the
// simulator put it (so the head chain, spindle and pose interpolation agree with the
// simulator's), and rejects self-observations without losing the terrain. Skipped when the
// build has no multisense-sim (FOOTHOLD_ONLY builds).
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "foothold/common/pointcloud.hpp"
#include "process.hpp"

namespace foothold {
namespace {

// Runs a command to its end (two minutes at most); its exit status.
int run(std::vector<std::string> argv) { return testing::ChildProcess(std::move(argv)).wait(120.0); }

TEST(LidarFilterWithSimulator, PlacesEveryReturnWhereTheSimulatorDidAndRejectsTheLegs) {
  const std::string sim = testing::foothold_bin("multisense-sim");
  if (!std::ifstream(sim).good()) GTEST_SKIP() << sim << " is not built";
  const std::string dir = ::testing::TempDir() + "/lidar_filter_sim_" + std::to_string(getpid());
  ASSERT_EQ(run({"/bin/mkdir", "-p", dir}), 0);
  const std::string course = std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/drc_finals_like.yaml";
  ASSERT_EQ(run({sim, "--terrain", course, "--sweep-at", "1,0.2,10", "--seed", "7", "--log", dir + "/raw.lcmlog"}), 0);
  ASSERT_EQ(run({sim, "--terrain", course, "--sweep-at", "1,0.2,10", "--seed", "7", "--output", dir + "/truth.pcd"}), 0);
  ASSERT_EQ(run({testing::foothold_bin("lidar-filter"), "--input", dir + "/raw.lcmlog", "--output", dir + "/ours.pcd",
                 "--keep-rejected"}),
            0);

  const PointCloud truth = read_pcd(dir + "/truth.pcd");
  const PointCloud ours = read_pcd(dir + "/ours.pcd");
  ASSERT_EQ(ours.size(), truth.size());
  const std::vector<float>* label = ours.channel("label");
  const std::vector<float>* rejected = ours.channel("rejected");
  const std::vector<float>* truth_label = truth.channel("label");
  ASSERT_TRUE(label && rejected && truth_label);
  double worst_m = 0.0;
  long surface = 0, surface_rejected = 0, self = 0, self_rejected = 0;
  for (std::size_t i = 0; i < ours.size(); ++i) {
    worst_m = std::max(worst_m, static_cast<double>((ours.points[i] - truth.points[i]).norm()));
    ASSERT_EQ((*label)[i], (*truth_label)[i]) << "point " << i;
    if ((*label)[i] == 0) {
      ++surface;
      surface_rejected += (*rejected)[i] > 0;
    } else if ((*label)[i] == 2) {
      ++self;
      self_rejected += (*rejected)[i] > 0;
    }
  }
  EXPECT_LT(worst_m, 1e-3) << "beams are placed differently from the simulator";
  ASSERT_GT(surface, 100000);
  ASSERT_GT(self, 500);
  EXPECT_LT(static_cast<double>(surface_rejected) / surface, 0.01);
  EXPECT_GT(static_cast<double>(self_rejected) / self, 0.99);
}

}  // namespace
}  // namespace foothold
