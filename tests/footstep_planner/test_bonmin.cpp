// The Bonmin reference solver against the fast path on small problems (the same model, so
// the same optimum), and the Ipopt refinement (never costlier, always valid). Bonmin takes
// seconds per problem, so the problems are small: at most 6 steps over at most 6 regions.
#include "foothold/footstep_planner/bonmin_solver.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/scenes.hpp"
#include "independent_check.hpp"

#include "foothold/footstep_planner/io.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sys/wait.h>
#include <unistd.h>

using namespace foothold::footstep_planner;
namespace fs = std::filesystem;

namespace {

PlannerParams small_params(int max_steps) {
  PlannerParams p;
  p.max_steps = max_steps;
  p.timeout_s = 20.0;
  p.relative_gap = 1e-6;  // both solvers to (near) exact optimality
  return p;
}

BonminOptions bonmin_options() {
  BonminOptions o;
  o.time_limit_s = 40.0;  // these problems take 1-15 s on a loaded 2-core machine
  return o;
}

Plan expect_same_optimum(const Problem& problem, const PlannerParams& params) {
  const Plan fast = plan_footsteps(problem, params);
  const Plan bonmin = plan_footsteps_bonmin(problem, params, bonmin_options());
  EXPECT_EQ(fast.status, PlanStatus::kOptimal) << fast.message;
  EXPECT_EQ(bonmin.status, PlanStatus::kOptimal) << bonmin.message;
  EXPECT_NEAR(bonmin.cost, fast.cost, 1e-3 * std::abs(fast.cost));
  EXPECT_LE(bonmin.gap, 1e-3);
  EXPECT_EQ(validate_plan(problem, params, bonmin.steps), "");
  EXPECT_EQ(independent_check(problem, params, bonmin.steps), "");
  EXPECT_LT(goal_miss_m(problem, bonmin.steps), params.goal_tolerance_m);
  EXPECT_LE(static_cast<int>(bonmin.steps.size()), params.max_steps);
  return bonmin;
}

void expect_refinement_sound(const Problem& problem, const PlannerParams& params, const Plan& plan) {
  ASSERT_FALSE(plan.steps.empty());
  const Refinement r = refine_plan_ipopt(problem, params, plan);
  EXPECT_LE(r.cost_after, r.cost_before + 1e-12);
  EXPECT_NEAR(r.cost_before, exact_plan_cost(problem, params, plan.steps), 1e-12);
  EXPECT_NEAR(r.cost_after, exact_plan_cost(problem, params, r.plan.steps), 1e-9);
  EXPECT_EQ(validate_plan(problem, params, r.plan.steps), "") << r.ipopt_status;
  EXPECT_EQ(independent_check(problem, params, r.plan.steps), "");
  ASSERT_EQ(r.plan.steps.size(), plan.steps.size());
  for (size_t i = 0; i < plan.steps.size(); ++i) {
    EXPECT_EQ(r.plan.steps[i].foot, plan.steps[i].foot);
    EXPECT_EQ(r.plan.steps[i].region_index, plan.steps[i].region_index);
  }
}

}  // namespace

TEST(Bonmin, FlatStraightSameOptimumAsFastPath) {
  expect_same_optimum(scenes::flat(1.0, 0.0, 0.0), small_params(5));
}

TEST(Bonmin, FlatTurnSameOptimumAsFastPath) {
  // The turn needs several yaw sectors per step: the sector binaries and chords matter.
  expect_same_optimum(scenes::flat(0.6, 0.4, M_PI / 3), small_params(5));
}

TEST(Bonmin, SteppingStonesSameOptimumAsFastPath) {
  // 2 x 2 stones with heights varying by 5 cm: the region binaries matter.
  const Problem p = scenes::stepping_stones(2, 2, 0.3, 0.2, 0.34, 0.28, 0.05);
  const PlannerParams params = small_params(6);
  const Plan bonmin = expect_same_optimum(p, params);
  // Refinement works on Bonmin's plans as on the fast path's.
  if (!bonmin.steps.empty()) expect_refinement_sound(p, params, bonmin);
}

TEST(Bonmin, StairsSameOptimumAsFastPath) {
  // One 0.15 m tread between the floor and a landing: the fast path bounds the height
  // changes of open steps over sequences of flat regions rather than in its QP.
  expect_same_optimum(scenes::stairs(1, 0.15, false), small_params(5));
}

