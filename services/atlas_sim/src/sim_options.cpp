#include <cmath>

#include "foothold/atlas_sim/stepping_sim.hpp"
#include "foothold/common/config.hpp"

namespace foothold::atlas_sim {
namespace {

void read_positive(const Config& config, const std::string& key, double* value) {
  *value = config.get<double>(key, *value);
  if (!(std::isfinite(*value) && *value > 0.0)) config.fail(key, "must be a positive number");
}

void read_non_negative(const Config& config, const std::string& key, double* value) {
  *value = config.get<double>(key, *value);
  if (!(std::isfinite(*value) && *value >= 0.0)) config.fail(key, "must be a number >= 0");
}

void read_count(const Config& config, const std::string& key, int min, int* value) {
  *value = config.get<int>(key, *value);
  if (*value < min) config.fail(key, "must be an integer >= " + std::to_string(min));
}

}  // namespace

SimOptions load_sim_options(const Config& config) {
  SimOptions o;
  ContactOptions& c = o.contact;
  read_positive(config, "contact.sole_length_m", &c.sole_length_m);
  read_positive(config, "contact.sole_width_m", &c.sole_width_m);
  read_count(config, "contact.samples_along", 2, &c.samples_along);
  read_count(config, "contact.samples_across", 2, &c.samples_across);
  read_positive(config, "contact.foot_height_m", &c.foot_height_m);
  read_non_negative(config, "contact.swing_clearance_m", &c.swing_clearance_m);
  read_non_negative(config, "contact.swing_shrink_m", &c.swing_shrink_m);
  read_count(config, "contact.swing_samples", 2, &c.swing_samples);

  ReachLimits& r = o.reach;
  read_positive(config, "reach.max_forward_m", &r.max_forward_m);
  read_positive(config, "reach.max_backward_m", &r.max_backward_m);
  read_non_negative(config, "reach.min_width_m", &r.min_width_m);
  read_positive(config, "reach.max_width_m", &r.max_width_m);
  read_positive(config, "reach.max_step_up_m", &r.max_step_up_m);
  read_positive(config, "reach.max_step_down_m", &r.max_step_down_m);
  double max_yaw_deg = r.max_yaw_change_rad * 180.0 / M_PI;
  read_positive(config, "reach.max_yaw_change_deg", &max_yaw_deg);
  r.max_yaw_change_rad = max_yaw_deg * M_PI / 180.0;
  if (r.min_width_m >= r.max_width_m) config.fail("reach.min_width_m", "must be below reach.max_width_m");

  read_positive(config, "fall.min_support_fraction", &o.min_support_fraction);
  if (o.min_support_fraction > 1.0) config.fail("fall.min_support_fraction", "must be in (0, 1]");
  read_positive(config, "fall.max_slope_deg", &o.max_slope_deg);

  read_positive(config, "timing.default_swing_s", &o.default_swing_s);
  read_positive(config, "timing.default_transfer_s", &o.default_transfer_s);
  read_positive(config, "timing.min_swing_s", &o.min_swing_s);
  read_positive(config, "timing.min_transfer_s", &o.min_transfer_s);
  if (o.default_swing_s < o.min_swing_s) config.fail("timing.default_swing_s", "is below timing.min_swing_s");
  if (o.default_transfer_s < o.min_transfer_s)
    config.fail("timing.default_transfer_s", "is below timing.min_transfer_s");
  read_positive(config, "timing.default_swing_height_m", &o.default_swing_height_m);
  read_positive(config, "timing.max_swing_height_m", &o.max_swing_height_m);
  read_count(config, "timing.max_queue", 1, &o.max_queue);

  read_positive(config, "body.stance_width_m", &o.stance_width_m);
  read_positive(config, "body.pelvis_height_m", &o.pelvis_height_m);
  read_non_negative(config, "body.weight_shift", &o.weight_shift);
  if (o.weight_shift > 1.0) config.fail("body.weight_shift", "must be in [0, 1]");

  o.drift_enabled = config.get<bool>("drift.enabled", o.drift_enabled);
  read_non_negative(config, "drift.per_m", &o.drift_per_m);
  double yaw_deg = o.drift_yaw_rad_per_m * 180.0 / M_PI;
  read_non_negative(config, "drift.yaw_deg_per_m", &yaw_deg);
  o.drift_yaw_rad_per_m = yaw_deg * M_PI / 180.0;
  return o;
}

}  // namespace foothold::atlas_sim
