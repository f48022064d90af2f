// Course files and the World's geometry, checked against independent analytic computations.
#include "foothold/common/terrain_course.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>

namespace ft = foothold::terrain;
using Eigen::Vector3d;

namespace {

std::string course_text(const std::string& boxes) {
  return "name: test\nground_z: 0.0\nboxes:\n" + boxes + "start: [0, 0, 0]\ngoal: [3, 0]\n";
}

std::string error_of(const std::string& yaml) {
  try {
    ft::parse_course(yaml, "course.yaml");
  } catch (const ft::CourseError& e) {
    return e.what();
  }
  return "";
}

ft::Box make_box(const Vector3d& c, const Vector3d& size, const Vector3d& rpy_deg) {
  ft::Box b;
  b.center_W = c;
  b.size = size;
  b.rpy_deg = rpy_deg;
  const Vector3d r = rpy_deg * M_PI / 180.0;
  b.X_WB = Eigen::Isometry3d::Identity();
  b.X_WB.linear() = (Eigen::AngleAxisd(r.z(), Vector3d::UnitZ()) *
                     Eigen::AngleAxisd(r.y(), Vector3d::UnitY()) *
                     Eigen::AngleAxisd(r.x(), Vector3d::UnitX()))
                        .toRotationMatrix();
  b.X_WB.translation() = c;
  return b;
}

// Independent reference: intersect the ray with each face plane of each box and keep the
// nearest point that lies inside the face rectangle (no slabs, no hierarchy).
struct Reference {
  double range = INFINITY;
  int box = -1, face = -1;
};
Reference reference_raycast(const ft::Course& course, const Vector3d& o, const Vector3d& d,
                            double max_range) {
  Reference best;
  if (d.z() < 0 && o.z() > course.ground_z) {
    const double t = (course.ground_z - o.z()) / d.z();
    if (t <= max_range) best.range = t;
  }
  for (std::size_t b = 0; b < course.boxes.size(); ++b) {
    const ft::Box& box = course.boxes[b];
    const Eigen::Matrix3d R = box.X_WB.linear();
    for (int f = 0; f < 6; ++f) {
      const int axis = f / 2;
      const double sign = f % 2 == 0 ? 1.0 : -1.0;
      const Vector3d n = sign * R.col(axis);
      const Vector3d p0 = box.center_W + n * 0.5 * box.size[axis];
      const double denom = n.dot(d);
      if (denom >= 0) continue;  // only faces seen from outside
      const double t = n.dot(p0 - o) / denom;
      if (t <= 0 || t > max_range || t >= best.range) continue;
      const Vector3d local = R.transpose() * (o + t * d - box.center_W);
      bool inside = true;
      for (int k = 0; k < 3; ++k) {
        if (k != axis) inside = inside && std::abs(local[k]) <= 0.5 * box.size[k];
      }
      if (!inside) continue;
      // A face hit from outside only counts when the origin is outside the box.
      const Vector3d lo = R.transpose() * (o - box.center_W);
      if ((lo.array().abs() <= 0.5 * box.size.array()).all()) continue;
      best = {t, static_cast<int>(b), f};
    }
  }
  return best;
}

ft::Course random_course(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> xy(-5, 5), z(0.0, 1.0), side(0.1, 0.8), angle(-40, 40);
  ft::Course course;
  course.name = "random";
  for (int i = 0; i < n; ++i) {
    course.boxes.push_back(make_box(Vector3d(xy(rng), xy(rng), z(rng)),
                                    Vector3d(side(rng), side(rng), side(rng)),
                                    Vector3d(angle(rng), angle(rng), 4 * angle(rng))));
  }
  return course;
}

double area_of(const ft::Face& face) {
  Vector3d sum = Vector3d::Zero();
  for (std::size_t i = 0; i < face.polygon_W.size(); ++i) {
    sum += face.polygon_W[i].cross(face.polygon_W[(i + 1) % face.polygon_W.size()]);
  }
  return 0.5 * sum.dot(face.normal_W);
}

}  // namespace

