#include "foothold/common/terrain_course.hpp"

#include "foothold/common/geometry.hpp"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <fstream>
#include <limits>
#include <numeric>
#include <sstream>

namespace foothold::terrain {
namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr std::size_t kMaxBoxes = 100000;
constexpr double kMaxCoordinate_m = 10000.0;
constexpr double kMaxBoxSide_m = 100.0;
constexpr double kMaxAngle_deg = 360.0;
// A box whose lowest part is within this height above a face keeps a foot off that face.
constexpr double kCoverClearance_m = 0.10;
// Covered pieces smaller than this are slivers of touching boxes, not footholds.
constexpr double kMinPieceArea_m2 = 2e-4;

// ---------------------------------------------------------------------------------------
// Parsing

int line_of(const YAML::Node& node) {
  const YAML::Mark mark = node.Mark();
  return mark.is_null() ? 0 : mark.line + 1;
}

[[noreturn]] void fail(const std::string& source, int line, const std::string& field,
                       const std::string& problem) {
  std::ostringstream out;
  out << source;
  if (line > 0) out << ":" << line;
  out << ": field '" << field << "': " << problem;
  throw CourseError(out.str());
}

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

double parse_number(const YAML::Node& node, const std::string& source, const std::string& field,
                    double max_abs) {
  double value = 0.0;
  if (!node.IsScalar() || !YAML::convert<double>::decode(node, value)) {
    fail(source, line_of(node), field, "expected a number, got " + describe(node));
  }
  if (std::isnan(value)) fail(source, line_of(node), field, "is NaN");
  if (!std::isfinite(value)) fail(source, line_of(node), field, "is infinite");
  if (std::abs(value) > max_abs) {
    std::ostringstream out;
    out << value << " is out of range (|value| <= " << max_abs << ")";
    fail(source, line_of(node), field, out.str());
  }
  return value;
}

std::vector<double> parse_numbers(const YAML::Node& node, std::size_t count,
                                  const std::string& source, const std::string& field,
                                  double max_abs) {
  if (!node.IsSequence() || node.size() != count) {
    fail(source, line_of(node), field,
         "expected a list of " + std::to_string(count) + " numbers, got " + describe(node) +
             (node.IsSequence() ? " of " + std::to_string(node.size()) : std::string()));
  }
  std::vector<double> values;
  for (std::size_t i = 0; i < count; ++i) {
    values.push_back(
        parse_number(node[i], source, field + "[" + std::to_string(i) + "]", max_abs));
  }
  return values;
}

void reject_unknown_keys(const YAML::Node& map, const std::vector<std::string>& known,
                         const std::string& source, const std::string& prefix) {
  for (const auto& entry : map) {
    const std::string key = entry.first.Scalar();
    if (std::find(known.begin(), known.end(), key) != known.end()) continue;
    std::string expected;
    for (const std::string& k : known) expected += (expected.empty() ? "" : ", ") + k;
    fail(source, line_of(entry.first), prefix + key, "unknown field (expected one of " + expected + ")");
  }
}

YAML::Node required(const YAML::Node& map, const std::string& key, const std::string& source,
                    const std::string& field) {
  const YAML::Node& as_const = map;
  YAML::Node node = as_const[key];
  if (!node.IsDefined() || node.IsNull()) fail(source, line_of(map), field, "is missing");
  return node;
}

Box parse_box(const YAML::Node& node, const std::string& source, const std::string& field) {
  if (!node.IsMap()) fail(source, line_of(node), field, "expected a map, got " + describe(node));
  reject_unknown_keys(node, {"center", "size", "rpy_deg"}, source, field + ".");
  Box box;
  box.line = line_of(node);
  const auto center = parse_numbers(required(node, "center", source, field + ".center"), 3, source,
                                    field + ".center", kMaxCoordinate_m);
  const YAML::Node size_node = required(node, "size", source, field + ".size");
  const auto size = parse_numbers(size_node, 3, source, field + ".size", kMaxBoxSide_m);
  for (int i = 0; i < 3; ++i) {
    if (size[i] <= 0.0) {
      fail(source, line_of(size_node), field + ".size[" + std::to_string(i) + "]",
           "must be positive, got " + std::to_string(size[i]));
    }
  }
  std::vector<double> rpy = {0.0, 0.0, 0.0};
  const YAML::Node& as_const = node;
  if (as_const["rpy_deg"].IsDefined()) {
    rpy = parse_numbers(as_const["rpy_deg"], 3, source, field + ".rpy_deg", kMaxAngle_deg);
  }
  box.center_W = Eigen::Vector3d(center[0], center[1], center[2]);
  box.size = Eigen::Vector3d(size[0], size[1], size[2]);
  box.rpy_deg = Eigen::Vector3d(rpy[0], rpy[1], rpy[2]);
  box.X_WB = Eigen::Isometry3d::Identity();
  box.X_WB.linear() = rotation_from_rpy(box.rpy_deg * kDegToRad);
  box.X_WB.translation() = box.center_W;
  return box;
}

// ---------------------------------------------------------------------------------------
// Geometry helpers

using Vec2 = Eigen::Vector2d;
using Polygon2 = std::vector<Vec2>;

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

double polygon_area(const Polygon2& poly) {
  double area = 0.0;
  for (std::size_t i = 0; i < poly.size(); ++i) {
    area += cross2(poly[i], poly[(i + 1) % poly.size()]);
  }
  return 0.5 * area;
}

// Andrew's monotone chain; counter-clockwise, no collinear points.
Polygon2 convex_hull(Polygon2 points) {
  if (points.size() < 3) return {};
  std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  Polygon2 hull(2 * points.size());
  std::size_t k = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 1e-12) --k;
    hull[k++] = points[i];
  }
  for (std::size_t i = points.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross2(hull[k - 1] - hull[k - 2], points[i] - hull[k - 2]) <= 1e-12) --k;
    hull[k++] = points[i];
  }
  hull.resize(k > 0 ? k - 1 : 0);
  return hull.size() >= 3 ? hull : Polygon2{};
}

