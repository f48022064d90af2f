#include "foothold/footstep_planner/request_budget.hpp"

#include <algorithm>

namespace foothold::footstep_planner {

double request_timeout_s(int64_t request_utime, int64_t now_utime, const RequestBudget& budget, double timeout_s) {
  constexpr int64_t kTrusted_us = 10'000'000;
  const int64_t elapsed_us = now_utime - request_utime;
  if (budget.budget_s <= 0.0 || elapsed_us < 0 || elapsed_us > kTrusted_us) return timeout_s;
  const double left_s = budget.budget_s - 1e-6 * static_cast<double>(elapsed_us);
  return std::min(timeout_s, std::max(left_s, budget.min_timeout_s));
}

}  // namespace foothold::footstep_planner
