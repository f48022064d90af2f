// A picture of a segmentation, for a person to judge at a glance.
#pragma once

#include <opencv2/core.hpp>

#include <string>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

/// Top view, looking down the up axis: downsampled points coloured by region (ground dark
/// grey, points in no region light grey), each region's convex pieces outlined in its colour,
/// its hull in white, its rectangle in yellow with the X edge thicker, and its id. The image
/// spans the points at max_side_px on the longer side. BGR, 8 bit.
cv::Mat render_top_view(const SegmentationResult& result, int max_side_px = 1400);
/// Writes render_top_view as a PNG (the path must end in .png); throws
/// std::runtime_error "PATH: ..." on failure.
void write_render(const std::string& path, const SegmentationResult& result);

}  // namespace foothold::terrain_segmentation
