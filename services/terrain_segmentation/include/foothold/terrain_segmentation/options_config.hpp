// SegmentationOptions from YAML (config/terrain_segmentation.yaml); absent keys keep the
// documented defaults.
#pragma once

#include <foothold/common/config.hpp>

#include "foothold/terrain_segmentation/options.hpp"

namespace foothold::terrain_segmentation {

/// Reads the keys under `segmentation.` (threads, voxel.leaf_m, normals.inlier_m, ...).
/// Throws ConfigError naming file, line and key for a wrong type or an out-of-range value.
SegmentationOptions options_from_config(const Config& config);

}  // namespace foothold::terrain_segmentation
