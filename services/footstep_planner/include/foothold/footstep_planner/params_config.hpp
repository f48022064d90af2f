// PlannerParams from config/footstep_planner.yaml (keys as the struct's fields).
#pragma once

#include "foothold/common/config.hpp"
#include "foothold/footstep_planner/types.hpp"

namespace foothold::footstep_planner {

/// Reads every present key over the defaults; throws ConfigError naming file and key on a
/// bad value (wrong type, non-positive length, inconsistent widths).
PlannerParams params_from_config(const Config& config);

}  // namespace foothold::footstep_planner