TEST(CourseFile, ParsesFieldsAndRotation) {
  const ft::Course c = ft::parse_course(
      "name: demo\nground_z: -0.1\nboxes:\n"
      "  - {center: [1, 2, 0.07], size: [0.4, 0.39, 0.14]}\n"
      "  - {center: [2, 0, 0.2], size: [0.4, 0.4, 0.1], rpy_deg: [0, 15, 90]}\n"
      "start: [0.5, -0.5, 90]\ngoal: [4, 1]\n",
      "demo.yaml");
  EXPECT_EQ(c.name, "demo");
  EXPECT_DOUBLE_EQ(c.ground_z, -0.1);
  ASSERT_EQ(c.boxes.size(), 2u);
  EXPECT_EQ(c.boxes[0].line, 4);
  EXPECT_EQ(c.boxes[1].line, 5);
  EXPECT_NEAR(c.start_yaw_rad, M_PI / 2, 1e-12);
  EXPECT_DOUBLE_EQ(c.goal_x, 4);
  // Rz(90) Ry(15): the box x axis is the world y axis tilted down by 15 degrees.
  const Vector3d x_axis = c.boxes[1].X_WB.linear().col(0);
  EXPECT_NEAR(x_axis.x(), 0.0, 1e-12);
  EXPECT_NEAR(x_axis.y(), std::cos(15 * M_PI / 180), 1e-12);
  EXPECT_NEAR(x_axis.z(), -std::sin(15 * M_PI / 180), 1e-12);
}

TEST(CourseFile, FlatCourseNeedsNoBoxes) {
  const ft::Course c = ft::parse_course("name: flat\nstart: [0, 0, 0]\ngoal: [5, 0]\n", "flat.yaml");
  EXPECT_TRUE(c.boxes.empty());
  EXPECT_DOUBLE_EQ(c.ground_z, 0.0);
}

TEST(CourseFile, ErrorsNameFileLineAndField) {
  EXPECT_EQ(error_of(course_text("  - {center: [0, 0, 0], size: [0.4, 0.4, 0.1]}\n"
                                 "  - {center: [1, 0, 0], size: [0.4, -0.4, 0.1]}\n")),
            "course.yaml:5: field 'boxes[1].size[1]': must be positive, got -0.400000");
  EXPECT_EQ(error_of(course_text("  - {center: [0, .nan, 0], size: [0.4, 0.4, 0.1]}\n")),
            "course.yaml:4: field 'boxes[0].center[1]': is NaN");
  EXPECT_EQ(error_of(course_text("  - {center: [0, 0], size: [0.4, 0.4, 0.1]}\n")),
            "course.yaml:4: field 'boxes[0].center': expected a list of 3 numbers, got a list of 2");
  EXPECT_EQ(error_of(course_text("  - {center: [0, 0, 0], size: [0.4, 0.4, 0.1], rpy: [0, 0, 0]}\n")),
            "course.yaml:4: field 'boxes[0].rpy': unknown field (expected one of center, size, rpy_deg)");
  EXPECT_EQ(error_of(course_text("  - {center: [0, 0, zero], size: [0.4, 0.4, 0.1]}\n")),
            "course.yaml:4: field 'boxes[0].center[2]': expected a number, got \"zero\"");
  EXPECT_EQ(error_of(course_text("  - {center: [0, 0, 0], size: [0.4, 0.4, 1e9]}\n")),
            "course.yaml:4: field 'boxes[0].size[2]': 1e+09 is out of range (|value| <= 100)");
  EXPECT_EQ(error_of("name: x\nboxes: []\ngoal: [1, 1]\n"), "course.yaml:1: field 'start': is missing");
  EXPECT_EQ(error_of("name: x\nstart: [0, 0, 0]\ngoal: [1, 1]\nlength: 3\n"),
            "course.yaml:4: field 'length': unknown field (expected one of name, ground_z, boxes, start, goal)");
  EXPECT_NE(error_of("name: x\nstart: [0, 0, 0\ngoal: [1, 1]\n").find("course.yaml:"), std::string::npos);
  EXPECT_NE(error_of("name: x\nstart: [0, 0, 0\ngoal: [1, 1]\n").find("YAML syntax error"),
            std::string::npos);
}

