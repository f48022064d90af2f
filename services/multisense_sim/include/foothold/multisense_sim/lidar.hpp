// The spinning Hokuyo: one scan line at a time, each beam raycast at its own time and
// spindle angle, with mixed returns at depth edges, self-observations, dropouts and noise.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <random>
#include <vector>

#include "foothold/common/terrain_course.hpp"
#include "foothold/multisense_sim/sensor_model.hpp"

namespace foothold::multisense_sim {

/// Truth label per beam, the values of foothold::scan_labels_t.
enum BeamLabel : int8_t { kSurface = 0, kFlying = 1, kSelf = 2, kNone = 3 };

struct ScanLine {
  int64_t utime_start = 0;        // first beam, microseconds
  int64_t utime = 0;              // last beam = end of the line (the SCAN utime)
  double spindle_start_rad = 0;   // spindle angle at the first beam
  double spindle_end_rad = 0;     // at the last beam
  double rad0 = 0, radstep = 0;   // beam angles in the laser frame
  std::vector<float> ranges;      // metres; 0 = no return
  std::vector<float> intensities;
  std::vector<int8_t> labels;     // BeamLabel
  std::vector<Eigen::Vector3f> points_W;  // where each return lies (noise included); NaN if none
  std::vector<int> hit_box;       // course box of the return, -1 ground, -2 self or none
  std::vector<int8_t> hit_face;   // RayHit::face of the return
};

class LidarSimulator {
 public:
  LidarSimulator(const terrain::World& world, const RobotModel& robot, const LidarOptions& options,
                 uint64_t seed);

  /// Simulates the line whose last beam fires at utime_end with spindle angle
  /// spindle_end_rad, the spindle turning at spindle_rate_rad_s, the pelvis moving linearly
  /// from X_WP_start (first beam) to X_WP_end (last beam). Beam i fires at
  /// utime_end - (beams - 1 - i) * beam_period. Reuses `line`'s storage.
  void simulate_line(int64_t utime_end, double spindle_end_rad, double spindle_rate_rad_s,
                     const Eigen::Isometry3d& X_WP_start, const Eigen::Isometry3d& X_WP_end,
                     ScanLine* line);

  /// Laser pose in the world for a pelvis pose and spindle angle.
  Eigen::Isometry3d laser_pose(const Eigen::Isometry3d& X_WP, double spindle_rad) const;
  const LidarOptions& options() const { return options_; }

 private:
  struct Return {
    double range = 0;
    Eigen::Vector3d normal_W;
    int box = -2;   // -2 self, -1 ground
    int face = -1;
  };
  // Nearest of the course and (optionally) the legs.
  bool cast(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& dir_W,
            const Eigen::Isometry3d& X_PW, Return* out) const;

  const terrain::World& world_;
  RobotModel robot_;
  LidarOptions options_;
  std::mt19937_64 rng_;
  std::vector<Eigen::Isometry3d> self_X_BP_;  // pelvis -> self box, precomputed
};

/// One half revolution of the spindle from sweep_start_deg at the stance's pelvis pose
/// (the robot standing still), first line ending at utime0 + line period.
std::vector<ScanLine> simulate_sweep(const terrain::World& world, const SimOptions& options,
                                     const Eigen::Isometry3d& X_WP, int64_t utime0, uint64_t seed);

}  // namespace foothold::multisense_sim