// Keeps the part of a convex polygon left of the directed line a -> b (or right when
// keep_left is false).
Polygon2 clip_half_plane(const Polygon2& poly, const Vec2& a, const Vec2& b, bool keep_left) {
  Polygon2 out;
  const Vec2 dir = b - a;
  auto side = [&](const Vec2& p) {
    const double s = cross2(dir, p - a);
    return keep_left ? s : -s;
  };
  for (std::size_t i = 0; i < poly.size(); ++i) {
    const Vec2& p = poly[i];
    const Vec2& q = poly[(i + 1) % poly.size()];
    const double sp = side(p), sq = side(q);
    if (sp >= 0) out.push_back(p);
    if ((sp >= 0) != (sq >= 0)) out.push_back(p + (q - p) * (sp / (sp - sq)));
  }
  return out;
}

// True when two convex CCW polygons overlap by more than a sliver (separating axis test).
bool interiors_overlap(const Polygon2& a, const Polygon2& b) {
  constexpr double kTolerance_m = 1e-6;
  for (const Polygon2* poly : {&a, &b}) {
    for (std::size_t i = 0; i < poly->size(); ++i) {
      const Vec2 edge = (*poly)[(i + 1) % poly->size()] - (*poly)[i];
      const Vec2 axis = Vec2(edge.y(), -edge.x()).normalized();
      double amin = 1e300, amax = -1e300, bmin = 1e300, bmax = -1e300;
      for (const Vec2& p : a) amin = std::min(amin, axis.dot(p)), amax = std::max(amax, axis.dot(p));
      for (const Vec2& p : b) bmin = std::min(bmin, axis.dot(p)), bmax = std::max(bmax, axis.dot(p));
      if (std::min(amax, bmax) - std::max(amin, bmin) <= kTolerance_m) return false;
    }
  }
  return true;
}

