// plan-request-extract on a log written here: it picks the request asked for (by index or
// by time), and the files it writes make footstep-planner re-plan exactly that request —
// the same regions, stance and goal — with the service's answer beside them, and the
// segmentation one-shot that gives the service's regions from the cloud it had.
#include <gtest/gtest.h>

#include <bot_core/robot_state_t.hpp>

#include <drc/footstep_plan_request_t.hpp>
#include <drc/footstep_plan_t.hpp>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "foothold/common/config.hpp"
#include "foothold/common/eventlog.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/pointcloud.hpp"
#include "drc_messages.hpp"

namespace {

namespace fs = std::filesystem;
using foothold::make_isometry;
using foothold::to_position_3d;
using foothold::testing::rectangle_region;
using foothold::testing::stance_foot;

// A stance at x_m on the floor, a 12 cm step up at 0.6 m, the goal on it.
drc::footstep_plan_request_t request(int64_t utime, double x_m, int8_t leading_foot) {
  drc::footstep_plan_request_t req{};
  req.utime = utime;
  req.iris_regions = {rectangle_region(-0.5, 0.6, -0.6, 0.6, 0.0), rectangle_region(0.6, 2.0, -0.6, 0.6, 0.12)};
  req.num_iris_regions = 2;
  req.existing_steps = {stance_foot(x_m, 0.13, 0, false), stance_foot(x_m, -0.13, 0, true)};
  req.num_existing_steps = 2;
  req.goal_pos = to_position_3d(make_isometry(1.2, 0, 0.12, 0, 0, 0));
  req.params.max_num_steps = 8;
  req.params.leading_foot = leading_foot;
  return req;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

int run(const std::string& command) { return std::system(command.c_str()); }

class PlanRequestExtract : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / "foothold_plan_request_extract";
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    log_ = (dir_ / "walk.lcmlog").string();
    foothold::LogWriter writer(log_);
    const int64_t t0 = 1'700'000'000'000'000;
    drc::footstep_plan_t answer{};
    answer.utime = 2002;
    answer.footsteps = {stance_foot(0.25, -0.13, 0.0, true)};
    answer.num_steps = 1;
    answer.iris_region_assignments = {0};
    writer.write("FOOTSTEP_PLAN_REQUEST", t0, request(1001, 0.0, drc::footstep_plan_params_t::LEAD_AUTO));
    // The robot moved on, its pelvis 0.9 m up and turned 90 deg, and a sweep came in.
    bot_core::robot_state_t state{};
    state.pose = to_position_3d(make_isometry(0.3, 0.0, 0.9, 0, 0, M_PI / 2));
    writer.write("EST_ROBOT_STATE", t0 + 3'000'000, state);
    foothold::PointCloud sweep;
    sweep.points = {{0.5f, 0.0f, 0.0f}, {0.6f, 0.1f, 0.0f}, {0.7f, 0.0f, 0.12f}};
    writer.write("LIDAR_SWEEP_CLOUD", t0 + 3'500'000, foothold::to_lcm(sweep));
    // A re-plan at lift-off: the right foot swings, the plan must start with the left; it
    // asks for wider step widths than the config's (as a standing robot's recovery does).
    drc::footstep_plan_request_t second = request(2002, 0.3, drc::footstep_plan_params_t::LEAD_LEFT);
    second.params.min_step_width = 0.16f;
    second.params.max_step_width = 0.47f;
    writer.write("FOOTSTEP_PLAN_REQUEST", t0 + 4'000'000, second);
    writer.write("FOOTSTEP_PLAN_RESPONSE", t0 + 4'100'000, answer);
  }

  std::string tool(const std::string& args) const {
    return std::string(FOOTHOLD_BINARY_DIR) + "/bin/plan-request-extract --log " + log_ + " " + args;
  }

  fs::path dir_;
  std::string log_;
};

