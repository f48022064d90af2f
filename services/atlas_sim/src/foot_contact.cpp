#include "foothold/atlas_sim/foot_contact.hpp"

#include <algorithm>
#include <cmath>
#include <vector>

namespace foothold::atlas_sim {
namespace {

// Area of the convex hull of `points` (Andrew's monotone chain; sorts in place).
double hull_area(std::vector<Eigen::Vector2d>* points, std::vector<Eigen::Vector2d>* hull) {
  auto& p = *points;
  if (p.size() < 3) return 0.0;
  std::sort(p.begin(), p.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  hull->assign(2 * p.size(), Eigen::Vector2d::Zero());
  std::size_t k = 0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && cross((*hull)[k - 2], (*hull)[k - 1], p[i]) <= 0) --k;
    (*hull)[k++] = p[i];
  }
  for (std::size_t i = p.size() - 1, lower = k + 1; i > 0; --i) {
    while (k >= lower && cross((*hull)[k - 2], (*hull)[k - 1], p[i - 1]) <= 0) --k;
    (*hull)[k++] = p[i - 1];
  }
  double area2 = 0.0;
  for (std::size_t i = 0; i + 1 < k; ++i) {
    area2 += (*hull)[i].x() * (*hull)[i + 1].y() - (*hull)[i + 1].x() * (*hull)[i].y();
  }
  return 0.5 * std::abs(area2);
}

double smoothstep(double t) {
  t = std::clamp(t, 0.0, 1.0);
  return t * t * (3.0 - 2.0 * t);
}

}  // namespace

Landing settle_foot(const terrain::World& world, const ContactOptions& options, double x_m,
                    double y_m, double yaw_rad, double z_from_m) {
  const int n_along = std::max(2, options.samples_along);
  const int n_across = std::max(2, options.samples_across);
  const double c = std::cos(yaw_rad), s = std::sin(yaw_rad);

  // Two passes over the sole samples (the highest point, then the samples on its face)
  // instead of storing the hits: a landing allocates nothing.
  Landing landing;
  terrain::RayHit top;
  top.point_W.setZero();
  top.normal_W = Eigen::Vector3d::UnitZ();
  bool any = false;
  auto sample_xy = [&](int i, int j, double* px, double* py) {
    const double u = (static_cast<double>(i) / (n_along - 1) - 0.5) * options.sole_length_m;
    const double v = (static_cast<double>(j) / (n_across - 1) - 0.5) * options.sole_width_m;
    *px = x_m + c * u - s * v;
    *py = y_m + s * u + c * v;
  };
  // A sample in a crack between two blocks can hit a side face leaning 10 deg off vertical
  // (a pitched ramp block's back) just under its top edge. No sole rests on such a face, and
  // extrapolating its plane to the sole centre put one landing 0.8 m high: faces steeper than
  // kSteepNz only count when nothing else is under the sole.
  constexpr double kSteepNz = 0.5;  // 60 deg from horizontal
  terrain::RayHit steep_top = top;
  bool any_steep = false;
  for (int i = 0; i < n_along; ++i) {
    for (int j = 0; j < n_across; ++j) {
      double px, py;
      sample_xy(i, j, &px, &py);
      terrain::RayHit hit;
      if (!world.surface_below(px, py, z_from_m, &hit)) continue;
      if (std::abs(hit.normal_W.normalized().z()) < kSteepNz) {
        if (!any_steep || hit.point_W.z() > steep_top.point_W.z()) steep_top = hit;
        any_steep = true;
        continue;
      }
      if (!any || hit.point_W.z() > top.point_W.z()) top = hit;
      any = true;
    }
  }
  if (!any && !any_steep) return landing;
  if (!any) top = steep_top;

  constexpr double kOnPlane_m = 0.005;
  const double kSameNormalCos = std::cos(2.0 * M_PI / 180.0);
  const Eigen::Vector3d top_normal = top.normal_W.normalized();
  // The support polygon: the convex hull of the sole cells resting on the landing plane
  // (coplanar faces either side of a crack carry the foot together, as a real sole would
  // bridge it). Buffers are reused, so a landing allocates nothing after the first.
  thread_local std::vector<Eigen::Vector2d> corners, hull;
  corners.clear();
  for (int i = 0; i < n_along; ++i) {
    for (int j = 0; j < n_across; ++j) {
      double px, py;
      sample_xy(i, j, &px, &py);
      terrain::RayHit hit;
      if (world.surface_below(px, py, z_from_m, &hit) &&
          std::abs(top_normal.dot(hit.point_W - top.point_W)) <= kOnPlane_m &&
          top_normal.dot(hit.normal_W.normalized()) >= kSameNormalCos) {
        for (double di : {-0.5, 0.5}) {
          for (double dj : {-0.5, 0.5}) corners.emplace_back(i + di, j + dj);
        }
      }
    }
  }
  const double on_face = hull_area(&corners, &hull);

  Eigen::Vector3d n = top.normal_W.normalized();
  if (n.z() < 0.0) n = -n;
  landing.found = true;
  landing.box = top.box;
  landing.face = top.face;
  landing.support_fraction = on_face / (n_along * n_across);
  landing.slope_deg = std::acos(std::clamp(n.z(), -1.0, 1.0)) * 180.0 / M_PI;

  const Eigen::Vector3d heading(c, s, 0.0);
  Eigen::Vector3d x_axis = heading - heading.dot(n) * n;
  if (x_axis.norm() < 1e-9) x_axis = Eigen::Vector3d::UnitX();  // a vertical face; it fails on slope anyway
  x_axis.normalize();
  const Eigen::Vector3d y_axis = n.cross(x_axis);
  landing.X_WF.linear().col(0) = x_axis;
  landing.X_WF.linear().col(1) = y_axis;
  landing.X_WF.linear().col(2) = n;
  // The sole centre: on the landing plane, vertically under the commanded (x, y).
  const Eigen::Vector3d& p0 = top.point_W;
  const double z = std::abs(n.z()) > 1e-6
                       ? p0.z() - (n.x() * (x_m - p0.x()) + n.y() * (y_m - p0.y())) / n.z()
                       : p0.z();
  landing.X_WF.translation() = Eigen::Vector3d(x_m, y_m, z);
  return landing;
}