// P minus a convex C as disjoint convex pieces: piece i lies outside edge i of C and inside
// edges 0..i-1.
std::vector<Polygon2> subtract_convex(const Polygon2& p, const Polygon2& c) {
  if (!interiors_overlap(p, c)) return {p};
  std::vector<Polygon2> pieces;
  Polygon2 rest = p;
  for (std::size_t i = 0; i < c.size() && rest.size() >= 3; ++i) {
    const Vec2& a = c[i];
    const Vec2& b = c[(i + 1) % c.size()];
    Polygon2 outside = clip_half_plane(rest, a, b, false);
    if (outside.size() >= 3 && polygon_area(outside) >= kMinPieceArea_m2) pieces.push_back(outside);
    rest = clip_half_plane(rest, a, b, true);
  }
  return pieces;
}

// Box corners in the box frame: bit 0 -> x sign, bit 1 -> y, bit 2 -> z.
Eigen::Vector3d corner(const Eigen::Vector3d& half, int i) {
  return Eigen::Vector3d((i & 1) ? half.x() : -half.x(), (i & 2) ? half.y() : -half.y(),
                         (i & 4) ? half.z() : -half.z());
}

struct FaceFrame {
  Eigen::Vector3d axis_u, axis_v;  // box frame, u x v = outward normal
  int axis = 0;                    // 0 x, 1 y, 2 z
  double sign = 1.0;
};

FaceFrame face_frame(int face) {
  FaceFrame f;
  f.axis = face / 2;
  f.sign = (face % 2 == 0) ? 1.0 : -1.0;
  const Eigen::Vector3d e[3] = {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY(),
                                Eigen::Vector3d::UnitZ()};
  f.axis_u = e[(f.axis + 1) % 3];
  f.axis_v = e[(f.axis + 2) % 3];
  if (f.sign < 0) std::swap(f.axis_u, f.axis_v);
  return f;
}

}  // namespace

// ---------------------------------------------------------------------------------------

Course parse_course(const std::string& yaml, const std::string& source_name) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::ParserException& e) {
    fail(source_name, e.mark.is_null() ? 0 : e.mark.line + 1, "(file)", "YAML syntax error: " + e.msg);
  }
  if (!root.IsMap()) fail(source_name, line_of(root), "(file)", "expected a map with name, boxes, start and goal");
  reject_unknown_keys(root, {"name", "ground_z", "boxes", "start", "goal"}, source_name, "");

  Course course;
  course.source = source_name;
  const YAML::Node name = required(root, "name", source_name, "name");
  if (!name.IsScalar() || name.Scalar().empty()) {
    fail(source_name, line_of(name), "name", "expected a non-empty string, got " + describe(name));
  }
  course.name = name.Scalar();
  const YAML::Node& as_const = root;
  if (as_const["ground_z"].IsDefined()) {
    course.ground_z = parse_number(as_const["ground_z"], source_name, "ground_z", kMaxCoordinate_m);
  }
  const YAML::Node boxes = as_const["boxes"];
  if (boxes.IsDefined() && !boxes.IsNull()) {
    if (!boxes.IsSequence()) fail(source_name, line_of(boxes), "boxes", "expected a list, got " + describe(boxes));
    if (boxes.size() > kMaxBoxes) {
      fail(source_name, line_of(boxes), "boxes",
           std::to_string(boxes.size()) + " boxes exceed the limit of " + std::to_string(kMaxBoxes));
    }
    for (std::size_t i = 0; i < boxes.size(); ++i) {
      course.boxes.push_back(parse_box(boxes[i], source_name, "boxes[" + std::to_string(i) + "]"));
    }
  }
  const auto start = parse_numbers(required(root, "start", source_name, "start"), 3, source_name,
                                   "start", kMaxCoordinate_m);
  course.start_x = start[0];
  course.start_y = start[1];
  if (std::abs(start[2]) > kMaxAngle_deg) {
    fail(source_name, line_of(as_const["start"]), "start[2]", "yaw_deg out of range [-360, 360]");
  }
  course.start_yaw_rad = start[2] * kDegToRad;
  const auto goal = parse_numbers(required(root, "goal", source_name, "goal"), 2, source_name,
                                  "goal", kMaxCoordinate_m);
  course.goal_x = goal[0];
  course.goal_y = goal[1];
  return course;
}

