// The live service's deadline per request: what segmentation already took of the re-plan's
// budget comes off the planner's time, within limits, and only on a clock it can trust.
#include "foothold/footstep_planner/params_config.hpp"
#include "foothold/footstep_planner/request_budget.hpp"

#include <gtest/gtest.h>

#include <fstream>

namespace foothold::footstep_planner {
namespace {

constexpr int64_t kNow_us = 1'797'000'000'000'000;

TEST(RequestBudget, TimeSpentBeforeTheRequestComesOffThePlannersDeadline) {
  const RequestBudget budget{0.19, 0.05};
  // Regions prepared ahead (1 ms): the configured deadline stands.
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us - 1'000, kNow_us, budget, 0.15), 0.15);
  // Segmentation took 90 ms: 100 ms are left for the plan.
  EXPECT_NEAR(request_timeout_s(kNow_us - 90'000, kNow_us, budget, 0.15), 0.10, 1e-9);
  // Past the budget the planner still gets its minimum, not nothing.
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us - 180'000, kNow_us, budget, 0.15), 0.05);
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us - 900'000, kNow_us, budget, 0.15), 0.05);
}

TEST(RequestBudget, AClockItCannotTrustOrNoBudgetLeavesTheDeadline) {
  const RequestBudget budget{0.19, 0.05};
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us + 5'000, kNow_us, budget, 0.15), 0.15);      // ahead: another clock
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us - 60'000'000, kNow_us, budget, 0.15), 0.15); // a replayed log
  EXPECT_DOUBLE_EQ(request_timeout_s(42, kNow_us, budget, 0.15), 0.15);                   // a hand-made request
  EXPECT_DOUBLE_EQ(request_timeout_s(kNow_us - 90'000, kNow_us, RequestBudget{}, 0.15), 0.15);
}

TEST(RequestBudget, TheShippedConfigKeepsARePlanWithinTheLatencyGoal) {
  const Config config = Config::load(FOOTHOLD_SOURCE_DIR "/config/footstep_planner.yaml");
  const RequestBudget budget = request_budget_from_config(config);
  const PlannerParams params = params_from_config(config);
  EXPECT_GT(budget.budget_s, params.timeout_s);  // prepared regions leave the whole deadline
  EXPECT_LE(budget.budget_s, 0.2);               // issue 11: re-plan p95 <= 200 ms
  EXPECT_LT(budget.min_timeout_s, params.timeout_s);
}

TEST(RequestBudget, ABadBudgetNamesItsKey) {
  const std::string path = ::testing::TempDir() + "/budget.yaml";
  std::ofstream(path) << "request:\n  budget_s: -1\n";
  try {
    request_budget_from_config(Config::load(path));
    FAIL() << "a negative budget was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("request.budget_s"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace foothold::footstep_planner
