// The shipped courses (config/terrain/*.yaml) load, and each can be walked by the robot of
// the issue: 0.25 x 0.15 m feet that must rest fully on one face no steeper than 25 degrees,
// steps of at most 0.35 m forward and 0.25 m up or down.
#include "foothold/common/terrain_course.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <deque>
#include <vector>

namespace ft = foothold::terrain;

namespace {

constexpr double kFootLength_m = 0.25, kFootWidth_m = 0.15;
constexpr double kMaxForward_m = 0.35, kMaxBackward_m = 0.15;
constexpr double kMinWidth_m = 0.15, kMaxWidth_m = 0.40;
constexpr double kMaxStepZ_m = 0.25;
constexpr double kMaxSlope_deg = 25.0;
constexpr double kGrid_m = 0.025;
// Footholds stay within this distance of the start-goal line, so that no course can be
// passed by walking around its blocks on the ground (every course is wider than this).
constexpr double kCorridorHalfWidth_m = 0.45;

struct Foothold {
  double x, y, z;
};

// A foothold (yaw 0) is valid when a 5 x 3 grid of points over the sole all land on the same
// face of the same box (or on the ground), the face is shallow enough, and the sole's
// heights agree with one plane (no point lands on a lower surface).
bool foothold_at(const ft::World& world, double x, double y, Foothold* out) {
  int box = -2, face = -2;
  double z_sum = 0;
  int n = 0;
  for (int i = 0; i < 5; ++i) {
    for (int j = 0; j < 3; ++j) {
      const double px = x + (i - 2) * 0.5 * kFootLength_m * 0.95 / 2;
      const double py = y + (j - 1) * 0.5 * kFootWidth_m * 0.95;
      ft::RayHit hit;
      if (!world.surface_below(px, py, 5.0, &hit)) return false;
      if (n == 0) {
        box = hit.box;
        face = hit.face;
        if (std::acos(hit.normal_W.z()) * 180 / M_PI > kMaxSlope_deg) return false;
      } else if (hit.box != box || hit.face != face) {
        return false;
      }
      z_sum += hit.point_W.z();
      ++n;
    }
  }
  *out = {x, y, z_sum / n};
  return true;
}

// Breadth-first search over (stance foot, which foot) with the other foot swinging next.
bool walkable(const ft::Course& course, int* steps) {
  const ft::World world(course);
  const Eigen::AlignedBox3d bounds = world.bounds(1.0);
  const int nx = static_cast<int>(std::ceil(bounds.sizes().x() / kGrid_m));
  const int ny = static_cast<int>(std::ceil(bounds.sizes().y() / kGrid_m));
  std::vector<int> index(static_cast<std::size_t>(nx) * ny, -1);
  std::vector<Foothold> holds;
  const Eigen::Vector2d start(course.start_x, course.start_y), goal(course.goal_x, course.goal_y);
  const Eigen::Vector2d along = (goal - start).normalized();
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      const Eigen::Vector2d p(bounds.min().x() + i * kGrid_m, bounds.min().y() + j * kGrid_m);
      const Eigen::Vector2d r = p - start;
      if (std::abs(r.x() * along.y() - r.y() * along.x()) > kCorridorHalfWidth_m) continue;
      Foothold f;
      if (foothold_at(world, bounds.min().x() + i * kGrid_m, bounds.min().y() + j * kGrid_m, &f)) {
        index[static_cast<std::size_t>(i) * ny + j] = static_cast<int>(holds.size());
        holds.push_back(f);
      }
    }
  }
  auto cell = [&](double x, double y) {
    const int i = static_cast<int>(std::lround((x - bounds.min().x()) / kGrid_m));
    const int j = static_cast<int>(std::lround((y - bounds.min().y()) / kGrid_m));
    if (i < 0 || j < 0 || i >= nx || j >= ny) return -1;
    return index[static_cast<std::size_t>(i) * ny + j];
  };
  // State 2 * hold + side: the stance foot is on `hold`, side 0 = left (the right swings).
  std::vector<int> depth(holds.size() * 2, -1);
  std::deque<int> queue;
  const double c = std::cos(course.start_yaw_rad), s = std::sin(course.start_yaw_rad);
  for (int side = 0; side < 2; ++side) {
    const double lateral = side == 0 ? 0.13 : -0.13;
    const int h = cell(course.start_x - s * lateral, course.start_y + c * lateral);
    if (h < 0) continue;
    depth[2 * h + side] = 0;
    queue.push_back(2 * h + side);
  }
  while (!queue.empty()) {
    const int state = queue.front();
    queue.pop_front();
    const Foothold& a = holds[state / 2];
    const int side = state % 2;
    if (std::hypot(a.x - course.goal_x, a.y - course.goal_y) < course.goal_tolerance_m + 0.1) {
      *steps = depth[state];
      return true;
    }
    for (double dx = -kMaxBackward_m; dx <= kMaxForward_m + 1e-9; dx += kGrid_m) {
      for (double w = kMinWidth_m; w <= kMaxWidth_m + 1e-9; w += kGrid_m) {
        const double dy = side == 0 ? -w : w;  // the right foot lands right of the left
        const int h = cell(a.x + dx, a.y + dy);
        if (h < 0 || std::abs(holds[h].z - a.z) > kMaxStepZ_m) continue;
        const int next = 2 * h + (1 - side);
        if (depth[next] >= 0) continue;
        depth[next] = depth[state] + 1;
        queue.push_back(next);
      }
    }
  }
  return false;
}

class ShippedCourse : public ::testing::TestWithParam<const char*> {};

}  // namespace

TEST_P(ShippedCourse, LoadsAndIsWalkable) {
  const ft::Course course =
      ft::load_course(std::string(FOOTHOLD_SOURCE_DIR) + "/config/terrain/" + GetParam());
  int steps = 0;
  EXPECT_TRUE(walkable(course, &steps)) << course.name;
  // A straight walk to the goal needs at least distance / max step steps.
  EXPECT_GE(steps, std::hypot(course.goal_x - course.start_x, course.goal_y - course.start_y) /
                       kMaxForward_m - 1);
  std::printf("%s: %zu boxes, %d steps to the goal\n", course.name.c_str(), course.boxes.size(), steps);
}

INSTANTIATE_TEST_SUITE_P(Courses, ShippedCourse,
                         ::testing::Values("flat.yaml", "thesis_lab_course.yaml",
                                           "drc_finals_like.yaml", "stairs.yaml"));

TEST(CourseWalkability, BlockedCourseIsNotWalkable) {
  // The goal on a platform 0.5 m high: no step reaches it.
  ft::Course course = ft::parse_course(
      "name: platform\nboxes:\n  - {center: [3, 0, 0.25], size: [1, 1, 0.5]}\n"
      "start: [0, 0, 0]\ngoal: [3, 0]\n", "platform.yaml");
  int steps = 0;
  EXPECT_FALSE(walkable(course, &steps));
}
