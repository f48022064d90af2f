// lidar-filter's options from YAML (config/lidar_filter.yaml documents every key).
#pragma once

#include <string>

#include "foothold/common/config.hpp"
#include "foothold/lidar_filter/sweep_builder.hpp"

namespace foothold::lidar_filter {

/// Reads the options; absent keys keep the defaults of SweepOptions. Throws ConfigError
/// naming file and key.
SweepOptions load_options(const Config& config);

/// The head chain under head.pelvis_to_head, head.head_to_pre_spindle, head.spindle_to_laser
/// ({xyz: [m], rpy_deg: [deg]} each, identity when absent): the keys multisense_sim.yaml
/// uses, so the two files can be compared.
LaserExtrinsics load_extrinsics(const Config& config);

/// The same keys read over `base`: a key that is absent keeps base's transform. For a
/// MultiSense overlay that moves only the neck (config/walking/multisense_stereo.yaml).
LaserExtrinsics load_extrinsics(const Config& config, const LaserExtrinsics& base);

/// "angle" | "range_delta" | "off"; throws std::invalid_argument otherwise.
FlyingMethod parse_flying_method(const std::string& name);

}  // namespace foothold::lidar_filter