TEST_F(PlanRequestExtract, TheRequestAskedForReplansOffline) {
  const fs::path out = dir_ / "second";
  ASSERT_EQ(run(tool("--index 1 --output-dir " + out.string() + " > /dev/null")), 0);
  const auto start = nlohmann::json::parse(slurp(out / "start.json"));
  EXPECT_NEAR(start["left"][0].get<double>(), 0.3, 1e-9) << "not the second request's stance";
  EXPECT_NEAR(start["right"][1].get<double>(), -0.13, 1e-9);
  EXPECT_EQ(start.value("first_foot", ""), "left") << "the re-plan's first foot is lost";
  const auto regions = nlohmann::json::parse(slurp(out / "regions.json"))["regions"];
  ASSERT_EQ(regions.size(), 2u);
  EXPECT_NEAR(-regions[1]["plane"][3].get<double>() / regions[1]["plane"][2].get<double>(), 0.12, 1e-9);
  EXPECT_NE(slurp(out / "response.txt").find("1 footsteps"), std::string::npos) << "the service's answer is missing";

  // The service's config with the request's widths; what the request left alone stays.
  const foothold::Config limits = foothold::Config::load((out / "footstep_planner.yaml").string());
  EXPECT_NEAR(limits.get<double>("min_width_m", 0.0), 0.16, 1e-6);
  EXPECT_NEAR(limits.get<double>("max_width_m", 0.0), 0.47, 1e-6);
  EXPECT_NEAR(limits.get<double>("nominal_width_m", 0.0), 0.26, 1e-9);
  EXPECT_NEAR(limits.get<double>("obstacle_margin_m", 0.0), 0.02, 1e-9);
  EXPECT_NE(slurp(out / "request.txt").find("--config " + (out / "footstep_planner.yaml").string()), std::string::npos);

  const std::string planner = std::string(FOOTHOLD_BINARY_DIR) + "/bin/footstep-planner --regions " +
                              (out / "regions.json").string() + " --start " + (out / "start.json").string() +
                              " --goal " + (out / "goal.json").string() + " --output " + (out / "plan.json").string() +
                              " --config " + (out / "footstep_planner.yaml").string() +
                              " --max-steps 8 --timeout-s 3 > /dev/null 2>&1";
  ASSERT_EQ(run(planner), 0);
  const auto plan = nlohmann::json::parse(slurp(out / "plan.json"));
  ASSERT_FALSE(plan["steps"].empty());
  EXPECT_NEAR(plan["steps"].back()["position"][2].get<double>(), 0.12, 1e-6) << "the plan does not step up to the goal";
}

TEST_F(PlanRequestExtract, TheSweepComesWithTheServicesStanceAndViewpoint) {
  const fs::path out = dir_ / "sweep";
  ASSERT_EQ(run(tool("--index 1 --output-dir " + out.string() + " > /dev/null")), 0);
  EXPECT_EQ(foothold::read_pcd((out / "lidar_sweep.pcd").string()).points.size(), 3u);
  const std::string text = slurp(out / "request.txt");
  // The stance frame between the feet at x 0.3; the head 0.14 m ahead of the pelvis along
  // its heading (+y) and 0.73 m up (config/terrain_segmentation.yaml).
  EXPECT_NE(text.find("--stance 0.3,0,0,0 "), std::string::npos) << text;
  EXPECT_NE(text.find("--viewpoint 0.3,0.14,1.63 "), std::string::npos) << text;
  EXPECT_NE(text.find("walking/terrain_segmentation.yaml"), std::string::npos) << text;
  // Before the state and the sweep there is neither.
  ASSERT_EQ(run(tool("--index 0 --output-dir " + (dir_ / "early").string() + " > /dev/null")), 0);
  EXPECT_EQ(slurp(dir_ / "early" / "request.txt").find("--viewpoint"), std::string::npos);
}

TEST_F(PlanRequestExtract, AtPicksTheLastRequestBeforeThatTime) {
  const fs::path out = dir_ / "first";
  ASSERT_EQ(run(tool("--at 2.0 --output-dir " + out.string() + " > /dev/null")), 0);
  EXPECT_NEAR(nlohmann::json::parse(slurp(out / "start.json"))["left"][0].get<double>(), 0.0, 1e-9);
  EXPECT_FALSE(fs::exists(out / "response.txt")) << "the answer to the second request was given to the first";
  EXPECT_NE(run(tool("--index 5 --output-dir " + (dir_ / "none").string() + " 2> /dev/null")), 0);
  EXPECT_NE(run(tool("--at 1 --index 0 --output-dir " + out.string() + " 2> /dev/null")), 0);
}

}  // namespace
