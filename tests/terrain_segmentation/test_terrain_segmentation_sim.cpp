// Terrain segmentation against the simulator's truth: a LIDAR sweep of a shipped course made
// in-process by the multisense-sim library, segmented, and every region compared with the
// course's true block tops.
//
// What counts:
//  - True surfaces. The course's walkable faces (multisense-sim's walkable_surfaces: uncovered
//    block tops, and the ground). Faces of one plane (normals within 1 deg, offsets within
//    1 cm) that touch (within 3 cm: the pallets' 1 cm gaps) form one true surface: no sensor
//    with centimetre noise sees such a gap, so one region over them is right, while a region
//    over faces of another height or tilt is a merge.
//  - Visible. A true surface is visible when the sweep has at least kMinReturns returns on
//    it and those returns cover at least kMinCoverage of its area (a return within 3 cm of a
//    2 cm cell covers it). A half-occluded or grazed block top is not visible: no polygon of
//    its points can reach IoU 0.8 against the whole face.
//  - The input. The sweep's surface returns in the world frame (up = +z): flying points and
//    self-observations are what lidar-filter removes before segmentation (its own tests
//    measure that), so they are dropped here by the simulator's label.
//  - Found. A visible true surface is found when exactly one region covers more than 10 % of
//    it (not split), that region covers no more than 10 % of its own area on other true
//    surfaces (not merged), its normal is within 2 deg of the surface's, and the IoU of the
//    region's convex pieces (what the planner steps on) with the surface is at least 0.8
//    (top view, 1 cm raster). The IoU of its hull is printed too.
//  - Recall = found / visible. Precision = regions lying on one true surface (at least 90 %
//    of their area, normal within 2 deg) / regions.
#include <gtest/gtest.h>

#include <foothold/common/config.hpp>
#include <foothold/common/terrain_course.hpp>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <unordered_map>
#include <numeric>
#include <optional>
#include <string>
#include <vector>

#include "foothold/multisense_sim/lidar.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"
#include "foothold/multisense_sim/truth.hpp"
#include "foothold/terrain_segmentation/options_config.hpp"
#include "foothold/terrain_segmentation/segmentation_service.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"

namespace foothold::terrain_segmentation {
namespace {

namespace fm = foothold::multisense_sim;

constexpr double kPi = 3.14159265358979323846;
constexpr int kMinReturns = 150;
constexpr double kMinCoverage = 0.9;
constexpr double kCell = 0.01;  // raster of the area comparisons, metres
// The near field: where the next steps go, and where the sweep is dense.
constexpr double kNearRange_m = 2.5;
// The walking corridor: the footstep planner keeps the feet within about 0.6 m of the line
// from start to goal (the courses' y = 0). The DRC pallets' outer rows (|y| 0.8 to 1.2 m)
// lie outside it.
constexpr double kCorridor_m = 0.8;

// A top-view shape on the raster: a mask over a bounding box of cells.
struct Shape {
  cv::Rect box;
  cv::Mat mask;  // CV_8U, 255 inside
  double area() const { return cv::countNonZero(mask) * kCell * kCell; }
};

class Raster {
 public:
  explicit Raster(const Eigen::AlignedBox3d& bounds) : origin_(bounds.min().head<2>()) {
    const Eigen::Vector2d extent = bounds.max().head<2>() - origin_;
    size_ = cv::Size(static_cast<int>(extent.x() / kCell) + 1, static_cast<int>(extent.y() / kCell) + 1);
  }
  cv::Point cell(const Eigen::Vector3d& p) const {
    return cv::Point(static_cast<int>(std::lround((p.x() - origin_.x()) / kCell)),
                     static_cast<int>(std::lround((p.y() - origin_.y()) / kCell)));
  }
  Shape fill(const std::vector<std::vector<Eigen::Vector3d>>& polygons) const {
    std::vector<std::vector<cv::Point>> cells;
    for (const auto& polygon : polygons) {
      std::vector<cv::Point> c;
      for (const Eigen::Vector3d& p : polygon) c.push_back(cell(p));
      if (c.size() >= 3) cells.push_back(c);
    }
    return draw([&](cv::Mat* m, cv::Point offset) { cv::fillPoly(*m, cells, 255, cv::LINE_8, 0, offset); }, cells);
  }
  Shape discs(const std::vector<Eigen::Vector3d>& points, double radius_m) const {
    std::vector<std::vector<cv::Point>> cells(1);
    const int r = static_cast<int>(std::lround(radius_m / kCell));
    for (const Eigen::Vector3d& p : points) {
      const cv::Point c = cell(p);
      cells[0].push_back(c + cv::Point(-r, -r));
      cells[0].push_back(c + cv::Point(r, r));
    }
    return draw([&](cv::Mat* m, cv::Point offset) {
      for (const Eigen::Vector3d& p : points) cv::circle(*m, cell(p) + offset, r, 255, cv::FILLED);
    }, cells);
  }
  static double overlap(const Shape& a, const Shape& b) {
    const cv::Rect common = a.box & b.box;
    if (common.empty()) return 0.0;
    const cv::Mat ma = a.mask(common - a.box.tl()), mb = b.mask(common - b.box.tl());
    return cv::countNonZero(ma & mb) * kCell * kCell;
  }
  static Shape unite(const Shape& a, const Shape& b) {
    Shape out;
    out.box = a.box | b.box;
    out.mask = cv::Mat::zeros(out.box.size(), CV_8U);
    a.mask.copyTo(out.mask(a.box - out.box.tl()), a.mask);
    b.mask.copyTo(out.mask(b.box - out.box.tl()), b.mask);
    return out;
  }

