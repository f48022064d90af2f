// Turning filtered scan lines into world-frame sweeps. The MultiSense SL's laser spins on a
// spindle in the head, so each beam is placed with the spindle angle and the body pose
// interpolated to the beam's own time: a 1081-beam line lasts ~19 ms, during which the
// spindle turns ~1-2 degrees and a walking pelvis moves a few millimetres.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <deque>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "foothold/common/pointcloud.hpp"
#include "foothold/lidar_filter/scan_filter.hpp"

namespace foothold::lidar_filter {

/// The fixed part of the chain body (pelvis) -> head -> pre-spindle, the spindle rotation
/// about the pre-spindle z axis, post-spindle -> laser.
struct LaserExtrinsics {
  Eigen::Isometry3d X_BH = Eigen::Isometry3d::Identity();  // head in body
  Eigen::Isometry3d X_HP = Eigen::Isometry3d::Identity();  // pre-spindle in head
  Eigen::Isometry3d X_SL = Eigen::Isometry3d::Identity();  // laser in post-spindle
  /// Laser in body at spindle angle a: X_BH * X_HP * Rz(a) * X_SL.
  Eigen::Isometry3d X_BL(double spindle_rad) const;
};

struct SweepOptions {
  ScanFilterOptions filter;
  LaserExtrinsics extrinsics;
  /// Time between consecutive beams: the UTM-30LX measures 1440 steps per 25 ms turn.
  double beam_interval_s = 0.025 / 1440.0;
  /// Spindle and pose history kept, seconds.
  double history_s = 2.0;
  /// A line still lacking transforms when the newest data seen (any stream) is this much
  /// later than its end is dropped as "missing transforms".
  double max_wait_s = 0.25;
  /// Keep rejected returns in the sweeps, with channel "rejected" = 1 (one-shot analysis).
  bool keep_rejected = false;
};

/// A processed line, valid during the callback.
struct LineResult {
  const std::vector<Verdict>& verdicts;     // per beam
  const std::vector<float>& free_ranges_m;  // SCAN_FREE: rejected returns out of range
  std::size_t kept;
};

struct SweepCallbacks {
  std::function<void(const ScanLine&, const LineResult&)> on_line;
  /// A completed half spindle revolution (world frame, frame_id "local", utime = its last
  /// line's end); channel "rejected" (0/1) when keep_rejected, "label" when labels were given.
  std::function<void(PointCloud&& sweep)> on_sweep;
  /// A line that cannot be placed; `reason` is one readable sentence.
  std::function<void(const ScanLine&, const std::string& reason)> on_drop;
};

/// Accumulates lines into half-revolution sweeps. Spindle angles, body poses and lines may
/// arrive in any interleaving (each stream with increasing utime); a line is processed, in
/// arrival order, as soon as both histories cover its first and last beam.
class SweepBuilder {
 public:
  SweepBuilder(SweepOptions options, SweepCallbacks callbacks);

  /// Spindle angle (radians, about the pre-spindle z axis) at utime. Throws InvalidInput if
  /// utime does not increase or the angle is not finite.
  void add_spindle_angle(int64_t utime, double angle_rad);
  /// X_WB at utime. Throws InvalidInput if utime does not increase or the pose is not finite.
  void add_body_pose(int64_t utime, const Eigen::Isometry3d& X_WB);
  /// Validates (throws InvalidInput, see validate()) and queues a line; `labels` (empty or
  /// one per beam) become channel "label" of the sweep. Throws InvalidInput when the line's
  /// utime does not increase.
  void add_line(ScanLine line, std::vector<int8_t> labels = {});

  /// End of input: drops lines still waiting and hands out the partial sweep, if any.
  void finish();

  std::size_t waiting_lines() const { return pending_.size(); }
  const SweepOptions& options() const { return options_; }

 private:
  struct SpindleSample { int64_t utime; double unwrapped_rad; };
  struct PoseSample { int64_t utime; Eigen::Quaterniond q_WB; Eigen::Vector3d p_WB; };
  struct Pending { ScanLine line; std::vector<int8_t> labels; };

  void process_ready();
  void place(const Pending& pending);
  void emit_sweep();
  void note_time(int64_t utime);

  SweepOptions options_;
  SweepCallbacks callbacks_;
  std::deque<SpindleSample> spindle_;
  std::deque<PoseSample> poses_;
  std::deque<Pending> pending_;
  int64_t newest_utime_ = 0;      // newest utime of any stream
  int64_t last_line_utime_ = 0;
  double last_spindle_raw_rad_ = 0.0;

  PointCloud sweep_;
  std::optional<int64_t> half_turn_;  // floor(spindle angle / pi) of the sweep's lines
  bool sweep_has_labels_ = false;
  std::size_t expected_sweep_points_ = 0;  // size of the largest sweep so far

  // Per-line scratch, kept to avoid allocation.
  std::vector<Verdict> verdicts_;
  std::vector<float> free_ranges_m_;
  std::vector<float> cos_beam_, sin_beam_;  // beam directions for the cached geometry
  float cached_rad0_ = 0.0f, cached_radstep_ = 0.0f;
};

}  // namespace foothold::lidar_filter
