// The one-shot executable on files: segmentation's and IHMC's region formats, the plan
// file, and bad input (non-zero exit, message naming the file and field).
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/scenes.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>

using namespace foothold::footstep_planner;
namespace fs = std::filesystem;

namespace {

std::string binary() {
  const char* bin = std::getenv("FOOTHOLD_BIN");
  return std::string(bin ? bin : FOOTHOLD_BINARY_DIR "/bin") + "/footstep-planner";
}

struct RunResult {
  int status = -1;
  std::string output;
};

RunResult run(const std::string& args) {
  RunResult r;
  FILE* pipe = popen((binary() + " " + args + " 2>&1").c_str(), "r");
  char buf[4096];
  while (size_t n = fread(buf, 1, sizeof buf, pipe)) r.output.append(buf, n);
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path) << text; }

std::string vertex(const Eigen::Vector3d& v) {
  return "[" + std::to_string(v.x()) + "," + std::to_string(v.y()) + "," + std::to_string(v.z()) + "]";
}

// Segmentation's regions.json for a scene: piece 0 as `hull` only, the rest as `convex_pieces`.
std::string segmentation_json(const Problem& p) {
  std::string out = "{\"regions\":[";
  for (size_t i = 0; i < p.regions.size(); ++i) {
    const auto& r = p.regions[i];
    std::string poly = "[";
    for (size_t k = 0; k < r.polygon_W.size(); ++k) poly += (k ? "," : "") + vertex(r.polygon_W[k]);
    poly += "]";
    out += std::string(i ? "," : "") + "{\"id\":" + std::to_string(r.id) + ",\"plane\":[" +
           std::to_string(r.plane_W[0]) + "," + std::to_string(r.plane_W[1]) + "," + std::to_string(r.plane_W[2]) +
           "," + std::to_string(r.plane_W[3]) + "],\"num_points\":100,\"rms_m\":0.002,\"hull\":" + poly +
           (i == 0 ? "" : ",\"convex_pieces\":[" + poly + "]") + "}";
  }
  return out + "],\"timing_ms\":{\"total\":1.0}}";
}

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("footstep_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const char* name) const { return (dir_ / name).string(); }
  fs::path dir_;
};

}  // namespace

TEST_F(Cli, PlansOnSegmentationFormat) {
  const Problem p = scenes::stairs(3, 0.12, false);
  write(path("regions.json"), segmentation_json(p));
  write(path("start.json"), "{\"left\":[0,0.13,0,0],\"right\":[0,-0.13,0,0]}");
  write(path("goal.json"), "{\"position\":[" + std::to_string(p.goal.p_W.x()) + ",0,0.48],\"yaw\":0}");
  const RunResult r = run("--regions " + path("regions.json") + " --start " + path("start.json") + " --goal " +
                    path("goal.json") + " --output " + path("plan.json") + " --timeout-s 3 --render " + path("plan.png"));
  ASSERT_EQ(r.status, 0) << r.output;
  const Plan plan = read_plan(path("plan.json"));
  EXPECT_TRUE(plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible);
  ASSERT_FALSE(plan.steps.empty());
  PlannerParams params;
  EXPECT_EQ(independent_check(p, params, plan.steps), "");
  EXPECT_NEAR(plan.steps.back().p_W.z(), 0.48, 1e-6);
  EXPECT_GT(fs::file_size(path("plan.png")), 1000u);
}

TEST_F(Cli, PlansOnIhmcFormatWithItsStartAndGoal) {
  const std::string regions = std::string(FOOTHOLD_TEST_DATA_DIR) + "/ihmc/step_ups_and_downs.json";
  const RunResult r = run("--regions " + regions + " --output " + path("plan.json") + " --max-steps 12 --timeout-s 3");
  ASSERT_EQ(r.status, 0) << r.output;
  const Plan plan = read_plan(path("plan.json"));
  EXPECT_FALSE(plan.steps.empty());
  // --goal overrides the file's goal.
  write(path("goal.json"), "{\"position\":[0.4,0.1,0],\"yaw\":0}");
  const RunResult r2 = run("--regions " + regions + " --goal " + path("goal.json") + " --output " + path("plan2.json"));
  ASSERT_EQ(r2.status, 0) << r2.output;
  const Plan near = read_plan(path("plan2.json"));
  EXPECT_LT(near.steps.size(), plan.steps.size());
}

TEST_F(Cli, BadFilesNameTheFileAndField) {
  const Problem p = scenes::flat(1, 0, 0);
  write(path("regions.json"), segmentation_json(p));
  write(path("goal.json"), "{\"position\":[1,0,0],\"yaw\":0}");
  struct Case {
    const char* start;
    const char* field;
  };
  for (const Case& c : {Case{"{\"left\":[0,0.13,0,0]}", "right"},
                        Case{"{\"left\":[0,0.13,0],\"right\":[0,-0.13,0,0]}", "left"},
                        Case{"{\"left\":[0,\"x\",0,0],\"right\":[0,-0.13,0,0]}", "left[1]"},
                        Case{"{\"left\":[0,0.13,0,0],\"right\":[0,-0.13,0,1e300]}", "right[3]"},
                        Case{"not json", "not valid JSON"}}) {
    write(path("start.json"), c.start);
    const RunResult r = run("--regions " + path("regions.json") + " --start " + path("start.json") + " --goal " +
                      path("goal.json") + " --output " + path("plan.json"));
    EXPECT_EQ(r.status, 2) << c.start << "\n" << r.output;
    EXPECT_NE(r.output.find(path("start.json")), std::string::npos) << r.output;
    EXPECT_NE(r.output.find(c.field), std::string::npos) << r.output;
  }
  write(path("start.json"), "{\"left\":[0,0.13,0,0],\"right\":[0,-0.13,0,0]}");
  write(path("bad_regions.json"), "{\"regions\":[{\"id\":0,\"plane\":[0,0,1],\"hull\":[]}]}");
  const RunResult r = run("--regions " + path("bad_regions.json") + " --start " + path("start.json") + " --goal " +
                    path("goal.json") + " --output " + path("plan.json"));
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("regions[0].plane"), std::string::npos) << r.output;
  const RunResult missing = run("--regions " + path("nope.json") + " --start " + path("start.json") + " --goal " +
                          path("goal.json") + " --output " + path("plan.json"));
  EXPECT_EQ(missing.status, 2);
  EXPECT_NE(missing.output.find("nope.json"), std::string::npos);
}

TEST_F(Cli, EmptyRegionListGivesAnInfeasiblePlanFile) {
  write(path("regions.json"), "{\"regions\":[]}");
  write(path("start.json"), "{\"left\":[0,0.13,0,0],\"right\":[0,-0.13,0,0]}");
  write(path("goal.json"), "{\"position\":[1,0,0],\"yaw\":0}");
  const RunResult r = run("--regions " + path("regions.json") + " --start " + path("start.json") + " --goal " +
                    path("goal.json") + " --output " + path("plan.json"));
  EXPECT_EQ(r.status, 1) << r.output;
  const Plan plan = read_plan(path("plan.json"));
  EXPECT_EQ(plan.status, PlanStatus::kInfeasible);
  EXPECT_TRUE(plan.steps.empty());
}
