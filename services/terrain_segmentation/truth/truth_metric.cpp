#include "truth_metric.hpp"

#include <algorithm>
#include <cmath>

#include "foothold/multisense_sim/lidar.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/terrain_segmentation/segmentation_service.hpp"

namespace foothold::terrain_segmentation {
namespace {

struct Piece {
  std::vector<Eigen::Vector2d> xy;
  Eigen::Vector2d lo, hi;
  Eigen::Vector3d normal;
  double d = 0;
  int region = -1;
  double height(const Eigen::Vector2d& q) const { return -(normal.x() * q.x() + normal.y() * q.y() + d) / normal.z(); }
};

// Convex polygon, either winding.
bool inside(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& q) {
  bool positive = false, negative = false;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d a = polygon[i], b = polygon[(i + 1) % polygon.size()];
    const double cross = (b - a).x() * (q - a).y() - (b - a).y() * (q - a).x();
    positive |= cross > 0;
    negative |= cross < 0;
    if (positive && negative) return false;
  }
  return polygon.size() >= 3;
}

// Distance from q to the nearest side of a convex polygon q lies in.
double inset(const std::vector<Eigen::Vector2d>& polygon, const Eigen::Vector2d& q) {
  double nearest = 1e300;
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d a = polygon[i], e = polygon[(i + 1) % polygon.size()] - a;
    const double length = e.norm();
    if (length > 0) nearest = std::min(nearest, std::abs(e.x() * (q - a).y() - e.y() * (q - a).x()) / length);
  }
  return nearest;
}

void bounds(const std::vector<Eigen::Vector2d>& polygon, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
  *lo = Eigen::Vector2d::Constant(1e300);
  *hi = -*lo;
  for (const Eigen::Vector2d& p : polygon) {
    *lo = lo->cwiseMin(p);
    *hi = hi->cwiseMax(p);
  }
}

// Calls fn(q) for the centre of every grid cell inside the polygon.
template <typename Fn>
void for_each_cell(const std::vector<Eigen::Vector2d>& polygon, double cell_m, Fn&& fn) {
  Eigen::Vector2d lo, hi;
  bounds(polygon, &lo, &hi);
  for (double x = std::floor(lo.x() / cell_m) * cell_m + 0.5 * cell_m; x < hi.x(); x += cell_m) {
    for (double y = std::floor(lo.y() / cell_m) * cell_m + 0.5 * cell_m; y < hi.y(); y += cell_m) {
      const Eigen::Vector2d q(x, y);
      if (inside(polygon, q)) fn(q);
    }
  }
}

}  // namespace