 private:
  template <class Draw>
  Shape draw(Draw&& draw_into, const std::vector<std::vector<cv::Point>>& cells) const {
    Shape s;
    std::vector<cv::Point> all;
    for (const auto& c : cells) all.insert(all.end(), c.begin(), c.end());
    if (all.empty()) {
      s.box = cv::Rect(0, 0, 1, 1);
      s.mask = cv::Mat::zeros(1, 1, CV_8U);
      return s;
    }
    s.box = cv::boundingRect(all) + cv::Size(1, 1);
    s.mask = cv::Mat::zeros(s.box.size(), CV_8U);
    draw_into(&s.mask, -s.box.tl());
    return s;
  }
  Eigen::Vector2d origin_;
  cv::Size size_;
};

double angle_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::acos(std::clamp(a.normalized().dot(b.normalized()), -1.0, 1.0)) * 180.0 / kPi;
}

struct TrueSurface {
  std::vector<int> faces;     // indices into walkable_surfaces()
  Eigen::Vector4d plane;      // of the first face
  bool ground = false;
  Shape shape;
  std::vector<Eigen::Vector3d> returns;
  double coverage = 0;
  bool visible = false;
};

struct Figures {
  int visible = 0, found = 0, regions = 0, on_surface = 0;
  int near_visible = 0, near_found = 0;  // surfaces within kNearRange_m of the sensor
  double worst_iou = 1, worst_normal_deg = 0;
  double segmentation_ms = 0;
  // Regions on a block top within kNearRange_m: how far their polygons reach past the true
  // face (top view), and their points whose beam hit another face.
  int near_regions = 0;
  double near_piece_overshoot_m = 0, near_hull_overshoot_m = 0;
  int near_foreign_points = 0;       // beam on another face (a block top, a riser, the ground)
  int near_across_crease_points = 0; // ... lying over another true top, over 2 cm past its own
  // The same within kCorridor_m of the sensor's line of travel (its x axis).
  double corridor_piece_overshoot_m = 0;
  int corridor_across_crease_points = 0;
};

// Top-view distance from p to a convex CCW polygon (0 inside).
double distance_outside(const Eigen::Vector2d& p, const std::vector<Eigen::Vector3d>& polygon) {
  bool inside = true;
  double best = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < polygon.size(); ++i) {
    const Eigen::Vector2d a = polygon[i].head<2>(), b = polygon[(i + 1) % polygon.size()].head<2>();
    const Eigen::Vector2d e = b - a;
    if (e.x() * (p - a).y() - e.y() * (p - a).x() < 0) inside = false;
    const double t = std::clamp((p - a).dot(e) / std::max(e.squaredNorm(), 1e-18), 0.0, 1.0);
    best = std::min(best, (a + t * e - p).norm());
  }
  return inside ? 0.0 : best;
}

// A return's true surface: an index into the true surfaces, or these.
constexpr int kOtherFace = -3;  // a riser or side face (not walkable)
constexpr int kNoTruth = -4;

