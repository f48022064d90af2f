// A plane n . p + d = 0 and least-squares plane fitting.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace foothold::terrain_segmentation {

struct Plane {
  Eigen::Vector3f normal = Eigen::Vector3f::UnitZ();  // unit
  float d = 0.0f;
  float distance(const Eigen::Vector3f& p) const { return normal.dot(p) + d; }
};

/// Accumulates points one at a time and fits the least-squares plane on demand (Algorithm 2
/// updates its estimate after every accepted point; adding is O(1), fitting a 3x3 eigen
/// problem). Sums are taken relative to the first point so float clouds far from the origin
/// keep their precision.
class IncrementalPlaneEstimator {
 public:
  void reset() {
    count_ = 0;
    sum_.setZero();
    sum_sq_.setZero();
  }
  void add(const Eigen::Vector3f& p) {
    if (count_ == 0) origin_ = p.cast<double>();
    const Eigen::Vector3d q = p.cast<double>() - origin_;
    sum_ += q;
    sum_sq_ += q * q.transpose();
    ++count_;
  }
  int count() const { return count_; }
  /// The least-squares plane through the points added so far (needs >= 3 points), its normal
  /// oriented to have a non-negative dot product with `toward`, and the RMS distance of the
  /// points to it. Returns false when the points are (nearly) collinear.
  bool fit(const Eigen::Vector3f& toward, Plane* plane, float* rms_m = nullptr) const;

 private:
  int count_ = 0;
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d sum_ = Eigen::Vector3d::Zero();
  Eigen::Matrix3d sum_sq_ = Eigen::Matrix3d::Zero();
};

/// Least-squares plane of points[indices] (all points when indices is null), see fit().
bool fit_plane(const std::vector<Eigen::Vector3f>& points, const std::vector<uint32_t>* indices,
               const Eigen::Vector3f& toward, Plane* plane, float* rms_m = nullptr);

}  // namespace foothold::terrain_segmentation