TruthFigures measure_against_truth(const terrain::World& world, const std::vector<PlanarRegion>& regions,
                                   const std::vector<Eigen::Vector3f>& points_W, const Eigen::Vector2d& stance_W,
                                   const TruthMetricOptions& options) {
  const double cell_area = options.cell_m * options.cell_m;
  const double min_cos = std::cos(options.bleed_deg * M_PI / 180.0);
  std::vector<Piece> pieces;
  TruthFigures figures;
  for (std::size_t r = 0; r < regions.size(); ++r) {
    const PlanarRegion& region = regions[r];
    if (region.convex_pieces.empty()) continue;
    RegionBleed bleed;
    bleed.region = static_cast<int>(r);
    bleed.ground = region.is_ground;
    bleed.centre = region.rectangle_center;
    for (const Polygon3& polygon : region.convex_pieces) {
      Piece piece;
      for (const Eigen::Vector3f& v : polygon) piece.xy.push_back(v.head<2>().cast<double>());
      bounds(piece.xy, &piece.lo, &piece.hi);
      piece.normal = region.normal.cast<double>();
      piece.d = region.d;
      piece.region = static_cast<int>(r);
      // Bleed: where the piece's height is not the terrain's top.
      bool over_hole = false;
      for_each_cell(piece.xy, options.cell_m, [&](const Eigen::Vector2d& q) {
        bleed.piece_area_m2 += cell_area;
        if (inset(piece.xy, q) < options.bleed_inset_m) return;
        terrain::RayHit hit;
        const bool found = world.surface_below(q.x(), q.y(), 100.0, &hit);
        const double top = found ? hit.point_W.z() : world.course().ground_z;
        if (piece.height(q) - top >= options.hole_depth_m) {
          bleed.over_hole_m2 += cell_area;
          over_hole = true;
        }
        const double tilt_cos = found ? hit.normal_W.dot(piece.normal) : piece.normal.z();
        if (std::abs(piece.height(q) - top) > options.bleed_m || tilt_cos < min_cos) bleed.bleed_m2 += cell_area;
      });
      bleed.pieces_over_hole += over_hole;
      pieces.push_back(std::move(piece));
    }
    (bleed.ground ? figures.ground_bleed_m2 : figures.bleed_m2) += bleed.bleed_m2;
    if (!bleed.ground) {
      figures.over_hole_m2 += bleed.over_hole_m2;
      figures.pieces_over_hole += bleed.pieces_over_hole;
    }
    figures.regions.push_back(bleed);
  }

  const double max_cos = std::cos(options.walkable_slope_deg * M_PI / 180.0);
  for (const terrain::Face& face : world.walkable_faces(options.walkable_slope_deg, 1.0)) {
    if (face.box < 0 || face.normal_W.z() < max_cos) continue;
    TopCoverage top;
    top.box = face.box;
    for (const Eigen::Vector3d& v : face.polygon_W) top.centre_W += v / static_cast<double>(face.polygon_W.size());
    if ((top.centre_W.head<2>() - stance_W).norm() > options.radius_m) continue;
    top.slope_deg = std::acos(std::min(1.0, face.normal_W.z())) * 180.0 / M_PI;
    std::vector<Eigen::Vector2d> xy;
    for (const Eigen::Vector3d& v : face.polygon_W) xy.push_back(v.head<2>());
    Eigen::Vector2d lo, hi;
    bounds(xy, &lo, &hi);
    std::vector<const Piece*> near;
    for (const Piece& piece : pieces) {
      if ((piece.lo.array() <= hi.array()).all() && (piece.hi.array() >= lo.array()).all()) near.push_back(&piece);
    }
    const auto height = [&](const Eigen::Vector2d& q) {
      return -(face.normal_W.x() * q.x() + face.normal_W.y() * q.y() + face.offset) / face.normal_W.z();
    };
    for_each_cell(xy, options.cell_m, [&](const Eigen::Vector2d& q) {
      top.area_m2 += cell_area;
      const double z = height(q);
      for (const Piece* piece : near) {
        if (std::abs(piece->height(q) - z) <= options.on_plane_m && inside(piece->xy, q)) {
          top.covered_m2 += cell_area;
          break;
        }
      }
    });
    for (const Eigen::Vector3f& p : points_W) {
      const Eigen::Vector2d q = p.head<2>().cast<double>();
      if ((q.array() >= lo.array()).all() && (q.array() <= hi.array()).all() && std::abs(p.z() - height(q)) <= options.on_plane_m &&
          inside(xy, q)) {
        ++top.points;
      }
    }
    if (top.area_m2 <= 0) continue;  // only slivers of it are uncovered
    figures.top_area_m2 += top.area_m2;
    figures.covered_m2 += top.covered_m2;
    figures.tops.push_back(top);
  }
  return figures;
}

SimulatedSweep simulate_lidar_sweep(const terrain::World& world, double x, double y, double yaw_rad, uint64_t seed) {
  namespace fm = multisense_sim;
  const fm::SimOptions sim = fm::SimOptions::defaults();
  SimulatedSweep sweep;
  sweep.X_WS = fm::stance_on_course(world, sim.robot, x, y, yaw_rad);
  const Eigen::Isometry3d X_WP = fm::pelvis_from_stance(sim.robot, sweep.X_WS);
  sweep.viewpoint_W = (X_WP * ServiceOptions{}.sensor_in_pelvis_m).cast<float>();
  for (const fm::ScanLine& line : fm::simulate_sweep(world, sim, X_WP, 1'700'000'000'000'000, seed)) {
    for (std::size_t b = 0; b < line.labels.size(); ++b) {
      if (line.labels[b] == fm::kSurface || line.labels[b] == fm::kFlying) sweep.points_W.push_back(line.points_W[b]);
    }
  }
  return sweep;
}

}  // namespace foothold::terrain_segmentation