TEST(CourseFile, LoadNamesTheFile) {
  try {
    ft::load_course("/nonexistent/course.yaml");
    FAIL() << "no error";
  } catch (const ft::CourseError& e) {
    EXPECT_EQ(std::string(e.what()), "/nonexistent/course.yaml: cannot read course file");
  }
  const std::string path = std::string(FOOTHOLD_BINARY_DIR) + "/bad_course.yaml";
  std::ofstream(path) << "name: bad\nground_z: [1]\nstart: [0, 0, 0]\ngoal: [1, 1]\n";
  try {
    ft::load_course(path);
    FAIL() << "no error";
  } catch (const ft::CourseError& e) {
    EXPECT_EQ(std::string(e.what()), path + ":2: field 'ground_z': expected a number, got a list");
  }
}

TEST(WorldRaycast, AxisAlignedBoxAnalytic) {
  ft::Course c;
  c.boxes.push_back(make_box(Vector3d(2, 0, 0.07), Vector3d(0.4, 0.39, 0.14), Vector3d::Zero()));
  const ft::World world(c);
  ft::RayHit hit;
  // From 1.5 m up, 45 degrees down towards +x: enters the top face at z = 0.14.
  const Vector3d o(0.5, 0.1, 1.5);
  const Vector3d d = Vector3d(1, 0, -1).normalized();
  ASSERT_TRUE(world.raycast(o, d, 30, &hit));
  // Top plane z = 0.14 at t = (1.5 - 0.14) * sqrt(2): x = 0.5 + 1.36 = 1.86 is inside [1.8, 2.2].
  EXPECT_NEAR(hit.range, 1.36 * std::sqrt(2.0), 1e-12);
  EXPECT_EQ(hit.box, 0);
  EXPECT_EQ(hit.face, 4);
  EXPECT_NEAR((hit.normal_W - Vector3d::UnitZ()).norm(), 0, 1e-12);
  // Horizontal ray at z = 0.1 hits the -x face at x = 1.8.
  ASSERT_TRUE(world.raycast(Vector3d(0, 0, 0.1), Vector3d::UnitX(), 30, &hit));
  EXPECT_NEAR(hit.range, 1.8, 1e-12);
  EXPECT_EQ(hit.face, 1);
  EXPECT_NEAR((hit.normal_W + Vector3d::UnitX()).norm(), 0, 1e-12);
  // Past max range: nothing; looking up: nothing.
  EXPECT_FALSE(world.raycast(Vector3d(0, 0, 0.1), Vector3d::UnitX(), 1.7, &hit));
  EXPECT_FALSE(world.raycast(Vector3d(0, 0, 0.1), Vector3d::UnitZ(), 30, &hit));
  // Straight down beside the box: the ground.
  ASSERT_TRUE(world.raycast(Vector3d(1, 0, 1), -Vector3d::UnitZ(), 30, &hit));
  EXPECT_EQ(hit.box, -1);
  EXPECT_NEAR(hit.range, 1.0, 1e-12);
  // From inside the box the box is not seen; the ray goes on to the ground.
  ASSERT_TRUE(world.raycast(Vector3d(2, 0, 0.1), -Vector3d::UnitZ(), 30, &hit));
  EXPECT_EQ(hit.box, -1);
}