Figures evaluate_sweep(const std::string& course_file, double x, double y, double yaw_deg,
                       const SegmentationOptions& options = SegmentationOptions{}, bool with_viewpoint = true) {
  const terrain::World world(terrain::load_course(config_path("terrain/" + course_file)));
  const fm::SimOptions sim = fm::SimOptions::defaults();
  const Eigen::Isometry3d X_WS = fm::stance_on_course(world, sim.robot, x, y, yaw_deg * kPi / 180.0);
  const std::vector<fm::ScanLine> sweep =
      fm::simulate_sweep(world, sim, fm::pelvis_from_stance(sim.robot, X_WS), 1'700'000'000'000'000, 11);

  // True surfaces: coplanar touching faces united.
  const std::vector<fm::TruthSurface> faces = fm::walkable_surfaces(world, sim.walkable_slope_deg);
  const Raster raster(world.bounds(1.0));
  std::vector<Shape> face_shapes;
  for (const fm::TruthSurface& f : faces) face_shapes.push_back(raster.fill({f.hull}));
  std::vector<int> group(faces.size());
  std::iota(group.begin(), group.end(), 0);
  std::function<int(int)> root = [&](int i) { return group[i] == i ? i : group[i] = root(group[i]); };
  cv::Mat grow_kernel = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(7, 7));  // 3 cm
  for (std::size_t a = 0; a < faces.size(); ++a) {
    for (std::size_t b = a + 1; b < faces.size(); ++b) {
      if (faces[a].kind != faces[b].kind) continue;
      const Eigen::Vector3d na = faces[a].plane.head<3>(), nb = faces[b].plane.head<3>();
      const Eigen::Vector3d centre_b = std::accumulate(faces[b].hull.begin(), faces[b].hull.end(), Eigen::Vector3d(0, 0, 0)) /
                                       static_cast<double>(faces[b].hull.size());
      if (angle_deg(na, nb) > 1.0 || std::abs(na.dot(centre_b) + faces[a].plane[3]) > 0.01) continue;
      Shape grown = face_shapes[a];
      grown.box = cv::Rect(grown.box.x - 3, grown.box.y - 3, grown.box.width + 6, grown.box.height + 6);
      cv::copyMakeBorder(face_shapes[a].mask, grown.mask, 3, 3, 3, 3, cv::BORDER_CONSTANT, 0);
      cv::dilate(grown.mask, grown.mask, grow_kernel);
      if (Raster::overlap(grown, face_shapes[b]) > 0) group[root(static_cast<int>(b))] = root(static_cast<int>(a));
    }
  }
  std::map<int, TrueSurface> by_root;
  for (std::size_t f = 0; f < faces.size(); ++f) {
    TrueSurface& s = by_root[root(static_cast<int>(f))];
    if (s.faces.empty()) {
      s.plane = faces[f].plane;
      s.ground = faces[f].kind == "ground";
      s.shape = face_shapes[f];
    } else {
      s.shape = Raster::unite(s.shape, face_shapes[f]);
    }
    s.faces.push_back(static_cast<int>(f));
  }
  std::vector<TrueSurface> surfaces;
  for (auto& [r, s] : by_root) surfaces.push_back(std::move(s));

  // The sweep's surface returns, each on the true surface its beam hit.
  std::map<std::pair<int, int>, int> surface_of_face;
  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    for (int f : surfaces[s].faces) surface_of_face[{faces[f].box, faces[f].face}] = static_cast<int>(s);
  }
  std::vector<Eigen::Vector3f> cloud;
  std::vector<int> truth;  // per return: its true surface, kOtherFace
  for (const fm::ScanLine& line : sweep) {
    for (std::size_t b = 0; b < line.labels.size(); ++b) {
      if (line.labels[b] != fm::kSurface) continue;
      cloud.push_back(line.points_W[b]);
      const auto it = surface_of_face.find({line.hit_box[b], line.hit_box[b] < 0 ? -1 : int(line.hit_face[b])});
      truth.push_back(it == surface_of_face.end() ? kOtherFace : it->second);
      if (it != surface_of_face.end()) surfaces[it->second].returns.push_back(line.points_W[b].cast<double>());
    }
  }
  // The segmentation's (downsampled) points back to the nearest return, for its truth.
  auto cell_key = [](const Eigen::Vector3f& p, int dx, int dy, int dz) {
    const int64_t cx = static_cast<int64_t>(std::floor(p.x() / 0.01f)) + dx;
    const int64_t cy = static_cast<int64_t>(std::floor(p.y() / 0.01f)) + dy;
    const int64_t cz = static_cast<int64_t>(std::floor(p.z() / 0.01f)) + dz;
    return (cx * 73856093) ^ (cy * 19349663) ^ (cz * 83492791);
  };
  std::unordered_multimap<int64_t, std::size_t> returns_by_cell;
  for (std::size_t i = 0; i < cloud.size(); ++i) returns_by_cell.emplace(cell_key(cloud[i], 0, 0, 0), i);
  auto truth_of = [&](const Eigen::Vector3f& p) {
    int best = kNoTruth;
    float best_sq = 0.01f * 0.01f;
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto range = returns_by_cell.equal_range(cell_key(p, dx, dy, dz));
          for (auto it = range.first; it != range.second; ++it) {
            const float d_sq = (cloud[it->second] - p).squaredNorm();
            if (d_sq < best_sq) {
              best_sq = d_sq;
              best = truth[it->second];
            }
          }
        }
    return best;
  };
  for (TrueSurface& s : surfaces) {
    if (s.ground || s.returns.size() < static_cast<std::size_t>(kMinReturns)) continue;
    s.coverage = Raster::overlap(s.shape, raster.discs(s.returns, 0.03)) / s.shape.area();
    s.visible = s.coverage >= kMinCoverage;
  }

  // The sensor as the service takes it from the robot state (its default offset from the
  // pelvis): the beams start within a few centimetres of it.
  std::optional<Eigen::Vector3f> viewpoint_W;
  if (with_viewpoint) {
    viewpoint_W = (fm::pelvis_from_stance(sim.robot, X_WS) * ServiceOptions{}.sensor_in_pelvis_m).cast<float>();
  }
  const auto start = std::chrono::steady_clock::now();
  const SegmentationResult result =
      segment_terrain(cloud, options, Eigen::Vector3f::UnitZ(), X_WS.cast<float>(), viewpoint_W);
  Figures figures;
  figures.segmentation_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();

  // Each region against each true surface it overlaps.
  auto polygons_3d = [](const std::vector<Polygon3>& polygons) {
    std::vector<std::vector<Eigen::Vector3d>> out;
    for (const Polygon3& polygon : polygons) {
      std::vector<Eigen::Vector3d> p;
      for (const Eigen::Vector3f& v : polygon) p.push_back(v.cast<double>());
      out.push_back(p);
    }
    return out;
  };
  std::vector<Shape> region_shapes, hull_shapes;
  for (const PlanarRegion& region : result.regions) {
    region_shapes.push_back(raster.fill(polygons_3d(region.convex_pieces)));
    hull_shapes.push_back(raster.fill(polygons_3d({region.hull})));
  }
  // A region lies on the surface it shares most area with, among those of its plane (3 cm).
  std::vector<std::vector<double>> shared(result.regions.size(), std::vector<double>(surfaces.size(), 0.0));
  for (std::size_t r = 0; r < result.regions.size(); ++r) {
    const PlanarRegion& region = result.regions[r];
    for (std::size_t s = 0; s < surfaces.size(); ++s) {
      const Eigen::Vector3d centre = region.rectangle_center.cast<double>();
      if (std::abs(surfaces[s].plane.head<3>().dot(centre) + surfaces[s].plane[3]) > 0.03) continue;
      shared[r][s] = Raster::overlap(region_shapes[r], surfaces[s].shape);
    }
  }
  figures.regions = static_cast<int>(result.regions.size());
  for (std::size_t r = 0; r < result.regions.size(); ++r) {
    const std::size_t s = std::max_element(shared[r].begin(), shared[r].end()) - shared[r].begin();
    const double area = region_shapes[r].area();
    const double normal_deg = angle_deg(result.regions[r].normal.cast<double>(), surfaces[s].plane.head<3>());
    const bool on = shared[r][s] >= 0.9 * area && normal_deg <= 2.0;
    figures.on_surface += on;
    if (!on) {
      std::printf("  region %zu (%d points, %.3f m2 at %.2f %.2f %.2f): %.0f %% on one true surface, normal off by %.1f deg\n",
                  r, result.regions[r].num_points, area, result.regions[r].rectangle_center.x(),
                  result.regions[r].rectangle_center.y(), result.regions[r].rectangle_center.z(),
                  100.0 * shared[r][s] / std::max(area, 1e-9), normal_deg);
    }
  }
  // Edges and creases: each near region on a block top against its true faces.
  std::vector<std::vector<uint32_t>> members(result.regions.size());
  for (std::size_t i = 0; i < result.labels.size(); ++i) {
    if (result.labels[i] >= 0) members[static_cast<std::size_t>(result.labels[i])].push_back(static_cast<uint32_t>(i));
  }
  auto outside_surface = [&](const Eigen::Vector2d& p, int s) {
    double d = std::numeric_limits<double>::infinity();
    for (int f : surfaces[s].faces) d = std::min(d, distance_outside(p, faces[f].hull));
    return d;
  };
  for (std::size_t r = 0; r < result.regions.size(); ++r) {
    const PlanarRegion& region = result.regions[r];
    const int s = static_cast<int>(std::max_element(shared[r].begin(), shared[r].end()) - shared[r].begin());
    if (surfaces[s].ground || shared[r][s] <= 0) continue;
    if ((region.rectangle_center.cast<double>() - X_WS.translation()).head<2>().norm() > kNearRange_m) continue;
    double piece_over = 0, hull_over = 0;
    Eigen::Vector3f worst_vertex = Eigen::Vector3f::Zero();
    const auto in_corridor = [&](const Eigen::Vector3f& p) {
      return std::abs((X_WS.inverse() * p.cast<double>()).y()) <= kCorridor_m;
    };
    for (const Polygon3& piece : region.convex_pieces) {
      for (const Eigen::Vector3f& v : piece) {
        const double over = outside_surface(v.cast<double>().head<2>(), s);
        if (over > piece_over) {
          piece_over = over;
          worst_vertex = v;
        }
        if (in_corridor(v)) figures.corridor_piece_overshoot_m = std::max(figures.corridor_piece_overshoot_m, over);
      }
    }
    for (const Eigen::Vector3f& v : region.hull) hull_over = std::max(hull_over, outside_surface(v.cast<double>().head<2>(), s));
    int foreign = 0, across = 0;
    for (uint32_t i : members[r]) {
      const int t = truth_of(result.points_A[i]);
      if (t == s || t == kNoTruth) continue;
      ++foreign;
      const Eigen::Vector2d p = result.points_A[i].cast<double>().head<2>();
      const bool over_another = t >= 0 && !surfaces[t].ground && outside_surface(p, s) > 0.02;
      across += over_another;
      figures.corridor_across_crease_points += over_another && in_corridor(result.points_A[i]);
    }
    ++figures.near_regions;
    figures.near_piece_overshoot_m = std::max(figures.near_piece_overshoot_m, piece_over);
    figures.near_hull_overshoot_m = std::max(figures.near_hull_overshoot_m, hull_over);
    figures.near_foreign_points += foreign;
    figures.near_across_crease_points += across;
    std::printf("  near region %zu on surface %d (%zu points, normal %.3f %.3f): pieces reach %.1f cm past it (at %.2f %.2f %.2f), "
                "hull %.1f cm; %d points of other faces, %d over another top\n",
                r, s, members[r].size(), region.normal.x(), region.normal.y(), 100 * piece_over, worst_vertex.x(),
                worst_vertex.y(), worst_vertex.z(), 100 * hull_over, foreign, across);
  }

  for (std::size_t s = 0; s < surfaces.size(); ++s) {
    const TrueSurface& surface = surfaces[s];
    if (!surface.visible) continue;
    ++figures.visible;
    std::vector<std::size_t> covering;
    for (std::size_t r = 0; r < result.regions.size(); ++r) {
      if (shared[r][s] > 0.1 * surface.shape.area()) covering.push_back(r);
    }
    std::string verdict;
    double iou = 0, hull_iou = 0, normal_deg = 0;
    if (covering.size() != 1) {
      verdict = covering.empty() ? "missed" : "split into " + std::to_string(covering.size()) + " regions";
    } else {
      const std::size_t r = covering[0];
      const double area = region_shapes[r].area();
      const double elsewhere = std::accumulate(shared[r].begin(), shared[r].end(), 0.0) - shared[r][s];
      iou = shared[r][s] / (area + surface.shape.area() - shared[r][s]);
      const double hull_shared = Raster::overlap(hull_shapes[r], surface.shape);
      hull_iou = hull_shared / (hull_shapes[r].area() + surface.shape.area() - hull_shared);
      normal_deg = angle_deg(result.regions[r].normal.cast<double>(), surface.plane.head<3>());
      if (elsewhere > 0.1 * area) verdict = "merged with another surface";
      else if (normal_deg > 2.0) verdict = "normal off";
      else if (iou < 0.8) verdict = "IoU too low";
      figures.worst_iou = std::min(figures.worst_iou, iou);
      figures.worst_normal_deg = std::max(figures.worst_normal_deg, normal_deg);
    }
    figures.found += verdict.empty();
    const Eigen::Vector3d c = std::accumulate(surface.returns.begin(), surface.returns.end(), Eigen::Vector3d(0, 0, 0)) /
                              static_cast<double>(surface.returns.size());
    if ((c - X_WS.translation()).head<2>().norm() <= kNearRange_m) {
      ++figures.near_visible;
      figures.near_found += verdict.empty();
      if (!verdict.empty()) ADD_FAILURE() << course_file << ": near surface " << s << " " << verdict;
    }
    std::printf("  surface %2zu (%zu faces, %5zu returns, %.0f %% covered, at %5.2f %5.2f %4.2f): IoU %.2f (hull %.2f) "
                "normal %.2f deg %s\n",
                s, surface.faces.size(), surface.returns.size(), 100 * surface.coverage, c.x(), c.y(), c.z(), iou,
                hull_iou, normal_deg, verdict.empty() ? "ok" : verdict.c_str());
  }
  std::printf("%s from (%.2f, %.2f, %.0f deg): %zu returns, %d visible true surfaces, %d found (recall %.1f %%); "
              "%d regions, %d on a true surface (precision %.1f %%); worst IoU %.2f, worst normal %.2f deg; "
              "segmentation %.0f ms\n",
              course_file.c_str(), x, y, yaw_deg, cloud.size(), figures.visible, figures.found,
              100.0 * figures.found / std::max(1, figures.visible), figures.regions, figures.on_surface,
              100.0 * figures.on_surface / std::max(1, figures.regions), figures.worst_iou, figures.worst_normal_deg,
              figures.segmentation_ms);
  std::printf("  near block-top regions: %d; polygons past the true face: pieces %.1f cm, hull %.1f cm; "
              "%d points of other faces, %d over another top; in the corridor: pieces %.1f cm, %d points over "
              "another top\n",
              figures.near_regions, 100 * figures.near_piece_overshoot_m, 100 * figures.near_hull_overshoot_m,
              figures.near_foreign_points, figures.near_across_crease_points, 100 * figures.corridor_piece_overshoot_m,
              figures.corridor_across_crease_points);
  return figures;
}

