// footstep-planner-bench: solve times of the fast path on the benchmark problems.
// Prints one line per problem: status, steps, cost, gap, nodes and solve-time p50 / p95
// over repeated solves (each solve is independent, so the figures include preprocessing).
// Then requests recorded in a DRC LIDAR walk (tests/footstep_planner/data/walk_lidar),
// planned as the service plans them (config/footstep_planner.yaml, its deadline) and once
// with a long deadline, to show the nodes that proving takes.
// usage: footstep-planner-bench [repeats] [data dir] [name filter] [lens|rounded] [deadline_s] [threads]
// (cpu_p50 is the process CPU time over all threads; "helper" the share of nodes solved on
// helper threads)
#include "foothold/common/config.hpp"
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/scenes.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <string>
#include <vector>

using namespace foothold::footstep_planner;

namespace {

struct Figures {
  Plan plan;
  double p50 = 0, p95 = 0;
  double cpu_p50 = 0;  // process CPU time: on a loaded machine it varies far less than wall time
};

double cpu_ms() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return 1e3 * static_cast<double>(t.tv_sec) + 1e-6 * static_cast<double>(t.tv_nsec);
}

Figures measure(const Problem& problem, const PlannerParams& params, int repeats,
                const std::vector<PlannedStep>* previous = nullptr) {
  std::vector<double> ms, cpu;
  Figures f;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const double c0 = cpu_ms();
    f.plan = plan_footsteps(problem, params, previous);
    cpu.push_back(cpu_ms() - c0);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  }
  std::sort(ms.begin(), ms.end());
  std::sort(cpu.begin(), cpu.end());
  f.cpu_p50 = cpu[cpu.size() / 2];
  f.p50 = ms[ms.size() / 2];
  f.p95 = ms[std::min(ms.size() - 1, static_cast<size_t>(0.95 * ms.size()))];
  return f;
}

void print(const char* name, size_t regions, const Figures& f) {
  const std::string why = f.plan.message.substr(0, 60);
  std::printf("%-34s %4zu %-10s %3zu %10.4f %8.5f %7ld %5.1f %4ld %9.2f %9.2f %9.2f %6.2f  %s\n", name, regions,
              status_name(f.plan.status), f.plan.steps.size(), f.plan.cost, f.plan.gap, f.plan.nodes,
              f.plan.nodes ? double(f.plan.qp_iterations) / f.plan.nodes : 0.0, f.plan.qp_failures, f.p50, f.p95,
              f.cpu_p50, f.plan.nodes ? double(f.plan.helper_nodes) / f.plan.nodes : 0.0, why.c_str());
}

