// How long the live service may plan one request. A continuously walking robot wants each
// re-plan (regions, then a plan) within one latency budget (issue 11: 200 ms p95); the task
// executor stamps a request with the moment its re-plan asked for regions, so the time that
// segmentation took comes off the planner's deadline.
#pragma once

#include <cstdint>

namespace foothold::footstep_planner {

struct RequestBudget {
  double budget_s = 0.0;       // a plan is due this long after the request's utime; 0: off
  double min_timeout_s = 0.05; // however late the request, the planner gets this long
};

/// timeout_s, shortened to what is left of budget.budget_s since request_utime (both in
/// microseconds on this host's clock), never below budget.min_timeout_s. A utime ahead of
/// now or more than 10 s old (another host's clock, a replayed log) says nothing about the
/// chain: timeout_s.
double request_timeout_s(int64_t request_utime, int64_t now_utime, const RequestBudget& budget, double timeout_s);

}  // namespace foothold::footstep_planner