// The figures over the whole sweep.
void expect_quality(const Figures& f) {
  EXPECT_GE(f.visible, 4) << "too few visible surfaces for the figures to mean anything";
  EXPECT_GE(f.found, 0.95 * f.visible) << "recall";
  EXPECT_GE(f.on_surface, 0.95 * f.regions) << "precision";
}

// Every visible surface within kNearRange_m found (evaluate_sweep adds a failure per miss).
TEST(SimulatedSweep, NearSurfacesOfTheDrcCourseFromTheStart) {
  EXPECT_GE(evaluate_sweep("drc_finals_like.yaml", 0.0, 0.0, 0.0).near_visible, 2);
}

TEST(SimulatedSweep, NearSurfacesOfTheDrcCourseOnThePallets) {
  EXPECT_GE(evaluate_sweep("drc_finals_like.yaml", 2.6, 0.0, 0.0).near_visible, 4);
}

// The walking stack's options (config/walking/terrain_segmentation.yaml: what differs from the defaults).
SegmentationOptions walking_options() {
  return options_from_config(Config::load(config_path("walking/terrain_segmentation.yaml")));
}

// Creases and edges where the robot walks, with the defaults and the sensor's viewpoint as
// the service passes it. The DRC peak: two pallets rolled 8 deg outwards meet at a ridge
// (y = 0). Growing alone let each half run 4 to 11 cm over the other (the planner put a
// foot across the ridge: 85.7 % support, a fall). Now no point of a region lies over the
// other half and no convex piece reaches more than 1.5 cm past its true face.
TEST(SimulatedSweep, DrcPeakHalvesEndAtTheRidge) {
  const Figures f = evaluate_sweep("drc_finals_like.yaml", 2.6, 0.0, 0.0);
  EXPECT_GE(f.near_regions, 4);
  EXPECT_EQ(f.corridor_across_crease_points, 0);
  EXPECT_LE(f.corridor_piece_overshoot_m, 0.015);
}

