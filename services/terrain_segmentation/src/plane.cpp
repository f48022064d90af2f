#include "foothold/terrain_segmentation/plane.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>

namespace foothold::terrain_segmentation {

bool IncrementalPlaneEstimator::fit(const Eigen::Vector3f& toward, Plane* plane,
                                    float* rms_m) const {
  if (count_ < 3) return false;
  const double n = count_;
  const Eigen::Vector3d mean = sum_ / n;
  const Eigen::Matrix3d covariance = sum_sq_ / n - mean * mean.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> solver;
  solver.computeDirect(covariance);
  const Eigen::Vector3d eigenvalues = solver.eigenvalues();  // ascending
  // Collinear (or coincident) points: the two smallest spreads are both ~0 and the normal is
  // arbitrary about the line.
  if (!(eigenvalues(1) > 1e-10)) return false;
  Eigen::Vector3d normal = solver.eigenvectors().col(0).normalized();
  if (normal.dot(toward.cast<double>()) < 0) normal = -normal;
  const Eigen::Vector3d centroid = origin_ + mean;
  plane->normal = normal.cast<float>();
  plane->d = static_cast<float>(-normal.dot(centroid));
  if (rms_m) *rms_m = static_cast<float>(std::sqrt(std::max(0.0, eigenvalues(0))));
  return true;
}

bool fit_plane(const std::vector<Eigen::Vector3f>& points, const std::vector<uint32_t>* indices,
               const Eigen::Vector3f& toward, Plane* plane, float* rms_m) {
  IncrementalPlaneEstimator estimator;
  if (indices) {
    for (uint32_t i : *indices) estimator.add(points[i]);
  } else {
    for (const Eigen::Vector3f& p : points) estimator.add(p);
  }
  return estimator.fit(toward, plane, rms_m);
}

}  // namespace foothold::terrain_segmentation