Course load_course(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw CourseError(path + ": cannot read course file");
  std::stringstream text;
  text << file.rdbuf();
  return parse_course(text.str(), path);
}

// ---------------------------------------------------------------------------------------
// World

struct World::Impl {
  struct BoxGeometry {
    Eigen::Matrix3d R_BW;       // world -> box rotation
    Eigen::Vector3d center_W;
    Eigen::Vector3d half;       // half extents
  };
  // A flat BVH node: a leaf (count > 0) holds order[first, first + count); an inner node's
  // left child is the next node and its right child is nodes[first].
  struct Node {
    float lo[3], hi[3];
    int first = 0;
    int count = 0;  // > 0: leaf
  };

  Course course;
  std::vector<BoxGeometry> boxes;
  std::vector<Eigen::AlignedBox3d> aabbs;
  std::vector<int> order;
  std::vector<Node> nodes;

  int build(int begin, int end) {
    const int index = static_cast<int>(nodes.size());
    nodes.emplace_back();
    Eigen::AlignedBox3d bounds, centroids;
    for (int i = begin; i < end; ++i) {
      bounds.extend(aabbs[order[i]]);
      centroids.extend(aabbs[order[i]].center());
    }
    for (int k = 0; k < 3; ++k) {
      // Rounded outwards so that float bounds never cut a double-precision box.
      nodes[index].lo[k] = std::nextafter(static_cast<float>(bounds.min()[k]), -1e30f);
      nodes[index].hi[k] = std::nextafter(static_cast<float>(bounds.max()[k]), 1e30f);
    }
    constexpr int kLeafSize = 2;
    if (end - begin <= kLeafSize) {
      nodes[index].first = begin;
      nodes[index].count = end - begin;
      return index;
    }
    int axis = 0;
    centroids.sizes().maxCoeff(&axis);
    const int mid = (begin + end) / 2;
    std::nth_element(order.begin() + begin, order.begin() + mid, order.begin() + end,
                     [&](int a, int b) { return aabbs[a].center()[axis] < aabbs[b].center()[axis]; });
    build(begin, mid);  // left child is index + 1
    const int right = build(mid, end);
    nodes[index].first = right;
    nodes[index].count = 0;
    return index;
  }