// Stair treads from mid-flight and from the landing (seen from above, noses ahead): range
// noise spreads a tread's returns 2 to 3 cm past its edges when they are put on the plane
// straight down; along their beams they end within 1.5 cm.
TEST(SimulatedSweep, StairTreadsEndAtTheirEdges) {
  for (const double x : {1.75, 3.0}) {
    const Figures f = evaluate_sweep("stairs.yaml", x, 0.0, 0.0);
    EXPECT_GE(f.near_regions, 3) << "from x = " << x;
    EXPECT_LE(f.corridor_piece_overshoot_m, 0.015) << "from x = " << x;
    EXPECT_EQ(f.corridor_across_crease_points, 0) << "from x = " << x;
  }
  const Figures straight_down = evaluate_sweep("stairs.yaml", 1.75, 0.0, 0.0, SegmentationOptions{}, false);
  EXPECT_GT(straight_down.corridor_piece_overshoot_m, 0.015) << "the viewpoint no longer matters: drop it";
}

// Ascending, from the foot of the flight: not met yet. The returns at the foot of each riser
// no longer put the tread's back 2.8 cm into it (they are left out of growing now); what is
// left is a nose: tread 3's pieces reach 2.2 cm toward the sensor past its front edge.
TEST(SimulatedSweep, DISABLED_StairTreadsFromTheFootOfTheFlight) {
  const Figures f = evaluate_sweep("stairs.yaml", 0.0, 0.0, 0.0);
  EXPECT_LE(f.corridor_piece_overshoot_m, 0.015);
}