Eigen::Isometry3d swing_pose(const Eigen::Isometry3d& X_W_start, const Eigen::Isometry3d& X_W_end,
                             double apex_z_m, double s) {
  s = std::clamp(s, 0.0, 1.0);
  const double across = smoothstep((s - 0.15) / 0.7);
  const Eigen::Vector3d& p0 = X_W_start.translation();
  const Eigen::Vector3d& p1 = X_W_end.translation();
  double z;
  if (s < 0.3) {
    z = p0.z() + (apex_z_m - p0.z()) * smoothstep(s / 0.3);
  } else if (s > 0.7) {
    z = apex_z_m + (p1.z() - apex_z_m) * smoothstep((s - 0.7) / 0.3);
  } else {
    z = apex_z_m;
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  const Eigen::Quaterniond q0(X_W_start.rotation()), q1(X_W_end.rotation());
  X.linear() = q0.slerp(across, q1).toRotationMatrix();
  X.translation() = Eigen::Vector3d(p0.x() + (p1.x() - p0.x()) * across,
                                    p0.y() + (p1.y() - p0.y()) * across, z);
  return X;
}

double first_swing_collision(const terrain::World& world, const ContactOptions& options,
                             const Eigen::Isometry3d& X_W_start, const Eigen::Isometry3d& X_W_end,
                             double apex_z_m) {
  const Eigen::Vector3d size(options.sole_length_m - 2.0 * options.swing_shrink_m,
                             options.sole_width_m - 2.0 * options.swing_shrink_m,
                             options.foot_height_m);
  const Eigen::Vector3d centre_F(0.0, 0.0, options.swing_clearance_m + 0.5 * options.foot_height_m);
  const int n = std::max(2, options.swing_samples);
  for (int i = 1; i <= n; ++i) {
    const double s = static_cast<double>(i) / n;
    Eigen::Isometry3d X_WO = swing_pose(X_W_start, X_W_end, apex_z_m, s);
    X_WO.translation() = X_WO * centre_F;
    if (world.overlaps_any_box(X_WO, size)) return s;
  }
  return -1.0;
}

}  // namespace foothold::atlas_sim
