#include "foothold/multisense_sim/truth.hpp"

#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>

namespace foothold::multisense_sim {

std::vector<TruthSurface> walkable_surfaces(const terrain::World& world, double max_slope_deg,
                                            double margin_m) {
  std::vector<TruthSurface> out;
  for (const terrain::Face& f : world.walkable_faces(max_slope_deg, margin_m)) {
    TruthSurface s;
    s.id = static_cast<int>(out.size());
    s.kind = f.box < 0 ? "ground" : "block_top";
    s.plane << f.normal_W, f.offset;
    s.hull = f.polygon_W;
    s.box = f.box;
    s.face = f.face;
    out.push_back(std::move(s));
  }
  return out;
}

namespace {

// Inside a convex polygon CCW around `normal`, with a small tolerance for noise-free hits
// on the rim.
bool inside(const TruthSurface& s, const Eigen::Vector3d& p) {
  const Eigen::Vector3d n = s.plane.head<3>();
  for (std::size_t i = 0; i < s.hull.size(); ++i) {
    const Eigen::Vector3d& a = s.hull[i];
    const Eigen::Vector3d& b = s.hull[(i + 1) % s.hull.size()];
    const Eigen::Vector3d edge = (b - a).normalized();
    if (n.dot(edge.cross(p - a)) < -0.005) return false;
  }
  return true;
}

}  // namespace

void count_returns(const std::vector<ScanLine>& sweep, std::vector<TruthSurface>* surfaces) {
  std::multimap<std::pair<int, int>, std::size_t> by_face;
  for (std::size_t i = 0; i < surfaces->size(); ++i) {
    by_face.emplace(std::make_pair((*surfaces)[i].box, (*surfaces)[i].face), i);
  }
  for (const ScanLine& line : sweep) {
    for (std::size_t b = 0; b < line.labels.size(); ++b) {
      if (line.labels[b] != kSurface) continue;
      const auto key = std::make_pair(line.hit_box[b], line.hit_box[b] < 0 ? -1 : int(line.hit_face[b]));
      const auto range = by_face.equal_range(key);
      const Eigen::Vector3d p = line.points_W[b].cast<double>();
      for (auto it = range.first; it != range.second; ++it) {
        TruthSurface& s = (*surfaces)[it->second];
        if (range.first == std::prev(range.second) || inside(s, p)) {
          ++s.num_points;
          break;
        }
      }
    }
  }
}

SurfaceRectangle min_area_rectangle(const TruthSurface& surface, const Eigen::Vector3d& stance_x_W) {
  const Eigen::Vector3d n = surface.plane.head<3>();
  const Eigen::Vector3d any = std::abs(n.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
  const Eigen::Vector3d e1 = n.cross(any).normalized(), e2 = n.cross(e1);
  const Eigen::Vector3d origin = surface.hull.front();
  std::vector<Eigen::Vector2d> q;
  for (const Eigen::Vector3d& p : surface.hull) q.emplace_back(e1.dot(p - origin), e2.dot(p - origin));
  // The minimum-area rectangle of a convex polygon has a side along one of its edges.
  double best_area = 1e300;
  Eigen::Vector2d best_axis(1, 0), best_lo = Eigen::Vector2d::Zero(), best_hi = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < q.size(); ++i) {
    const Eigen::Vector2d edge = q[(i + 1) % q.size()] - q[i];
    if (edge.norm() < 1e-9) continue;
    const Eigen::Vector2d ax = edge.normalized(), ay(-ax.y(), ax.x());
    Eigen::Vector2d lo(1e300, 1e300), hi(-1e300, -1e300);
    for (const Eigen::Vector2d& p : q) {
      lo = lo.cwiseMin(Eigen::Vector2d(ax.dot(p), ay.dot(p)));
      hi = hi.cwiseMax(Eigen::Vector2d(ax.dot(p), ay.dot(p)));
    }
    const double area = (hi - lo).prod();
    if (area < best_area) best_area = area, best_axis = ax, best_lo = lo, best_hi = hi;
  }
  const Eigen::Vector2d ay(-best_axis.y(), best_axis.x());
  const Eigen::Vector3d ax3 = best_axis.x() * e1 + best_axis.y() * e2;
  const Eigen::Vector3d ay3 = ay.x() * e1 + ay.y() * e2;
  const Eigen::Vector2d mid = 0.5 * (best_lo + best_hi);
  SurfaceRectangle r;
  const Eigen::Vector3d centre = origin + mid.x() * ax3 + mid.y() * ay3;
  const Eigen::Vector2d half = 0.5 * (best_hi - best_lo);
  // X: whichever of the four side directions is closest to the stance frame's X.
  const Eigen::Vector3d candidates[4] = {ax3, ay3, -ax3, -ay3};
  int pick = 0;
  for (int k = 1; k < 4; ++k) {
    if (candidates[k].dot(stance_x_W) > candidates[pick].dot(stance_x_W)) pick = k;
  }
  const Eigen::Vector3d x = candidates[pick], y = n.cross(x);
  r.X_WR.linear().col(0) = x;
  r.X_WR.linear().col(1) = y;
  r.X_WR.linear().col(2) = n;
  r.X_WR.translation() = centre;
  r.size_x_m = 2 * (pick % 2 == 0 ? half.x() : half.y());
  r.size_y_m = 2 * (pick % 2 == 0 ? half.y() : half.x());
  for (auto [sx, sy] : {std::pair{1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}, {-1.0, -1.0}}) {
    r.corners.push_back(centre + sx * 0.5 * r.size_x_m * x + sy * 0.5 * r.size_y_m * y);
  }
  return r;
}

std::string truth_json(const std::vector<TruthSurface>& surfaces, int min_points) {
  nlohmann::json list = nlohmann::json::array();
  for (const TruthSurface& s : surfaces) {
    if (s.num_points < min_points) continue;
    nlohmann::json hull = nlohmann::json::array();
    for (const Eigen::Vector3d& p : s.hull) hull.push_back({p.x(), p.y(), p.z()});
    list.push_back({{"id", static_cast<int>(list.size())},
                    {"kind", s.kind},
                    {"plane", {s.plane[0], s.plane[1], s.plane[2], s.plane[3]}},
                    {"hull", hull},
                    {"box", s.box},
                    {"num_points", s.num_points}});
  }
  return nlohmann::json({{"surfaces", list}}).dump(1) + "\n";
}

}  // namespace foothold::multisense_sim