// The same with the walking stack's overlay: not met yet. Its 3 m crop changes the growing
// enough that the 10 deg ramp runs 29 cm onto the peak's rolled pallet along the band where
// their heights agree (a crease the line cut cannot see: it crosses the boundary), and its
// 10 cm alpha keeps outlying returns in the pieces (3.5 cm past the face).
TEST(SimulatedSweep, DISABLED_DrcPeakWithTheWalkingOverlay) {
  const Figures f = evaluate_sweep("drc_finals_like.yaml", 2.6, 0.0, 0.0, walking_options());
  EXPECT_EQ(f.corridor_across_crease_points, 0);
  EXPECT_LE(f.corridor_piece_overshoot_m, 0.015);
}

// The figures over whole sweeps (recall and precision >= 95 %). Met on the DRC
// course from its start (4 of 4 surfaces, the far pallet pair at IoU 0.87, 4 of 4 regions)
// and on the stairs from the foot of the flight (below); not yet from the pallets (far
// pallets 5.7 and 6.9 m out at IoU 0.67 to 0.71) nor on the lab course (12 of 13 found:
// the low row 4.3 m out missed; 15 of 18 regions on one surface: two run under the tilted
// blocks of row 6, one small far top 2.2 deg off): see the README. Run with
// --gtest_also_run_disabled_tests for their figures.
TEST(SimulatedSweep, WholeDrcCourseFromTheStart) { expect_quality(evaluate_sweep("drc_finals_like.yaml", 0.0, 0.0, 0.0)); }
// The stairs as the walk starts them: five treads up, the last one with the landing (one
// true surface: the same height, touching). The descent beyond the landing is out of sight.
// Returns at the foot of each riser once grew strips of their own along it (tread 3 split
// in two, 1 to 4 deg off); now 5 of 5 treads found, each one region, 6 of 6 regions on one
// tread (IoU >= 0.86).
TEST(SimulatedSweep, WholeStairsFromTheFootOfTheFlight) {
  const Figures f = evaluate_sweep("stairs.yaml", 0.0, 0.0, 0.0);
  expect_quality(f);
  EXPECT_EQ(f.visible, 5) << "every tread up to the landing is in full view from the foot of the flight";
}
TEST(SimulatedSweep, DISABLED_WholeDrcCourseOnThePallets) { expect_quality(evaluate_sweep("drc_finals_like.yaml", 2.6, 0.0, 0.0)); }
TEST(SimulatedSweep, DISABLED_WholeThesisLabCourseFromTheStart) {
  expect_quality(evaluate_sweep("thesis_lab_course.yaml", 0.0, 0.0, 0.0));
}

}  // namespace
}  // namespace foothold::terrain_segmentation
