// atlas-sim's one-shot mode: a plan.json walked from the course start.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>

#include "foothold/atlas_sim/step_file.hpp"
#include "foothold/common/terrain_course.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::atlas_sim {
namespace {

// One foot per tread up the shipped stairs, in footstep-planner's plan.json layout.
const char* kStairsPlan = R"({"status": "optimal", "steps": [
  {"foot": "left",  "position": [0.30, 0.13, 0.0],  "rpy": [0, 0, 0], "region": 0},
  {"foot": "right", "position": [0.60, -0.13, 0.0], "rpy": [0, 0, 0], "region": 0},
  {"foot": "left",  "position": [0.85, 0.13, 0.0],  "rpy": [0, 0, 0], "region": 0},
  {"foot": "right", "position": [1.15, -0.13, 0.15], "rpy": [0, 0, 0], "region": 1},
  {"foot": "left",  "position": [1.45, 0.13, 0.32], "rpy": [0, 0, 0], "region": 2}]})";

std::string expect_invalid(const std::string& text) {
  try {
    parse_steps_json(text, "plan.json");
  } catch (const InvalidInput& e) {
    return e.what();
  }
  ADD_FAILURE() << "accepted: " << text;
  return "";
}

TEST(StepFile, ParsesThePlannerLayout) {
  const std::vector<StepTarget> steps = parse_steps_json(kStairsPlan, "plan.json");
  ASSERT_EQ(steps.size(), 5u);
  EXPECT_EQ(steps[3].index, 3);
  EXPECT_EQ(steps[3].foot, Foot::kRight);
  EXPECT_DOUBLE_EQ(steps[3].X_WF.translation().z(), 0.15);
  EXPECT_DOUBLE_EQ(steps[3].swing_s, 0.0);  // the simulator's default timing
}

TEST(StepFile, ErrorsNameTheFileAndField) {
  EXPECT_NE(expect_invalid("{").find("plan.json: not JSON"), std::string::npos);
  EXPECT_NE(expect_invalid(R"({"steps": 3})").find("field 'steps'"), std::string::npos);
  EXPECT_NE(expect_invalid(R"({"steps": [{"foot": "middle", "position": [0,0,0], "rpy": [0,0,0]}]})")
                .find("field 'steps[0].foot'"),
            std::string::npos);
  EXPECT_NE(expect_invalid(R"({"steps": [{"foot": "left", "position": [0,0], "rpy": [0,0,0]}]})")
                .find("field 'steps[0].position'"),
            std::string::npos);
  EXPECT_NE(expect_invalid(R"({"steps": [{"foot": "left", "position": [0,0,"x"], "rpy": [0,0,0]}]})")
                .find("field 'steps[0].position[2]'"),
            std::string::npos);
  EXPECT_NE(expect_invalid(R"({"steps": [{"foot": "left", "position": [0,0,0]}]})")
                .find("field 'steps[0].rpy': is missing"),
            std::string::npos);
}

TEST(StepFile, WalkReportsLandingsAndFalls) {
  const terrain::World world(terrain::load_course(FOOTHOLD_SOURCE_DIR "/config/terrain/stairs.yaml"));
  SimOptions options;
  std::vector<StepTarget> steps = parse_steps_json(kStairsPlan, "plan.json");
  const WalkResult ok = walk(world, options, steps);
  EXPECT_EQ(ok.completed_steps, 5);
  EXPECT_EQ(ok.behavior.fall_count, 0) << ok.behavior.fall_detail;
  EXPECT_NEAR(ok.duration_s, 5 * 4.0, 1e-6);  // the thesis' 4 s steps
  EXPECT_NEAR(ok.landed[4].X_WF.translation().z(), 0.32, 1e-6);

  steps[4].X_WF.translation().x() = 1.25;  // onto the riser's edge
  const WalkResult bad = walk(world, options, steps);
  EXPECT_EQ(bad.completed_steps, 4);
  EXPECT_EQ(bad.behavior.fall_reason, FallReason::kSupport) << bad.behavior.fall_detail;
  const nlohmann::json json = nlohmann::json::parse(walk_result_json(bad, "stairs"));
  EXPECT_TRUE(json["fell"].get<bool>());
  EXPECT_EQ(json["fall_code"].get<int>(), 1);
  EXPECT_EQ(json["landed"].size(), 4u);
}

TEST(StepFile, OneShotCommandLine) {
  const std::string dir = ::testing::TempDir();
  const std::string plan = dir + "/atlas_sim_plan.json", result = dir + "/atlas_sim_result.json";
  std::ofstream(plan) << kStairsPlan;
  const std::string bin = FOOTHOLD_BINARY_DIR "/bin/atlas-sim";
  const std::string course = FOOTHOLD_SOURCE_DIR "/config/terrain/stairs.yaml";
  ASSERT_EQ(std::system((bin + " --terrain " + course + " --steps " + plan + " --output " + result).c_str()), 0);
  std::ifstream in(result);
  std::stringstream text;
  text << in.rdbuf();
  const nlohmann::json json = nlohmann::json::parse(text.str());
  EXPECT_EQ(json["course"], "stairs");
  EXPECT_EQ(json["completed_steps"].get<int>(), 5);
  EXPECT_FALSE(json["fell"].get<bool>());
  EXPECT_NEAR(json["landed"][3]["position"][2].get<double>(), 0.15, 1e-6);

  std::ofstream(plan) << R"({"steps": [{"foot": "left", "position": [0.3, 0.13], "rpy": [0, 0, 0]}]})";
  EXPECT_NE(std::system((bin + " --terrain " + course + " --steps " + plan + " 2>/dev/null").c_str()), 0);
}

}  // namespace
}  // namespace foothold::atlas_sim
