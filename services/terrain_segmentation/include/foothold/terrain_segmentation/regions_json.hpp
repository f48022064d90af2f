// regions.json, the one-shot output other tools read:
//   {"regions":[{"id":0,"plane":[nx,ny,nz,d],"num_points":n,"rms_m":r,"hull":[[x,y,z],...],
//     "rectangle":[[x,y,z]x4],"convex_pieces":[[[x,y,z],...],...]}],
//    "timing_ms":{"voxel":..,"ground":..,"normals":..,"filter":..,"grow":..,"polygons":..,"total":..}}
// In the input cloud's frame, metres; unit normals pointing up, n . p + d = 0; polygons
// counter-clockwise seen from above.
#pragma once

#include <string>

#include "foothold/terrain_segmentation/planar_region.hpp"

namespace foothold::terrain_segmentation {

std::string regions_to_json(const SegmentationResult& result);
/// Throws std::runtime_error "PATH: ..." when the file cannot be written.
void write_regions_json(const std::string& path, const SegmentationResult& result);

}  // namespace foothold::terrain_segmentation
