// PlannerParams from config/footstep_planner.yaml (keys as the struct's fields).
#pragma once

#include "foothold/common/config.hpp"
#include "foothold/footstep_planner/request_budget.hpp"
#include "foothold/footstep_planner/swing_profile.hpp"
#include "foothold/footstep_planner/types.hpp"

namespace foothold::footstep_planner {

/// Reads every present key over the defaults; throws ConfigError naming file and key on a
/// bad value (wrong type, non-positive length, inconsistent widths).
PlannerParams params_from_config(const Config& config);

/// Swing options from the `swing:` section (clearance_m, sole_margin_m), the sole's size
/// from `params`.
SwingOptions swing_options_from_config(const Config& config, const PlannerParams& params);

/// The live service's per-request budget from the `request:` section (budget_s,
/// min_timeout_s); absent, the budget is off and every request gets timeout_s.
RequestBudget request_budget_from_config(const Config& config);

}  // namespace foothold::footstep_planner