TEST(WorldRaycast, TiltedTopMatchesPlane) {
  ft::Course c;
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.2), Vector3d(0.4, 0.39, 0.14), Vector3d(0, 15, 0)));
  const ft::World world(c);
  const Eigen::Matrix3d R = c.boxes[0].X_WB.linear();
  const Vector3d n = R.col(2);
  const Vector3d p0 = c.boxes[0].center_W + 0.07 * n;
  for (double x : {-0.15, -0.05, 0.0, 0.08, 0.15}) {
    ft::RayHit hit;
    ASSERT_TRUE(world.surface_below(x, 0.05, 2.0, &hit));
    // n . (p - p0) = 0 solved for z.
    const double z = p0.z() - (n.x() * (x - p0.x()) + n.y() * (0.05 - p0.y())) / n.z();
    EXPECT_NEAR(hit.point_W.z(), z, 1e-12) << x;
    EXPECT_NEAR(std::acos(hit.normal_W.z()) * 180 / M_PI, 15.0, 1e-9);
  }
}

TEST(WorldRaycast, MatchesBruteForceOnRandomRotatedBoxes) {
  std::mt19937 rng(7);
  const ft::Course course = random_course(rng, 300);
  const ft::World world(course);
  std::uniform_real_distribution<double> u(-1, 1);
  int hits = 0, box_hits = 0;
  for (int i = 0; i < 4000; ++i) {
    const Vector3d o(6 * u(rng), 6 * u(rng), 1.5 + u(rng));
    Vector3d d(u(rng), u(rng), u(rng) - 0.3);
    d.normalize();
    const Reference ref = reference_raycast(course, o, d, 20);
    ft::RayHit hit;
    const bool found = world.raycast(o, d, 20, &hit);
    ASSERT_EQ(found, std::isfinite(ref.range)) << i;
    if (!found) continue;
    ++hits;
    EXPECT_NEAR(hit.range, ref.range, 1e-9) << i;
    EXPECT_EQ(hit.box, ref.box) << i;
    if (ref.box >= 0) {
      ++box_hits;
      EXPECT_EQ(hit.face, ref.face) << i;
      EXPECT_LT(hit.normal_W.dot(d), 0.0);
    }
    EXPECT_NEAR((hit.point_W - (o + ref.range * d)).norm(), 0.0, 1e-9);
  }
  EXPECT_GT(box_hits, 500);  // the comparison must exercise boxes, not only the ground
  EXPECT_GT(hits - box_hits, 500);
}

TEST(WorldOverlap, TouchingIsNotOverlapping) {
  ft::Course c;
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.07), Vector3d(0.4, 0.4, 0.14), Vector3d::Zero()));
  const ft::World world(c);
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  // A foot resting on the top face.
  X.translation() = Vector3d(0, 0, 0.14 + 0.04);
  EXPECT_FALSE(world.overlaps_any_box(X, Vector3d(0.25, 0.15, 0.08)));
  X.translation().z() -= 0.01;
  EXPECT_TRUE(world.overlaps_any_box(X, Vector3d(0.25, 0.15, 0.08)));
  // Rotated 45 degrees beside the corner: the bounding boxes overlap but the boxes do not
  // (the corner is at 0.2 * sqrt(2) = 0.283 along the diagonal).
  X = Eigen::Isometry3d::Identity();
  X.linear() = Eigen::AngleAxisd(M_PI / 4, Vector3d::UnitZ()).toRotationMatrix();
  const double s = 0.2 / std::sqrt(2.0);
  X.translation() = Vector3d(0.2 + s + 0.01, 0.2 + s + 0.01, 0.07);
  EXPECT_FALSE(world.overlaps_any_box(X, Vector3d(0.4, 0.4, 0.14)));
  X.translation() = Vector3d(0.2 + s - 0.02, 0.2 + s - 0.02, 0.07);
  EXPECT_TRUE(world.overlaps_any_box(X, Vector3d(0.4, 0.4, 0.14)));
}

