// Step 5 of Algorithm 1: planar region growing (thesis Algorithm 2).
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "foothold/terrain_segmentation/neighborhoods.hpp"
#include "foothold/terrain_segmentation/options.hpp"
#include "foothold/terrain_segmentation/plane.hpp"

namespace foothold::terrain_segmentation {

class GapTest;

struct GrownRegion {
  std::vector<uint32_t> points;   // indices into the grown cloud
  Plane plane;                    // least-squares plane of those points, normal toward +z
  float rms_m = 0.0f;
};

class RegionGrower {
 public:
  /// threads: workers for the passes that are per point or per region (results do not
  /// depend on it).
  explicit RegionGrower(const SegmentationOptions::Grow& options, int threads = 1)
      : options_(options), threads_(threads) {}

  /// Seeds at the flattest unlabelled point (lowest residual), then visits the neighbours of
  /// each accepted point, nearest first, accepting a neighbour when it is within
  /// max_plane_distance_m of the current plane estimate and its normal within max_angle_deg
  /// of the plane's; the estimate is updated as points join. Only points with eligible[i]
  /// take part, less those at the foot of a steep face rising beside them (the centroid of
  /// their neighbours with a normal 5 mm above that of their eligible ones: a riser's foot,
  /// which would put the tread's back into the riser). With max_gap_m, a link longer than
  /// it (xy) counts, in growing and in the adjacency of fragments, only where returns of the
  /// surface lie along it (not over a crack). Then (absorb_fragments) each region,
  /// largest first, takes in the adjacent fragments (grown regions under an eighth of its
  /// size) whose points lie (nine in ten) within max_plane_distance_m of its plane and whose
  /// neighbourhood centroids (8 in 10) lie within fragment_centroid_distance_m of it. Then
  /// (split_creases) adjacent regions whose boundary runs along the line where their planes
  /// meet are cut along it, and (release_centroid_distance_m) each region lets go of its
  /// points whose neighbourhood centroid leaves its plane. Last, returns that got no normal
  /// (sparse far faces) join the region of a neighbour when within max_plane_distance_m of
  /// its plane. labels (resized to points.size()) gets each point's region index or
  /// kLabelNone. Regions under min_points are discarded (their points stay unlabelled).
  std::vector<GrownRegion> grow(const std::vector<Eigen::Vector3f>& points,
                                const std::vector<Eigen::Vector3f>& normals,
                                const std::vector<float>& residual_m,
                                const std::vector<uint8_t>& eligible,
                                const Neighborhoods& neighbors, std::vector<int>* labels) const;

 private:
  void absorb_fragments(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                        const std::vector<Eigen::Vector3f>& centroid, const GapTest& gap,
                        std::vector<GrownRegion>* regions,
                        std::vector<int>* labels) const;
  void split_creases(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                     std::vector<GrownRegion>* regions, std::vector<int>* labels) const;
  void release_off_plane(const std::vector<Eigen::Vector3f>& points, const Neighborhoods& neighbors,
                         const std::vector<Eigen::Vector3f>& centroid, std::vector<GrownRegion>* regions,
                         std::vector<int>* labels) const;
  SegmentationOptions::Grow options_;
  int threads_;
};

}  // namespace foothold::terrain_segmentation