  // Calls visit(box) for every box whose AABB overlaps `query`.
  template <class Visit>
  void query_aabb(const Eigen::AlignedBox3d& query, Visit&& visit) const {
    if (nodes.empty()) return;
    int stack[64];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes[stack[--top]];
      bool overlap = true;
      for (int k = 0; k < 3; ++k) {
        overlap = overlap && node.lo[k] <= query.max()[k] && node.hi[k] >= query.min()[k];
      }
      if (!overlap) continue;
      if (node.count > 0) {
        for (int i = node.first; i < node.first + node.count; ++i) visit(order[i]);
      } else {
        stack[top++] = node.first;
        stack[top++] = static_cast<int>(&node - nodes.data()) + 1;
      }
    }
  }

  // Entry distance of the ray into box b (only from outside), or false.
  bool ray_box(int b, const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W, double t_max,
               double* t_hit, int* face) const {
    const BoxGeometry& g = boxes[b];
    const Eigen::Vector3d o = g.R_BW * (origin_W - g.center_W);
    const Eigen::Vector3d d = g.R_BW * dir_W;
    double t_enter = -std::numeric_limits<double>::infinity();
    double t_exit = std::numeric_limits<double>::infinity();
    int enter_face = -1;
    for (int k = 0; k < 3; ++k) {
      if (std::abs(d[k]) < 1e-15) {
        if (std::abs(o[k]) > g.half[k]) return false;
        continue;
      }
      const double inv = 1.0 / d[k];
      double t0 = (-g.half[k] - o[k]) * inv;
      double t1 = (g.half[k] - o[k]) * inv;
      // Moving +k enters through the -k face (index 2k+1), moving -k through +k (2k).
      int f = d[k] > 0 ? 2 * k + 1 : 2 * k;
      if (t0 > t1) std::swap(t0, t1);
      if (t0 > t_enter) {
        t_enter = t0;
        enter_face = f;
      }
      t_exit = std::min(t_exit, t1);
      if (t_enter > t_exit) return false;
    }
    if (t_enter <= 0.0 || t_enter > t_max || enter_face < 0) return false;
    *t_hit = t_enter;
    *face = enter_face;
    return true;
  }

  bool raycast(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W, double max_range,
               RayHit* hit) const {
    double best = max_range;
    int best_box = -1, best_face = -1;
    bool found = false;
    const double gz = course.ground_z;
    if (dir_W.z() < 0.0 && origin_W.z() > gz) {
      const double t = (gz - origin_W.z()) / dir_W.z();
      if (t > 0.0 && t <= best) {
        best = t;
        found = true;
      }
    }
    if (!nodes.empty()) {
      float inv[3], org[3];
      for (int k = 0; k < 3; ++k) {
        inv[k] = static_cast<float>(1.0 / dir_W[k]);
        org[k] = static_cast<float>(origin_W[k]);
      }
      int stack[64];
      int top = 0;
      stack[top++] = 0;
      while (top > 0) {
        const int index = stack[--top];
        const Node& node = nodes[index];
        // Slab test in float; a zero direction component gives +-inf, and the min/max
        // ordering below keeps NaN (0 * inf on a slab plane) from rejecting a real hit.
        float tmin = 0.0f, tmax = static_cast<float>(best) * 1.0001f + 1e-6f;
        for (int k = 0; k < 3; ++k) {
          float t0 = (node.lo[k] - org[k]) * inv[k];
          float t1 = (node.hi[k] - org[k]) * inv[k];
          if (t0 > t1) std::swap(t0, t1);
          tmin = t0 > tmin ? t0 : tmin;
          tmax = t1 < tmax ? t1 : tmax;
        }
        if (tmin > tmax) continue;
        if (node.count > 0) {
          for (int i = node.first; i < node.first + node.count; ++i) {
            double t;
            int face;
            if (ray_box(order[i], origin_W, dir_W, best, &t, &face)) {
              best = t;
              best_box = order[i];
              best_face = face;
              found = true;
            }
          }
        } else {
          stack[top++] = node.first;
          stack[top++] = index + 1;
        }
      }
    }
    if (!found) return false;
    hit->range = best;
    hit->point_W = origin_W + best * dir_W;
    hit->box = best_box;
    hit->face = best_face;
    if (best_box < 0) {
      hit->normal_W = Eigen::Vector3d::UnitZ();
    } else {
      Eigen::Vector3d n_B = Eigen::Vector3d::Zero();
      n_B[best_face / 2] = (best_face % 2 == 0) ? 1.0 : -1.0;
      hit->normal_W = boxes[best_box].R_BW.transpose() * n_B;
    }
    return true;
  }
};

