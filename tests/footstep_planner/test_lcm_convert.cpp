// DRC request -> planner -> DRC plan, without a network.
#include "foothold/common/geometry.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/footstep_planner/lcm_convert.hpp"
#include "foothold/footstep_planner/scenes.hpp"
#include "drc_messages.hpp"
#include "independent_check.hpp"

#include <gtest/gtest.h>

using namespace foothold;
using namespace foothold::footstep_planner;
using foothold::testing::rectangle_region;
using foothold::testing::stance_foot;

namespace {

drc::footstep_plan_request_t step_up_request() {
  drc::footstep_plan_request_t req{};
  req.utime = 123456;
  req.iris_regions = {rectangle_region(-0.5, 0.6, -0.6, 0.6, 0.0), rectangle_region(0.6, 2.0, -0.6, 0.6, 0.12)};
  req.num_iris_regions = 2;
  req.existing_steps = {stance_foot(0, 0.13, 0, false), stance_foot(0, -0.13, 0, true)};
  req.num_existing_steps = 2;
  req.goal_pos = to_position_3d(make_isometry(1.2, 0, 0.12, 0, 0, 0));
  return req;
}

}  // namespace

TEST(LcmConvert, RequestToPlanAndBack) {
  drc::footstep_plan_request_t req = step_up_request();
  req.params.leading_foot = drc::footstep_plan_params_t::LEAD_AUTO;  // 0 would mean LEAD_LEFT
  PlannerParams defaults;
  defaults.timeout_s = 3.0;
  PlannerParams params;
  const Problem problem = problem_from_request(req, defaults, &params);
  ASSERT_EQ(problem.regions.size(), 2u);
  EXPECT_EQ(problem.regions[1].polygon_W.size(), 4u);
  EXPECT_NEAR(problem.start_left.p_W.y(), 0.13, 1e-12);
  const Plan plan = plan_footsteps(problem, params);
  ASSERT_TRUE(plan.status == PlanStatus::kOptimal || plan.status == PlanStatus::kFeasible) << plan.message;
  EXPECT_EQ(independent_check(problem, params, plan.steps), "");
  const drc::footstep_plan_t msg = plan_to_message(req, problem, plan);
  EXPECT_EQ(msg.utime, req.utime);
  ASSERT_EQ(msg.num_steps, static_cast<int>(plan.steps.size()));
  ASSERT_EQ(msg.iris_region_assignments.size(), plan.steps.size());
  for (int i = 0; i < msg.num_steps; ++i) {
    const auto& f = msg.footsteps[i];
    EXPECT_EQ(f.is_right_foot, plan.steps[i].foot == Foot::kRight);
    EXPECT_EQ(f.infeasibility, 0.0);
    EXPECT_FALSE(f.is_in_contact);  // steps to take, not the stance
    EXPECT_NEAR(f.pos.translation.z, msg.iris_region_assignments[i] == 1 ? 0.12 : 0.0, 1e-9);
  }
  EXPECT_EQ(msg.iris_region_assignments.back(), 1);
  EXPECT_FALSE(problem.first_foot.has_value());  // LEAD_AUTO
}

TEST(LcmConvert, LeadingFootBecomesTheFirstFoot) {
  drc::footstep_plan_request_t req = step_up_request();
  PlannerParams defaults, params;
  req.params.leading_foot = drc::footstep_plan_params_t::LEAD_RIGHT;
  EXPECT_EQ(problem_from_request(req, defaults, &params).first_foot, Foot::kRight);
  req.params.leading_foot = drc::footstep_plan_params_t::LEAD_LEFT;
  EXPECT_EQ(problem_from_request(req, defaults, &params).first_foot, Foot::kLeft);
}

TEST(LcmConvert, RejectsBadRequests) {
  PlannerParams params;
  drc::footstep_plan_request_t req = step_up_request();
  req.existing_steps.pop_back();
  req.num_existing_steps = 1;
  EXPECT_THROW(problem_from_request(req, PlannerParams{}, &params), InvalidInput);
  req = step_up_request();
  req.iris_regions[0].lin_con.b[2] = std::nan("");
  try {
    problem_from_request(req, PlannerParams{}, &params);
    FAIL() << "NaN accepted";
  } catch (const InvalidInput& e) {
    EXPECT_NE(std::string(e.what()).find("iris_regions[0].lin_con.b"), std::string::npos) << e.what();
  }
  req = step_up_request();
  req.goal_pos.rotation.w = 3;  // not a unit quaternion
  EXPECT_THROW(problem_from_request(req, PlannerParams{}, &params), InvalidInput);
  req = step_up_request();
  req.iris_regions[1].lin_con.m_times_n = 5;
  EXPECT_THROW(problem_from_request(req, PlannerParams{}, &params), InvalidInput);
}
