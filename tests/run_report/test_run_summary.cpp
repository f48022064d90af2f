#include <gtest/gtest.h>

#include <drc/footstep_plan_t.hpp>
#include <foothold/atlas_behavior_state_t.hpp>
#include <foothold/atlas_robot_state_t.hpp>
#include <foothold/atlas_step_feedback_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/replan_latency_t.hpp>

#include "foothold/common/eventlog.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/run_report/run_summary.hpp"

namespace foothold::run_report {
namespace {

foothold::atlas_robot_state_t state(double left_x, double right_x, bool left_contact, bool right_contact) {
  foothold::atlas_robot_state_t s{};
  s.pelvis = to_position_3d(make_isometry(0.5 * (left_x + right_x), 0, 0.85, 0, 0, 0));
  s.left_foot = to_position_3d(make_isometry(left_x, 0.13, 0, 0, 0, 0));
  s.right_foot = to_position_3d(make_isometry(right_x, -0.13, 0, 0, 0, 0));
  s.left_contact = left_contact;
  s.right_contact = right_contact;
  s.num_joints = 0;
  return s;
}

foothold::replan_latency_t replan(int64_t t0, int8_t outcome, int32_t for_step_index = 3) {
  foothold::replan_latency_t r{};
  r.for_step_index = for_step_index;
  r.liftoff_utime = t0;
  r.snapshot_utime = t0 + 5'000;
  r.regions_utime = t0 + 45'000;
  r.plan_utime = t0 + 65'000;
  r.commit_utime = outcome == foothold::replan_latency_t::OUTCOME_COMMITTED ? t0 + 66'000 : 0;
  r.outcome = outcome;
  r.detail = outcome == foothold::replan_latency_t::OUTCOME_COMMITTED ? "committed" : "the planner did not answer in time";
  return r;
}

TEST(RunSummary, CountsStepsFallsAndReplanLatencies) {
  const std::string path = ::testing::TempDir() + "/foothold_run_summary.lcmlog";
  {
    LogWriter log(path);
    int64_t t = 1'000'000;
    drc::footstep_plan_t plan{};
    drc::footstep_t step{};
    step.pos = to_position_3d(make_isometry(0.25, 0.13, 0, 0, 0, 0));
    plan.footsteps = {step};
    plan.num_steps = 1;
    plan.iris_region_assignments = {0};
    log.write("COMMITTED_FOOTSTEP_PLAN", t, plan);
    log.write("ATLAS_STATE", t, state(0, 0, true, true));
    log.write("ATLAS_STATE", t += 100'000, state(0, 0, false, true));  // left lifts off
    log.write("ATLAS_STATE", t += 600'000, state(0.25, 0, true, true));  // and lands
    foothold::atlas_step_feedback_t fb{};
    fb.event = foothold::atlas_step_feedback_t::EVENT_TOUCHDOWN;
    fb.event_step_index = 0;
    log.write("ATLAS_STEP_FEEDBACK", t, fb);
    log.write("ATLAS_STEP_FEEDBACK", t, fb);  // repeated event messages count once
    log.write("REPLAN_LATENCY", t, replan(t, foothold::replan_latency_t::OUTCOME_COMMITTED));
    log.write("REPLAN_LATENCY", t, replan(t, foothold::replan_latency_t::OUTCOME_MISSED_DEADLINE));
    // The first plan, from a standstill, waited 6 s for a sweep: not a re-plan at lift-off.
    foothold::replan_latency_t first = replan(t - 6'000'000, foothold::replan_latency_t::OUTCOME_COMMITTED, -1);
    first.commit_utime = t;
    log.write("REPLAN_LATENCY", t, first);
    foothold::planar_region_list_t regions{};
    regions.request_id = 4;
    regions.n_regions = 1;
    foothold::planar_region_t r{};
    r.n_hull = 3;
    r.hull = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    regions.regions = {r};
    log.write("TERRAIN_REGIONS", t, regions);
    foothold::atlas_behavior_state_t fallen{};
    fallen.behavior = foothold::atlas_behavior_state_t::BEHAVIOR_FALLEN;
    fallen.fall_count = 1;
    fallen.fall_reason = "support 40 % of the sole";
    log.write("ATLAS_BEHAVIOR_STATE", t += 10'000, fallen);
    log.write("ATLAS_BEHAVIOR_STATE", t += 10'000, fallen);  // latched: still one fall
    log.write_raw("ATLAS_STATE", t, "garbage!", 8);
  }
  const RunSummary s = summarize_log(path);
  EXPECT_EQ(s.steps, 1);
  ASSERT_EQ(s.executed.size(), 1u);
  EXPECT_NEAR(s.executed[0].position_W.x(), 0.25, 1e-9);
  EXPECT_FALSE(s.executed[0].right);
  ASSERT_EQ(s.falls.size(), 1u);
  EXPECT_EQ(s.falls[0].reason, "support 40 % of the sole");
  EXPECT_EQ(s.replans, 3);
  EXPECT_EQ(s.committed, 2);
  EXPECT_EQ(s.missed_replans, 1);
  ASSERT_EQ(s.replan_ms.size(), 1u) << "the standstill plan counted as a re-plan at lift-off";
  ASSERT_EQ(s.standstill_plan_ms.size(), 1u);
  EXPECT_NEAR(s.standstill_plan_ms[0], 6000.0, 1e-9);
  EXPECT_NEAR(s.replan_ms[0], 66.0, 1e-9);
  EXPECT_NEAR(s.segmentation_ms[0], 40.0, 1e-9);
  EXPECT_NEAR(s.planning_ms[0], 20.0, 1e-9);
  EXPECT_EQ(s.regions_per_snapshot, std::vector<double>{1});
  EXPECT_EQ(s.planned.size(), 1u);
  EXPECT_EQ(s.undecodable, 1u);
  EXPECT_NEAR(s.duration_s, 0.7, 1e-9);
  EXPECT_NEAR(s.final_stance_W.x(), 0.125, 1e-9);
}

TEST(RunSummary, Percentiles) {
  const Percentiles p = percentiles({5, 1, 4, 2, 3});
  EXPECT_DOUBLE_EQ(p.p50, 3);
  EXPECT_DOUBLE_EQ(p.max, 5);
  EXPECT_DOUBLE_EQ(p.p95, 4.8);
  EXPECT_EQ(percentiles({}).count, 0u);
}

}  // namespace
}  // namespace foothold::run_report