TEST(Bonmin, UpperBoundProvesTheFastPlanNearOptimal) {
  const Problem p = scenes::flat(0.6, 0.3, 0.3);
  const PlannerParams params = small_params(4);
  const Plan fast = plan_footsteps(p, params);
  ASSERT_EQ(fast.status, PlanStatus::kOptimal) << fast.message;
  BonminOptions options = bonmin_options();
  // Nothing 0.1 % cheaper than the fast plan exists...
  options.upper_bound = fast.cost * (1.0 - 1e-3);
  const Plan below = plan_footsteps_bonmin(p, params, options);
  EXPECT_EQ(below.status, PlanStatus::kInfeasible);
  EXPECT_TRUE(below.steps.empty());
  EXPECT_NE(below.message.find("upper bound"), std::string::npos) << below.message;
  // ...while a bound above it leaves the optimum to be found.
  options.upper_bound = fast.cost * 1.01;
  const Plan above = plan_footsteps_bonmin(p, params, options);
  EXPECT_EQ(above.status, PlanStatus::kOptimal) << above.message;
  EXPECT_NEAR(above.cost, fast.cost, 1e-3 * fast.cost);
}

// A goal past a region's end, off every region (the live walk's carrot beyond a ramp): the
// fast path bounds the last two feet by the goal cost they have at best on the regions they
// may use, from the sole's least support along each edge over each yaw piece. Here the way
// on is a strip 0.2 m wide (a sole of 0.15 fits only nearly along it) whose end is cut at
// 45°, so a bound that took too much support would leave no foothold on it at all, and one
// that took too little would not close. Bonmin, which knows nothing of that bound, must find
// the same optimum.
TEST(Bonmin, GoalPastARegionsEndSameOptimumAsFastPath) {
  Problem p;
  p.regions.push_back(scenes::rectangle(0, {-0.1, 0.0, 0.0}, 0.8, 1.0));
  RegionInput strip;
  strip.id = 1;
  for (const auto& v : {Eigen::Vector3d(0.3, -0.1, 0), Eigen::Vector3d(1.0, -0.1, 0), Eigen::Vector3d(1.2, 0.1, 0),
                        Eigen::Vector3d(0.3, 0.1, 0)})
    strip.polygon_W.push_back(v);
  p.regions.push_back(strip);
  scenes::stand_at_origin(&p);
  p.goal.p_W = Eigen::Vector3d(1.3, 0.0, 0.0);
  p.goal.yaw_rad = 0.0;
  const PlannerParams params = small_params(4);
  const Plan fast = plan_footsteps(p, params);
  const Plan bonmin = plan_footsteps_bonmin(p, params, bonmin_options());
  ASSERT_EQ(fast.status, PlanStatus::kOptimal) << fast.message;
  ASSERT_EQ(bonmin.status, PlanStatus::kOptimal) << bonmin.message;
  EXPECT_NEAR(bonmin.cost, fast.cost, 1e-3 * fast.cost);
  EXPECT_GT(fast.cost, 10.0);  // the goal is out of reach: the goal terms dominate
  EXPECT_EQ(independent_check(p, params, fast.steps), "");
  bool on_strip = false;
  for (const PlannedStep& st : fast.steps) on_strip = on_strip || st.region_id == 1;
  EXPECT_TRUE(on_strip);  // the strip leads nearer the goal: the optimum uses it
}

TEST(Bonmin, FirstFootIsHonoured) {
  Problem p = scenes::flat(0.8, 0.0, 0.0);
  p.first_foot = Foot::kRight;
  const PlannerParams params = small_params(4);
  const Plan bonmin = plan_footsteps_bonmin(p, params, bonmin_options());
  ASSERT_EQ(bonmin.status, PlanStatus::kOptimal) << bonmin.message;
  EXPECT_EQ(bonmin.steps.front().foot, Foot::kRight);
  const Plan fast = plan_footsteps(p, params);
  EXPECT_NEAR(bonmin.cost, fast.cost, 1e-3 * std::abs(fast.cost));
}

TEST(Bonmin, BadInputGivesStatusNotCrash) {
  const PlannerParams params = small_params(4);
  Problem empty = scenes::flat(1.0, 0.0, 0.0);
  empty.regions.clear();
  const Plan a = plan_footsteps_bonmin(empty, params, bonmin_options());
  EXPECT_EQ(a.status, PlanStatus::kInfeasible);
  EXPECT_NE(a.message.find("empty"), std::string::npos) << a.message;
  // A 0.6 m gap is beyond Atlas' reach: infeasible from the region graph, no search.
  const Plan b = plan_footsteps_bonmin(scenes::gap(0.6), params, bonmin_options());
  EXPECT_EQ(b.status, PlanStatus::kInfeasible);
  EXPECT_TRUE(b.steps.empty());
}