World::World(const Course& course) : impl_(std::make_unique<Impl>()) {
  impl_->course = course;
  for (const Box& box : course.boxes) {
    Impl::BoxGeometry g;
    g.R_BW = box.X_WB.linear().transpose();
    g.center_W = box.X_WB.translation();
    g.half = 0.5 * box.size;
    impl_->boxes.push_back(g);
    Eigen::AlignedBox3d aabb;
    for (int i = 0; i < 8; ++i) aabb.extend(box.X_WB * corner(g.half, i));
    impl_->aabbs.push_back(aabb);
  }
  impl_->order.resize(course.boxes.size());
  std::iota(impl_->order.begin(), impl_->order.end(), 0);
  if (!course.boxes.empty()) impl_->build(0, static_cast<int>(course.boxes.size()));
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

const Course& World::course() const { return impl_->course; }

bool World::raycast(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W,
                    double max_range, RayHit* hit) const {
  return impl_->raycast(origin_W, dir_W, max_range, hit);
}

bool World::surface_below(double x, double y, double z_from, RayHit* hit) const {
  const double depth = z_from - impl_->course.ground_z + 1.0;
  if (depth <= 0.0) return false;
  return impl_->raycast(Eigen::Vector3d(x, y, z_from), -Eigen::Vector3d::UnitZ(), depth, hit);
}

bool World::overlaps_any_box(const Eigen::Isometry3d& X_WO, const Eigen::Vector3d& size) const {
  const Eigen::Vector3d half_o = 0.5 * size;
  Eigen::AlignedBox3d query;
  for (int i = 0; i < 8; ++i) query.extend(X_WO * corner(half_o, i));
  const Eigen::Matrix3d R_WO = X_WO.linear();
  bool overlap = false;
  impl_->query_aabb(query, [&](int b) {
    if (overlap) return;
    const Impl::BoxGeometry& g = impl_->boxes[b];
    const Eigen::Matrix3d R_WB = g.R_BW.transpose();
    const Eigen::Vector3d delta = g.center_W - X_WO.translation();
    // Separating axis test over the 3 + 3 face normals and the 9 edge cross products;
    // boxes that only touch (penetration under 1 micrometre) do not overlap.
    auto separated_along = [&](Eigen::Vector3d axis) {
      const double norm = axis.norm();
      if (norm < 1e-9) return false;
      axis /= norm;
      double ro = 0.0, rb = 0.0;
      for (int k = 0; k < 3; ++k) {
        ro += half_o[k] * std::abs(axis.dot(R_WO.col(k)));
        rb += g.half[k] * std::abs(axis.dot(R_WB.col(k)));
      }
      return std::abs(axis.dot(delta)) >= ro + rb - 1e-6;
    };
    for (int k = 0; k < 3; ++k) {
      if (separated_along(R_WO.col(k)) || separated_along(R_WB.col(k))) return;
    }
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        if (separated_along(R_WO.col(i).cross(R_WB.col(j)))) return;
      }
    }
    overlap = true;
  });
  return overlap;
}

Eigen::AlignedBox3d World::bounds(double margin_m) const {
  const Course& c = impl_->course;
  Eigen::AlignedBox3d box;
  box.extend(Eigen::Vector3d(c.start_x, c.start_y, c.ground_z));
  box.extend(Eigen::Vector3d(c.goal_x, c.goal_y, c.ground_z));
  for (const Eigen::AlignedBox3d& aabb : impl_->aabbs) box.extend(aabb);
  box.min().z() = std::min(box.min().z(), c.ground_z);
  box.min().head<2>().array() -= margin_m;
  box.max().head<2>().array() += margin_m;
  return box;
}

