// footstep-planner-compare: the same problems through the fast path and Bonmin (issue 6's
// side-by-side benchmark), then the Ipopt refinement of the fast plan.
//   footstep-planner-compare [bonmin_limit_s=30] [data_dir] [name filter] [lens|rounded]
// ("rounded": both solvers on the four-disc reach model the service's config uses)
// Per problem (10-step cap): each solver's status, steps, model cost and wall time; the
// relative cost gap (fast - Bonmin) / Bonmin; Bonmin asked to beat the fast plan by more
// than 0.1 % ("proved": no such plan exists, so the fast plan is within 0.1 % of the
// optimum; "BEATEN": it found one); the exact-trig cost of the fast plan before and after
// refinement. Bonmin's limit is in CPU seconds; wall times are longer on a loaded machine. The IHMC sets' own goals need more than 10 steps, so each set is
// also planned to a nearer goal: the stance after 8 steps of the fast path's 40-step plan.
#include "foothold/footstep_planner/bonmin_solver.hpp"
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/scenes.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

using namespace foothold::footstep_planner;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

bool has_plan(const Plan& p) { return p.status == PlanStatus::kOptimal || p.status == PlanStatus::kFeasible; }

void compare(const std::string& name, const Problem& problem, const PlannerParams& params, double bonmin_limit_s) {
  // Fast path: median of 3 solves (each independent).
  std::vector<double> times;
  Plan fast;
  for (int i = 0; i < 3; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    fast = plan_footsteps(problem, params);
    times.push_back(ms_since(t0));
  }
  std::sort(times.begin(), times.end());
  BonminOptions options;
  options.time_limit_s = bonmin_limit_s;
  const auto t0 = std::chrono::steady_clock::now();
  const Plan bonmin = plan_footsteps_bonmin(problem, params, options);
  const double bonmin_ms = ms_since(t0);
  char gap[32] = "-";
  if (has_plan(fast) && has_plan(bonmin))
    std::snprintf(gap, sizeof gap, "%+.5f", (fast.cost - bonmin.cost) / std::abs(bonmin.cost));
  char verify[48] = "-";
  if (has_plan(fast)) {
    options.upper_bound = fast.cost * (1.0 - 1e-3);
    const auto t2 = std::chrono::steady_clock::now();
    const Plan check = plan_footsteps_bonmin(problem, params, options);
    const double check_ms = ms_since(t2);
    const bool proved = check.status == PlanStatus::kInfeasible && check.steps.empty() &&
                        check.message.find("upper bound") != std::string::npos;
    if (proved) std::snprintf(verify, sizeof verify, "proved %8.1f ms", check_ms);
    else if (!check.steps.empty() && check.cost < options.upper_bound)
      std::snprintf(verify, sizeof verify, "BEATEN %.4f", check.cost);
    else std::snprintf(verify, sizeof verify, "unknown %7.1f ms", check_ms);
  }
  char refine[64] = "-";
  if (has_plan(fast)) {
    const auto t1 = std::chrono::steady_clock::now();
    const Refinement r = refine_plan_ipopt(problem, params, fast);
    std::snprintf(refine, sizeof refine, "%.4f -> %.4f %6.1f ms", r.cost_before, r.cost_after, ms_since(t1));
  }
  std::printf("%-38s %4zu | %-10s %2zu %9.4f %8.2f | %-10s %2zu %9.4f %7.1e %9.1f | %9s | %-18s | %s\n",
              name.c_str(), problem.regions.size(), status_name(fast.status), fast.steps.size(), fast.cost,
              times[times.size() / 2], status_name(bonmin.status), bonmin.steps.size(), bonmin.cost, bonmin.gap,
              bonmin_ms, gap, verify, refine);
  if (!bonmin.message.empty() && !has_plan(bonmin)) std::printf("    bonmin: %s\n", bonmin.message.substr(0, 110).c_str());
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  const double limit_s = argc > 1 ? std::atof(argv[1]) : 30.0;
  const std::string data = argc > 2 ? argv[2] : FOOTHOLD_TEST_DATA_DIR;
  const std::string only = argc > 3 ? argv[3] : "";
  PlannerParams params;
  params.timeout_s = 10.0;
  params.max_steps = 10;
  params.rounded_reach = argc > 4 && std::string(argv[4]) == "rounded";
  std::printf("%-38s %4s | %-10s %2s %9s %8s | %-10s %2s %9s %7s %9s | %9s | %-18s | %s\n",
              "problem (max 10 steps)", "regs", "fast", "n", "cost", "ms", "bonmin", "n", "cost", "gap", "ms", "rel.diff",
              "fast within 0.1%?", "refined fast plan (exact cost)");
  using scenes::Named;
  std::vector<Named> problems = scenes::benchmark_set();
  for (const char* set : {"eod_cinders", "jersey_barriers_55cm", "partial_gaps", "simple_gaps", "staircase",
                          "step_after_pitch_up", "step_ups_and_downs", "stepping_stones"}) {
    const RegionsFile file = read_regions(data + "/ihmc/" + set + ".json", params.nominal_width_m);
    Problem p;
    p.regions = file.regions;
    p.start_left = *file.start_left;
    p.start_right = *file.start_right;
    p.goal = *file.goal;
    problems.push_back({std::string("ihmc ") + set, p});
    PlannerParams long_params = params;
    long_params.max_steps = 40;
    long_params.timeout_s = 5.0;
    const Plan full = plan_footsteps(p, long_params);
    if (full.steps.size() >= 8) {
      const PlannedStep& a = full.steps[7];
      const PlannedStep& b = full.steps[6];
      Problem near = p;
      near.goal.p_W = 0.5 * (a.p_W + b.p_W);
      near.goal.yaw_rad = a.rpy_rad.z() + 0.5 * std::remainder(b.rpy_rad.z() - a.rpy_rad.z(), 2 * M_PI);
      problems.push_back({std::string("ihmc ") + set + " (8-step goal)", near});
    }
  }
  for (const Named& n : problems) {
    if (n.name.find(only) == std::string::npos) continue;
    compare(n.name, n.problem, params, limit_s);
  }
  return 0;
}