TEST(IpoptRefinement, RemovesTheChordErrorOnFlatGround) {
  const Problem p = scenes::flat(1.5, 0.0, 0.0);
  PlannerParams params;
  params.timeout_s = 2.0;  // any valid plan will do, optimal or not
  const Plan fast = plan_footsteps(p, params);
  ASSERT_EQ(fast.status, PlanStatus::kOptimal) << fast.message;
  expect_refinement_sound(p, params, fast);
  // The chord of the yaw sector shortens every nominal offset by ~2 %: the exact optimum
  // differs from the model's, so refinement must find a cheaper plan.
  const Refinement r = refine_plan_ipopt(p, params, fast);
  EXPECT_TRUE(r.improved) << r.ipopt_status;
  EXPECT_LT(r.cost_after, r.cost_before);
}

TEST(IpoptRefinement, KeepsValidityOnStonesTurnsAndTiltedBlocks) {
  PlannerParams params;
  params.timeout_s = 2.0;  // any valid plan will do, optimal or not
  for (const Problem& p : {scenes::stepping_stones(4, 3, 0.3, 0.2, 0.34, 0.28, 0.05), scenes::flat(1.0, 1.0, M_PI / 2),
                           scenes::tilted_blocks(10 * M_PI / 180), scenes::stairs(4, 0.15, false)}) {
    const Plan fast = plan_footsteps(p, params);
    ASSERT_TRUE(fast.status == PlanStatus::kOptimal || fast.status == PlanStatus::kFeasible) << fast.message;
    expect_refinement_sound(p, params, fast);
  }
}

TEST(BonminCli, OneShotSolverBonminWithRefine) {
  const char* bin_dir = std::getenv("FOOTHOLD_BIN");
  const std::string bin = std::string(bin_dir ? bin_dir : FOOTHOLD_BINARY_DIR "/bin") + "/footstep-planner";
  const fs::path dir = fs::temp_directory_path() / ("footstep_bonmin_cli_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "regions.json")
      << R"({"regions":[{"id":7,"plane":[0,0,1,0],"num_points":100,"rms_m":0.002,)"
      << R"("hull":[[-1,-1,0],[3,-1,0],[3,1,0],[-1,1,0]]}]})";
  std::ofstream(dir / "start.json") << R"({"left":[0,0.13,0,0],"right":[0,-0.13,0,0]})";
  std::ofstream(dir / "goal.json") << R"({"position":[0.8,0,0],"yaw":0})";
  auto run = [&](const std::string& args) {
    const std::string cmd = bin + " --regions " + (dir / "regions.json").string() + " --start " +
                            (dir / "start.json").string() + " --goal " + (dir / "goal.json").string() +
                            " --output " + (dir / "plan.json").string() + " " + args + " > /dev/null 2>&1";
    const int status = std::system(cmd.c_str());
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  };
  ASSERT_EQ(run("--max-steps 4 --solver bonmin --refine --timeout-s 40"), 0);
  const Plan plan = read_plan((dir / "plan.json").string());
  EXPECT_EQ(plan.status, PlanStatus::kOptimal);
  ASSERT_FALSE(plan.steps.empty());
  Problem problem;
  problem.regions = read_regions((dir / "regions.json").string(), 0.26).regions;
  problem.start_left.p_W = Eigen::Vector3d(0, 0.13, 0);
  problem.start_right.p_W = Eigen::Vector3d(0, -0.13, 0);
  problem.goal.p_W = Eigen::Vector3d(0.8, 0, 0);
  PlannerParams params;
  params.max_steps = 4;
  EXPECT_EQ(independent_check(problem, params, plan.steps), "");
  for (const PlannedStep& s : plan.steps) EXPECT_EQ(s.region_id, 7);
  // The refined cost is the exact-trigonometry cost of the written steps.
  EXPECT_NEAR(plan.cost, exact_plan_cost(problem, params, plan.steps), 1e-6);
  EXPECT_EQ(run("--solver cplex"), 2);
  fs::remove_all(dir);
}