std::vector<Face> World::walkable_faces(double max_slope_deg, double margin_m) const {
  std::vector<Face> faces;
  const Course& c = impl_->course;

  const Eigen::AlignedBox3d all = bounds(margin_m);
  Face ground;
  ground.normal_W = Eigen::Vector3d::UnitZ();
  ground.offset = 0.0 - c.ground_z;  // +0 rather than -0 for a ground at z = 0
  ground.polygon_W = {Eigen::Vector3d(all.min().x(), all.min().y(), c.ground_z),
                      Eigen::Vector3d(all.max().x(), all.min().y(), c.ground_z),
                      Eigen::Vector3d(all.max().x(), all.max().y(), c.ground_z),
                      Eigen::Vector3d(all.min().x(), all.max().y(), c.ground_z)};
  faces.push_back(ground);

  const double min_nz = std::cos(max_slope_deg * kDegToRad);
  for (std::size_t b = 0; b < c.boxes.size(); ++b) {
    const Box& box = c.boxes[b];
    const Eigen::Vector3d half = 0.5 * box.size;
    const Eigen::Matrix3d R_WB = box.X_WB.linear();
    for (int f = 0; f < 6; ++f) {
      const FaceFrame ff = face_frame(f);
      Eigen::Vector3d n_B = Eigen::Vector3d::Zero();
      n_B[ff.axis] = ff.sign;
      const Eigen::Vector3d n_W = R_WB * n_B;
      if (n_W.z() < min_nz) continue;
      const Eigen::Vector3d u_W = R_WB * ff.axis_u, v_W = R_WB * ff.axis_v;
      const Eigen::Vector3d center_W = box.X_WB * (n_B * half[ff.axis]);
      const double half_u = std::abs(ff.axis_u.dot(half)), half_v = std::abs(ff.axis_v.dot(half));
      Polygon2 face_poly = {Vec2(half_u, -half_v), Vec2(half_u, half_v), Vec2(-half_u, half_v),
                            Vec2(-half_u, -half_v)};
      bool below_ground = true;
      for (const Vec2& p : face_poly) {
        below_ground = below_ground && (center_W + p.x() * u_W + p.y() * v_W).z() < c.ground_z;
      }
      if (below_ground) continue;

      // Where other boxes reach into the clearance slab above the face, cut their
      // footprint (projected on the face plane) away.
      Eigen::AlignedBox3d slab;
      for (const Vec2& p : face_poly) {
        const Eigen::Vector3d q = center_W + p.x() * u_W + p.y() * v_W;
        slab.extend(q);
        slab.extend(q + kCoverClearance_m * n_W);
      }
      std::vector<Polygon2> pieces = {face_poly};
      impl_->query_aabb(slab, [&](int other) {
        if (other == static_cast<int>(b) || pieces.empty()) return;
        const Box& ob = c.boxes[other];
        const Eigen::Vector3d ohalf = 0.5 * ob.size;
        std::array<Eigen::Vector3d, 8> corners_W;
        std::array<double, 8> height;
        for (int i = 0; i < 8; ++i) {
          corners_W[i] = ob.X_WB * corner(ohalf, i);
          height[i] = n_W.dot(corners_W[i] - center_W);
        }
        constexpr double kBelow_m = 1e-4;
        Polygon2 footprint;
        auto add = [&](const Eigen::Vector3d& p) {
          const Eigen::Vector3d r = p - center_W;
          footprint.emplace_back(u_W.dot(r), v_W.dot(r));
        };
        for (int i = 0; i < 8; ++i) {
          if (height[i] >= -kBelow_m && height[i] <= kCoverClearance_m) add(corners_W[i]);
        }
        for (int i = 0; i < 8; ++i) {
          for (int bit = 1; bit < 8; bit <<= 1) {
            const int j = i | bit;
            if (j == i) continue;
            for (double level : {-kBelow_m, kCoverClearance_m}) {
              const double hi = height[i] - level, hj = height[j] - level;
              if ((hi < 0) != (hj < 0)) add(corners_W[i] + (corners_W[j] - corners_W[i]) * (hi / (hi - hj)));
            }
          }
        }
        const Polygon2 cover = convex_hull(footprint);
        if (cover.empty()) return;
        std::vector<Polygon2> next;
        for (const Polygon2& piece : pieces) {
          for (Polygon2& rest : subtract_convex(piece, cover)) next.push_back(std::move(rest));
        }
        pieces.swap(next);
      });

      for (const Polygon2& piece : pieces) {
        if (polygon_area(piece) < kMinPieceArea_m2) continue;
        Face face;
        face.box = static_cast<int>(b);
        face.face = f;
        face.normal_W = n_W;
        face.offset = -n_W.dot(center_W);
        for (const Vec2& p : piece) face.polygon_W.push_back(center_W + p.x() * u_W + p.y() * v_W);
        faces.push_back(std::move(face));
      }
    }
  }
  return faces;
}

}  // namespace foothold::terrain