TEST(WorldFaces, UncoveredTopsWithPartialCover) {
  ft::Course c;
  c.goal_x = 3;
  // A block, a second block on it covering its +x half, and a block tilted 30 degrees.
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.07), Vector3d(0.4, 0.4, 0.14), Vector3d::Zero()));
  c.boxes.push_back(make_box(Vector3d(0.1, 0, 0.21), Vector3d(0.2, 0.4, 0.14), Vector3d::Zero()));
  c.boxes.push_back(make_box(Vector3d(2, 0, 0.2), Vector3d(0.4, 0.4, 0.14), Vector3d(30, 0, 0)));
  const ft::World world(c);
  const std::vector<ft::Face> faces = world.walkable_faces(25, 0.5);
  ASSERT_FALSE(faces.empty());
  EXPECT_EQ(faces[0].box, -1);
  const Eigen::AlignedBox3d b = world.bounds(0.5);
  EXPECT_NEAR(area_of(faces[0]), b.sizes().x() * b.sizes().y(), 1e-9);
  double area0 = 0, area1 = 0;
  int tilted = 0;
  for (std::size_t i = 1; i < faces.size(); ++i) {
    const ft::Face& f = faces[i];
    EXPECT_GT(area_of(f), 0.0) << "polygon must be counter-clockwise seen from above";
    for (const Vector3d& p : f.polygon_W) EXPECT_NEAR(f.normal_W.dot(p) + f.offset, 0, 1e-12);
    if (f.box == 0) area0 += area_of(f);
    if (f.box == 1) area1 += area_of(f);
    if (f.box == 2) ++tilted;
    EXPECT_EQ(f.face, 4);
  }
  EXPECT_NEAR(area0, 0.2 * 0.4, 1e-9);  // the -x half of the lower block
  EXPECT_NEAR(area1, 0.2 * 0.4, 1e-9);
  EXPECT_EQ(tilted, 0);
  EXPECT_EQ(world.walkable_faces(35, 0.5).size(), faces.size() + 1);
}

TEST(WorldFaces, CornerCoverLeavesConvexPieces) {
  ft::Course c;
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.07), Vector3d(0.4, 0.4, 0.14), Vector3d::Zero()));
  c.boxes.push_back(make_box(Vector3d(0.2, 0.2, 0.21), Vector3d(0.2, 0.2, 0.14), Vector3d(0, 0, 45)));
  const ft::World world(c);
  double area = 0;
  for (const ft::Face& f : world.walkable_faces(25, 0.1)) {
    if (f.box != 0) continue;
    area += area_of(f);
    // Convex: every turn is to the left.
    for (std::size_t i = 0; i < f.polygon_W.size(); ++i) {
      const Vector3d& a = f.polygon_W[i];
      const Vector3d& p = f.polygon_W[(i + 1) % f.polygon_W.size()];
      const Vector3d& q = f.polygon_W[(i + 2) % f.polygon_W.size()];
      EXPECT_GE((p - a).cross(q - p).z(), -1e-12);
    }
  }
  // The diamond of half-diagonal 0.1 * sqrt(2) centred on the corner covers a quarter of its
  // area (0.04 m^2 / 4) of the lower top.
  EXPECT_NEAR(area, 0.16 - 0.01, 1e-9);
}

TEST(WorldSurfaceBelow, StackPicksTheTopmost) {
  ft::Course c;
  c.ground_z = -0.05;
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.07), Vector3d(0.4, 0.4, 0.14), Vector3d::Zero()));
  c.boxes.push_back(make_box(Vector3d(0, 0, 0.21), Vector3d(0.4, 0.4, 0.14), Vector3d::Zero()));
  const ft::World world(c);
  ft::RayHit hit;
  ASSERT_TRUE(world.surface_below(0.1, 0.1, 2.0, &hit));
  EXPECT_NEAR(hit.point_W.z(), 0.28, 1e-12);
  EXPECT_EQ(hit.box, 1);
  // Starting inside the upper block, the first surface seen is the lower block's top.
  ASSERT_TRUE(world.surface_below(0.1, 0.1, 0.2, &hit));
  EXPECT_EQ(hit.box, 0);
  EXPECT_NEAR(hit.point_W.z(), 0.14, 1e-12);
  ASSERT_TRUE(world.surface_below(1.0, 0.0, 2.0, &hit));
  EXPECT_NEAR(hit.point_W.z(), -0.05, 1e-12);
  EXPECT_FALSE(world.surface_below(1.0, 0.0, -0.1, &hit));
}