// The robot has taken the plan's first step: the stance is the other start foot and step 1.
Problem after_first_step(const Problem& p, const Plan& plan) {
  Problem next = p;
  const PlannedStep& s = plan.steps.front();
  FootPose& moved = s.foot == Foot::kLeft ? next.start_left : next.start_right;
  moved.p_W = s.p_W;
  moved.yaw_rad = s.rpy_rad.z();
  return next;
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 20;
  const std::string data = argc > 2 ? argv[2] : FOOTHOLD_TEST_DATA_DIR;
  const std::string only = argc > 3 ? argv[3] : "";  // run only problems whose name contains this
  PlannerParams params;
  // "rounded": the rounded-box reach model instead of the lens (see README).
  params.rounded_reach = argc > 4 && std::string(argv[4]) == "rounded";
  // A longer deadline than the 1 s default shows how many nodes proving takes.
  params.timeout_s = argc > 5 ? std::atof(argv[5]) : 1.0;
  params.threads = argc > 6 ? std::atoi(argv[6]) : params.threads;
  std::printf("%-34s %4s %-10s %3s %10s %8s %7s %5s %4s %9s %9s %9s %6s\n", "problem (max 10 steps)", "regs", "status", "n", "cost",
              "gap", "nodes", "it/qp", "fail", "p50_ms", "p95_ms", "cpu_p50", "helper");
  using scenes::Named;
  std::vector<Named> problems = scenes::benchmark_set();
  problems.push_back({"peak pallet 0.3 m, up", scenes::peak_pallet(0.3, false)});
  problems.push_back({"peak pallet 0.3 m, down", scenes::peak_pallet(0.3, true)});
  for (const Named& n : problems) {
    if (n.name.find(only) == std::string::npos) continue;
    const Figures f = measure(n.problem, params, repeats);
    print(n.name.c_str(), n.problem.regions.size(), f);
    if (!f.plan.steps.empty()) {
      const Problem next = after_first_step(n.problem, f.plan);
      const Figures warm = measure(next, params, repeats, &f.plan.steps);
      const Figures cold = measure(next, params, repeats);
      // While walking the executor names the foot the next plan starts with: the other one.
      Problem named = next;
      named.first_foot = other(f.plan.steps.front().foot);
      const Figures lead = measure(named, params, repeats, &f.plan.steps);
      print("  re-plan after 1 step, warm", n.problem.regions.size(), warm);
      print("  re-plan after 1 step, cold", n.problem.regions.size(), cold);
      print("  re-plan, warm, lead foot named", n.problem.regions.size(), lead);
    }
  }
  std::printf("\n%-34s %4s %-10s %3s %10s %8s %7s %5s %4s %9s %9s %9s %6s\n", "IHMC set (max 40 steps, 2 s)", "regs", "status",
              "n", "cost", "gap", "nodes", "it/qp", "fail", "p50_ms", "p95_ms", "cpu_p50", "helper");
  PlannerParams ihmc = params;
  ihmc.max_steps = 40;
  ihmc.timeout_s = 2.0;
  for (const char* set : {"eod_cinders", "jersey_barriers_55cm", "partial_gaps", "simple_gaps", "staircase",
                          "step_after_pitch_up", "step_ups_and_downs", "stepping_stones"}) {
    if (std::string(set).find(only) == std::string::npos) continue;
    const RegionsFile file = read_regions(data + "/ihmc/" + set + ".json", ihmc.nominal_width_m);
    Problem p;
    p.regions = file.regions;
    p.start_left = *file.start_left;
    p.start_right = *file.start_right;
    p.goal = *file.goal;
    print(set, p.regions.size(), measure(p, ihmc, std::max(1, repeats / 10)));
  }

  PlannerParams walk = params_from_config(foothold::Config::load(FOOTHOLD_PLANNER_CONFIG));
  walk.max_steps = 6;  // what the executor asked for in every request of the walk
  walk.threads = params.threads;
  PlannerParams walk_long = walk;
  walk_long.timeout_s = 10.0;
  std::printf("\n%-34s %4s %-10s %3s %10s %8s %7s %5s %4s %9s %9s %9s %6s\n", "LIDAR walk request (6 steps)", "regs", "status",
              "n", "cost", "gap", "nodes", "it/qp", "fail", "p50_ms", "p95_ms", "cpu_p50", "helper");
  std::vector<std::filesystem::path> requests;
  for (const auto& entry : std::filesystem::directory_iterator(FOOTHOLD_WALK_DATA_DIR))
    if (entry.is_directory()) requests.push_back(entry.path());
  std::sort(requests.begin(), requests.end());
  for (const auto& dir : requests) {
    const std::string name = dir.filename().string();
    if (!only.empty() && only != "walk" && name.find(only) == std::string::npos) continue;
    Problem p;
    p.regions = read_regions((dir / "regions.json").string(), walk.nominal_width_m).regions;
    read_start((dir / "start.json").string(), &p.start_left, &p.start_right, &p.first_foot);
    p.goal = read_goal((dir / "goal.json").string());
    const std::string deadline = name + ", " + std::to_string(static_cast<int>(1e3 * walk.timeout_s + 0.5)) + " ms";
    print(deadline.c_str(), p.regions.size(), measure(p, walk, repeats));
    print("  to prove (10 s deadline)", p.regions.size(), measure(p, walk_long, 1));
  }
  return 0;
}
