// Per-scan-line rejection of bad LIDAR returns: no return, too close, flying points (mixed
// returns at depth edges, thesis eq. 2.1 / 2.2) and, given the beams in the body frame,
// self-observations inside body boxes.
#pragma once

#include <Eigen/Geometry>

#include <cstdint>
#include <vector>

namespace foothold::lidar_filter {

/// One planar scan line in the laser frame: beam i points at rad0 + i * radstep about the
/// laser's z axis and was measured at utime_end - (n - 1 - i) * beam_interval.
struct ScanLine {
  int64_t utime_end = 0;          // microseconds, end of the line
  float rad0_rad = 0.0f;
  float radstep_rad = 0.0f;
  std::vector<float> ranges_m;
  std::vector<float> intensities;  // empty or one per range
};

/// Why a return was rejected (kKept: it was not).
enum class Verdict : uint8_t {
  kKept = 0,
  kNoReturn = 1,   // outside (0, max_range_m]: the sensor saw nothing
  kMinRange = 2,   // closer than min_range_m
  kFlying = 3,     // mixed return at a depth discontinuity
  kSelf = 4,       // inside one of the body boxes
};

enum class FlyingMethod {
  kAngle,       // thesis eq. 2.2: both neighbour segments within max_angle_deg of the ray
  kRangeDelta,  // thesis eq. 2.1: range differs from a neighbour by more than max_range_delta_m
  kOff,
};

struct FlyingPointOptions {
  FlyingMethod method = FlyingMethod::kAngle;
  /// A_f of eq. 2.2, degrees: a return whose segments to both scan-line neighbours make an
  /// angle under this with its viewing ray lies on a streak along the ray.
  double max_angle_deg = 9.0;
  /// T_f of eq. 2.1, metres.
  double max_range_delta_m = 0.1;
};

/// An oriented box in the body (pelvis) frame; returns inside it hit the robot itself.
struct BodyBox {
  Eigen::Vector3d center_B = Eigen::Vector3d::Zero();  // metres
  Eigen::Vector3d size = Eigen::Vector3d::Zero();      // full extents, metres
  Eigen::Matrix3d R_BBox = Eigen::Matrix3d::Identity();
};

struct ScanFilterOptions {
  double min_range_m = 0.3;   // Hokuyo UTM-30LX returns are unreliable closer than ~0.1 m
  double max_range_m = 30.0;  // the UTM-30LX's rated range; anything beyond is "no return"
  FlyingPointOptions flying;
  std::vector<BodyBox> self_boxes;
  /// Range written into SCAN_FREE for a rejected return (out of the valid range, as the
  /// original stack did, so every consumer reads it as "no return").
  float rejected_range_m = 0.0f;
  /// Lines with more beams are refused (the UTM-30LX has 1081).
  int max_beams = 4096;
};

/// Throws InvalidInput naming the field when the line cannot be a real scan: fewer than 3
/// or more than max_beams ranges, intensities of another length, non-finite or
/// non-positive radstep, NaN, infinite or negative ranges, utime <= 0.
void validate(const ScanLine& line, const ScanFilterOptions& options);

/// Classifies every beam of a validated line by range and flying-point test (never kSelf).
/// `verdicts` is resized to the number of beams; no allocation once it has that capacity.
void classify_returns(const ScanLine& line, const ScanFilterOptions& options,
                      std::vector<Verdict>* verdicts);

/// True when p_B lies inside one of the boxes.
bool inside_any(const std::vector<BodyBox>& boxes, const Eigen::Vector3d& p_B);

/// The line with every rejected return set to options.rejected_range_m.
void apply_verdicts(const ScanLine& line, const std::vector<Verdict>& verdicts,
                    const ScanFilterOptions& options, std::vector<float>* free_ranges_m);

}  // namespace foothold::lidar_filter
