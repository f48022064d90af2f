#include "foothold/lidar_filter/scan_filter.hpp"

#include <cmath>
#include <string>

#include "foothold/common/validate.hpp"

namespace foothold::lidar_filter {

void validate(const ScanLine& line, const ScanFilterOptions& options) {
  require(line.utime_end > 0, "utime " + std::to_string(line.utime_end) + " is not positive");
  const std::size_t n = line.ranges_m.size();
  require(n >= 3, "nranges " + std::to_string(n) + ": a scan line needs at least 3 beams");
  require_count(static_cast<int64_t>(n), options.max_beams, "nranges");
  require(line.intensities.empty() || line.intensities.size() == n,
          "nintensities " + std::to_string(line.intensities.size()) + " is neither 0 nor nranges " +
              std::to_string(n));
  require_finite(line.rad0_rad, "rad0");
  require_finite(line.radstep_rad, "radstep");
  require(line.radstep_rad != 0.0f && std::abs(line.radstep_rad) < 0.1f,
          "radstep " + std::to_string(line.radstep_rad) + " rad is not a beam spacing");
  require_finite(line.ranges_m.data(), n, "ranges");
  for (std::size_t i = 0; i < n; ++i) {
    if (line.ranges_m[i] < 0.0f) {
      throw InvalidInput("ranges[" + std::to_string(i) + "] is negative (" +
                         std::to_string(line.ranges_m[i]) + " m)");
    }
  }
}

void classify_returns(const ScanLine& line, const ScanFilterOptions& options,
                      std::vector<Verdict>* verdicts) {
  const std::size_t n = line.ranges_m.size();
  const float* r = line.ranges_m.data();
  verdicts->resize(n);
  Verdict* v = verdicts->data();
  const float max_range = static_cast<float>(options.max_range_m);
  const float min_range = static_cast<float>(options.min_range_m);
  for (std::size_t i = 0; i < n; ++i) {
    if (!(r[i] > 0.0f && r[i] <= max_range)) {
      v[i] = Verdict::kNoReturn;
    } else if (r[i] < min_range) {
      v[i] = Verdict::kMinRange;
    } else {
      v[i] = Verdict::kKept;
    }
  }

  const FlyingPointOptions& flying = options.flying;
  if (flying.method == FlyingMethod::kOff) return;
  // In polar form no trigonometry per beam is needed: with neighbour j one beam step (delta)
  // away, the segment p_i -> p_j has r_j cos(delta) - r_i along the ray of i and
  // r_j sin(delta) across it, so "angle below A_f" reads
  // r_j |sin(delta)| < tan(A_f) |r_j cos(delta) - r_i|.
  const float cos_d = std::cos(line.radstep_rad);
  const float sin_d = std::abs(std::sin(line.radstep_rad));
  const float tan_a = static_cast<float>(std::tan(flying.max_angle_deg * M_PI / 180.0));
  const float max_delta = static_cast<float>(flying.max_range_delta_m);
  // A neighbour without a return gives no segment: such a beam is judged on valid
  // neighbours only, and never rejected without any.
  auto valid = [&](std::size_t j) { return v[j] != Verdict::kNoReturn; };
  auto along_ray = [&](float ri, float rj) {
    return rj * sin_d < tan_a * std::abs(rj * cos_d - ri);
  };
  for (std::size_t i = 1; i + 1 < n; ++i) {
    if (v[i] != Verdict::kKept || !valid(i - 1) || !valid(i + 1)) continue;
    bool reject = false;
    if (flying.method == FlyingMethod::kAngle) {
      reject = along_ray(r[i], r[i - 1]) && along_ray(r[i], r[i + 1]);
    } else {
      reject = std::abs(r[i] - r[i - 1]) > max_delta || std::abs(r[i] - r[i + 1]) > max_delta;
    }
    if (reject) v[i] = Verdict::kFlying;
  }
}

bool inside_any(const std::vector<BodyBox>& boxes, const Eigen::Vector3d& p_B) {
  for (const BodyBox& box : boxes) {
    const Eigen::Vector3d q = box.R_BBox.transpose() * (p_B - box.center_B);
    if ((q.cwiseAbs().array() <= 0.5 * box.size.array()).all()) return true;
  }
  return false;
}

void apply_verdicts(const ScanLine& line, const std::vector<Verdict>& verdicts,
                    const ScanFilterOptions& options, std::vector<float>* free_ranges_m) {
  free_ranges_m->assign(line.ranges_m.begin(), line.ranges_m.end());
  for (std::size_t i = 0; i < verdicts.size(); ++i) {
    // A beam that saw nothing keeps its own out-of-range value.
    if (verdicts[i] != Verdict::kKept && verdicts[i] != Verdict::kNoReturn) {
      (*free_ranges_m)[i] = options.rejected_range_m;
    }
  }
}

}  // namespace foothold::lidar_filter
