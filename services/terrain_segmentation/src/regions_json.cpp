#include "foothold/terrain_segmentation/regions_json.hpp"

#include <nlohmann/json.hpp>

#include <fstream>
#include <stdexcept>

namespace foothold::terrain_segmentation {
namespace {

nlohmann::json to_json(const Polygon3& polygon) {
  nlohmann::json out = nlohmann::json::array();
  for (const Eigen::Vector3f& p : polygon) out.push_back({p.x(), p.y(), p.z()});
  return out;
}

}  // namespace

std::string regions_to_json(const SegmentationResult& result) {
  nlohmann::json regions = nlohmann::json::array();
  for (const PlanarRegion& region : result.regions) {
    nlohmann::json pieces = nlohmann::json::array();
    for (const Polygon3& piece : region.convex_pieces) pieces.push_back(to_json(piece));
    regions.push_back({{"id", region.id},
                       {"plane", {region.normal.x(), region.normal.y(), region.normal.z(), region.d}},
                       {"num_points", region.num_points},
                       {"rms_m", region.rms_m},
                       {"hull", to_json(region.hull)},
                       {"rectangle", to_json(region.rectangle)},
                       {"convex_pieces", pieces}});
  }
  const StageTimes& t = result.timing_ms;
  const nlohmann::json timing = {{"voxel", t.voxel},   {"ground", t.ground},     {"normals", t.normals},
                                 {"filter", t.filter}, {"grow", t.grow},         {"polygons", t.polygons},
                                 {"total", t.total}};
  return nlohmann::json{{"regions", regions}, {"timing_ms", timing}}.dump();
}

void write_regions_json(const std::string& path, const SegmentationResult& result) {
  std::ofstream out(path);
  if (!out) throw std::runtime_error(path + ": cannot open for writing");
  out << regions_to_json(result) << '\n';
  if (!out) throw std::runtime_error(path + ": write failed");
}

}  // namespace foothold::terrain_segmentation
