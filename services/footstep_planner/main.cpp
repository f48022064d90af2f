// footstep-planner: one-shot planning on files (see issue 6 for the formats) or, without
// --regions, the LCM service FOOTSTEP_PLAN_REQUEST -> FOOTSTEP_PLAN_RESPONSE.
#include <foothold/footstep_plan_status_t.hpp>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/footstep_planner/bonmin_solver.hpp"
#include "foothold/footstep_planner/io.hpp"
#include "foothold/footstep_planner/lcm_convert.hpp"
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/footstep_planner/planner.hpp"
#include "foothold/footstep_planner/render.hpp"

#include <iostream>

using namespace foothold;
using namespace foothold::footstep_planner;

namespace {

const char* kUsage =
    "usage: footstep-planner [--config footstep_planner.yaml]   (LCM service)\n"
    "       footstep-planner --regions regions.json [--start start.json] [--goal goal.json]\n"
    "                        --output plan.json [--max-steps N] [--solver fast|bonmin] [--timeout-s T]\n"
    "                        [--refine] [--previous plan.json] [--render plan.png] [--config footstep_planner.yaml]\n"
    "  regions.json: segmentation's format (hull / convex_pieces) or the IHMC format\n"
    "  (convex_polygons, with start and goal that --start / --goal override).\n"
    "  Exit status: 0 with a plan (optimal or feasible), 1 without one, 2 on bad input.";

// FOOTSTEP_PLAN_STATUS: the status footstep_plan_t has no field for, so that an empty or
// partial plan is never silent.
foothold::footstep_plan_status_t status_message(const drc::footstep_plan_request_t& request, const Plan& plan) {
  foothold::footstep_plan_status_t msg;
  msg.utime = now_utime();
  msg.request_utime = request.utime;
  switch (plan.status) {
    case PlanStatus::kOptimal: msg.status = foothold::footstep_plan_status_t::STATUS_OPTIMAL; break;
    case PlanStatus::kFeasible: msg.status = foothold::footstep_plan_status_t::STATUS_FEASIBLE; break;
    case PlanStatus::kInfeasible: msg.status = foothold::footstep_plan_status_t::STATUS_INFEASIBLE; break;
    case PlanStatus::kTimeout: msg.status = foothold::footstep_plan_status_t::STATUS_TIMEOUT; break;
  }
  msg.cost = plan.cost;
  msg.gap = plan.gap;
  msg.solve_ms = static_cast<float>(plan.solve_ms);
  msg.num_steps = static_cast<int32_t>(plan.steps.size());
  msg.message = plan.message;
  return msg;
}

// Answers every request with a plan within params.timeout_s (less what the request's
// budget has left), warm-started from the last one.
int serve(const PlannerParams& defaults, const SwingOptions& swing, const RequestBudget& budget) {
  LcmNode node;
  std::vector<PlannedStep> last_steps;
  node.subscribe<drc::footstep_plan_request_t>(
      "FOOTSTEP_PLAN_REQUEST",
      [&](const drc::footstep_plan_request_t& request, const Received&) {
        PlannerParams params;
        const Problem problem = problem_from_request(request, defaults, &params);
        params.timeout_s = request_timeout_s(request.utime, now_utime(), budget, params.timeout_s);
        const Plan plan = plan_footsteps(problem, params, last_steps.empty() ? nullptr : &last_steps);
        node.publish("FOOTSTEP_PLAN_RESPONSE", plan_to_message(request, problem, plan, swing));
        node.publish("FOOTSTEP_PLAN_STATUS", status_message(request, plan));
        if (!plan.steps.empty()) last_steps = plan.steps;
        log::info("request ", request.utime, ": ", status_name(plan.status), ", ", plan.steps.size(), " steps, ",
                  plan.solve_ms, " ms of ", params.timeout_s * 1e3, plan.message.empty() ? "" : ": ", plan.message);
      },
      SubscribeOptions{64u << 20, true});
  log::info("planning on FOOTSTEP_PLAN_REQUEST");
  return node.run();
}

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("footstep-planner");
  const Args args = Args::parse_or_exit(
      argc, argv,
      {"--regions", "--start", "--goal", "--output", "--max-steps", "--solver", "--render", "--timeout-s", "--previous",
       "--config"}, {"--refine"},
      kUsage);
  try {
    PlannerParams params;
    SwingOptions swing;
    RequestBudget budget;
    // The service reads config/footstep_planner.yaml unless told otherwise; one-shot runs use
    // the built-in Atlas defaults (the same values) unless --config is given.
    const bool one_shot = args.has("--regions") || args.has("--output") || args.has("--start") || args.has("--goal");
    const std::string config_file = args.get("--config", one_shot ? "" : config_path("footstep_planner.yaml"));
    if (!config_file.empty()) {
      const Config config = Config::load(config_file);
      params = params_from_config(config);
      swing = swing_options_from_config(config, params);
      budget = request_budget_from_config(config);
    }
    params.max_steps = args.get_int("--max-steps", params.max_steps);
    params.timeout_s = args.get_double("--timeout-s", params.timeout_s);
    require(params.max_steps >= 1 && params.max_steps <= 200, "--max-steps: expected 1..200");
    require(params.timeout_s > 0 && params.timeout_s <= 3600, "--timeout-s: expected 0 < T <= 3600");
    const std::string solver = args.get("--solver", "fast");
    require(solver == "fast" || solver == "bonmin", "--solver: expected fast or bonmin");
    if (!one_shot) return serve(params, swing, budget);
    if (!args.has("--regions") || !args.has("--output")) {
      std::cerr << kUsage << "\n";
      return 2;
    }
    const RegionsFile file = read_regions(*args.get("--regions"), params.nominal_width_m);
    Problem problem;
    problem.regions = file.regions;
    if (args.has("--start")) {
      read_start(*args.get("--start"), &problem.start_left, &problem.start_right, &problem.first_foot);
    } else {
      require(file.start_left.has_value(), *args.get("--regions") + ": start: missing (and no --start given)");
      problem.start_left = *file.start_left;
      problem.start_right = *file.start_right;
    }
    if (args.has("--goal")) {
      problem.goal = read_goal(*args.get("--goal"));
    } else {
      require(file.goal.has_value(), *args.get("--regions") + ": goal: missing (and no --goal given)");
      problem.goal = *file.goal;
    }
    mark_start_soles(&problem, params);  // as the service does: the executor's stance soles
    std::vector<PlannedStep> previous;
    if (args.has("--previous")) previous = read_plan(*args.get("--previous")).steps;

    BonminOptions bonmin;  // the reference solver takes minutes, not the service's deadline
    bonmin.time_limit_s = args.has("--timeout-s") ? params.timeout_s : 60.0;
    Plan plan = solver == "bonmin" ? plan_footsteps_bonmin(problem, params, bonmin)
                                   : plan_footsteps(problem, params, previous.empty() ? nullptr : &previous);
    if (args.has("--refine")) {
      const Refinement refined = refine_plan_ipopt(problem, params, plan);
      log::info("Ipopt refinement: exact-trig cost ", refined.cost_before, " -> ", refined.cost_after, " (",
                refined.ipopt_status, ")");
      plan = refined.plan;
    }
    write_plan(*args.get("--output"), plan);
    if (args.has("--render")) render_plan_png(*args.get("--render"), problem, params, plan);
    log::info("status ", status_name(plan.status), ", ", plan.steps.size(), " steps, cost ", plan.cost, ", ",
              plan.solve_ms, " ms, ", plan.nodes, " nodes", plan.message.empty() ? "" : ": ", plan.message);
    const bool has_plan = plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible;
    return has_plan ? 0 : 1;
  } catch (const InvalidInput& e) {
    log::error(e.what());
    return 2;
  } catch (const ConfigError& e) {
    log::error(e.what());
    return 2;
  } catch (const std::invalid_argument& e) {
    log::error(e.what());
    return 2;
  }
}
