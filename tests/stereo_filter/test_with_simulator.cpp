// On multisense-sim's stereo frames of the DRC-like course, the one-shot stereo-filter
// removes >= 99 % of the speckle pixels and keeps >= 99 % of the true surface (scored against
// the true depth the simulator writes). Skipped when the build has no multisense-sim.
#include <gtest/gtest.h>

#include <unistd.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "foothold/common/config.hpp"
#include "foothold/stereo_filter/quality.hpp"
#include "process.hpp"

namespace foothold::stereo_filter {
namespace {

// Runs a command to its end (two minutes at most); its exit status.
int run(std::vector<std::string> argv) { return testing::ChildProcess(std::move(argv)).wait(120.0); }

TEST(StereoFilterWithSimulator, RemovesSimulatedSpecklesAndKeepsTheSurface) {
  const std::string sim = testing::foothold_bin("multisense-sim");
  if (!std::ifstream(sim).good()) GTEST_SKIP() << sim << " is not built";
  const std::string dir = ::testing::TempDir() + "/stereo_filter_sim_" + std::to_string(getpid());
  const std::string course = std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/drc_finals_like.yaml";
  ASSERT_EQ(run({sim, "--terrain", course, "--stereo-walk", "-1,0.1,5", "--frames", "4", "--step", "0.5", "--seed", "3",
                 "--output-dir", dir}),
            0);
  const CameraModel camera = load_camera(Config::load(dir + "/camera.yaml"), "");
  Quality quality;
  for (int k = 0; k < 4; ++k) {
    const std::string in = dir + "/disparity_000" + std::to_string(k) + ".png";
    const std::string out = dir + "/filtered_000" + std::to_string(k) + ".png";
    ASSERT_EQ(run({testing::foothold_bin("stereo-filter"), "--input", in, "--output", out, "--camera", dir + "/camera.yaml"}), 0);
    score(cv::imread(in, cv::IMREAD_UNCHANGED), cv::imread(out, cv::IMREAD_UNCHANGED),
          cv::imread(dir + "/depth_000" + std::to_string(k) + ".png", cv::IMREAD_UNCHANGED), camera, &quality);
  }
  ASSERT_GT(quality.speckle, 2000) << "the simulator planted no speckles";
  EXPECT_GE(quality.removed_fraction(), 0.99) << quality.speckle_removed << " of " << quality.speckle;
  EXPECT_GE(quality.kept_fraction(), 0.99) << quality.surface_kept << " of " << quality.surface;
}

}  // namespace
}  // namespace foothold::stereo_filter
