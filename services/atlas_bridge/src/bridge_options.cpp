#include <cmath>

#include "foothold/atlas_bridge/step_bridge.hpp"
#include "foothold/common/config.hpp"

namespace foothold::atlas_bridge {
namespace {

void read_positive(const Config& config, const std::string& key, double* value) {
  *value = config.get<double>(key, *value);
  if (!(std::isfinite(*value) && *value > 0.0)) config.fail(key, "must be a positive number");
}

}  // namespace

BridgeOptions load_bridge_options(const Config& config) {
  BridgeOptions o;
  StepLimits& r = o.limits;
  read_positive(config, "limits.max_forward_m", &r.max_forward_m);
  read_positive(config, "limits.max_backward_m", &r.max_backward_m);
  r.min_width_m = config.get<double>("limits.min_width_m", r.min_width_m);
  if (!(std::isfinite(r.min_width_m) && r.min_width_m >= 0.0)) config.fail("limits.min_width_m", "must be a number >= 0");
  read_positive(config, "limits.max_width_m", &r.max_width_m);
  if (r.min_width_m >= r.max_width_m) config.fail("limits.min_width_m", "must be below limits.max_width_m");
  read_positive(config, "limits.max_step_up_m", &r.max_step_up_m);
  read_positive(config, "limits.max_step_down_m", &r.max_step_down_m);
  double yaw_deg = r.max_yaw_change_rad * 180.0 / M_PI;
  read_positive(config, "limits.max_yaw_change_deg", &yaw_deg);
  r.max_yaw_change_rad = yaw_deg * M_PI / 180.0;

  o.max_plan_steps = config.get<int>("max_plan_steps", o.max_plan_steps);
  if (o.max_plan_steps < 1) config.fail("max_plan_steps", "must be at least 1");
  read_positive(config, "state_timeout_s", &o.state_timeout_s);
  read_positive(config, "standing_announce_period_s", &o.standing_announce_period_s);

  read_positive(config, "timing.swing_s", &o.swing_s);
  read_positive(config, "timing.transfer_s", &o.transfer_s);
  read_positive(config, "timing.swing_height_m", &o.swing_height_m);
  read_positive(config, "timing.min_swing_s", &o.min_swing_s);
  read_positive(config, "timing.min_transfer_s", &o.min_transfer_s);
  if (o.swing_s < o.min_swing_s) config.fail("timing.swing_s", "is below timing.min_swing_s");
  if (o.transfer_s < o.min_transfer_s) config.fail("timing.transfer_s", "is below timing.min_transfer_s");
  return o;
}

}  // namespace foothold::atlas_bridge
