#include "foothold/lidar_filter/sweep_builder.hpp"

#include <algorithm>
#include <cmath>

#include "foothold/common/geometry.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"

namespace foothold::lidar_filter {

Eigen::Isometry3d LaserExtrinsics::X_BL(double spindle_rad) const {
  return X_BH * X_HP * Eigen::AngleAxisd(spindle_rad, Eigen::Vector3d::UnitZ()) * X_SL;
}

SweepBuilder::SweepBuilder(SweepOptions options, SweepCallbacks callbacks)
    : options_(std::move(options)), callbacks_(std::move(callbacks)) {}

void SweepBuilder::note_time(int64_t utime) {
  if (utime > newest_utime_) newest_utime_ = utime;
  // Two samples straddling the cut stay, so a line at the edge of the history still
  // interpolates.
  const int64_t cutoff = newest_utime_ - s_to_utime(options_.history_s);
  while (spindle_.size() > 2 && spindle_[1].utime < cutoff) spindle_.pop_front();
  while (poses_.size() > 2 && poses_[1].utime < cutoff) poses_.pop_front();
}

void SweepBuilder::add_spindle_angle(int64_t utime, double angle_rad) {
  require_finite(angle_rad, "spindle angle");
  if (!spindle_.empty()) {
    require(utime > spindle_.back().utime,
            "spindle utime " + std::to_string(utime) + " does not follow " +
                std::to_string(spindle_.back().utime));
  }
  const double unwrapped = spindle_.empty()
                               ? angle_rad
                               : spindle_.back().unwrapped_rad + wrap_angle(angle_rad - last_spindle_raw_rad_);
  last_spindle_raw_rad_ = angle_rad;
  spindle_.push_back({utime, unwrapped});
  note_time(utime);
  process_ready();
}

void SweepBuilder::add_body_pose(int64_t utime, const Eigen::Isometry3d& X_WB) {
  require(X_WB.matrix().allFinite(), "body pose is not finite");
  if (!poses_.empty()) {
    require(utime > poses_.back().utime,
            "pose utime " + std::to_string(utime) + " does not follow " +
                std::to_string(poses_.back().utime));
  }
  poses_.push_back({utime, Eigen::Quaterniond(X_WB.rotation()).normalized(), X_WB.translation()});
  note_time(utime);
  process_ready();
}

void SweepBuilder::add_line(ScanLine line, std::vector<int8_t> labels) {
  validate(line, options_.filter);
  require(labels.empty() || labels.size() == line.ranges_m.size(),
          "labels: " + std::to_string(labels.size()) + " for " +
              std::to_string(line.ranges_m.size()) + " beams");
  require(line.utime_end > last_line_utime_,
          "utime " + std::to_string(line.utime_end) + " goes back from " +
              std::to_string(last_line_utime_));
  last_line_utime_ = line.utime_end;
  note_time(line.utime_end);
  pending_.push_back({std::move(line), std::move(labels)});
  process_ready();
}

void SweepBuilder::finish() {
  while (!pending_.empty()) {
    if (callbacks_.on_drop) {
      callbacks_.on_drop(pending_.front().line, "input ended before its spindle angle and body pose arrived");
    }
    pending_.pop_front();
  }
  emit_sweep();
}

void SweepBuilder::process_ready() {
  const double dt_us = options_.beam_interval_s * 1e6;
  const int64_t max_wait_us = s_to_utime(options_.max_wait_s);
  while (!pending_.empty()) {
    const Pending& front = pending_.front();
    const int64_t t_last = front.line.utime_end;
    const int64_t t_first =
        t_last - static_cast<int64_t>(std::llround(dt_us * static_cast<double>(front.line.ranges_m.size() - 1)));
    std::string reason;
    if (!spindle_.empty() && spindle_.front().utime > t_first) {
      reason = "line starts at " + std::to_string(t_first) + ", before the oldest spindle angle (" +
               std::to_string(spindle_.front().utime) + ")";
    } else if (!poses_.empty() && poses_.front().utime > t_first) {
      reason = "line starts at " + std::to_string(t_first) + ", before the oldest body pose (" +
               std::to_string(poses_.front().utime) + ")";
    } else if (!spindle_.empty() && !poses_.empty() && spindle_.back().utime >= t_last &&
               poses_.back().utime >= t_last) {
      place(front);
      pending_.pop_front();
      continue;
    } else if (newest_utime_ - t_last > max_wait_us) {
      const bool spindle_missing = spindle_.empty() || spindle_.back().utime < t_last;
      reason = std::string("missing transforms: no ") + (spindle_missing ? "spindle angle" : "body pose") +
               " at or after the line's end within " + std::to_string(options_.max_wait_s) + " s";
    } else {
      return;  // wait for more transforms
    }
    if (callbacks_.on_drop) callbacks_.on_drop(front.line, reason);
    pending_.pop_front();
  }
}

void SweepBuilder::place(const Pending& pending) {
  const ScanLine& line = pending.line;
  const std::size_t n = line.ranges_m.size();
  const ScanFilterOptions& filter = options_.filter;
  classify_returns(line, filter, &verdicts_);

  if (cos_beam_.size() != n || cached_rad0_ != line.rad0_rad || cached_radstep_ != line.radstep_rad) {
    cos_beam_.resize(n);
    sin_beam_.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const double theta = line.rad0_rad + static_cast<double>(i) * line.radstep_rad;
      cos_beam_[i] = static_cast<float>(std::cos(theta));
      sin_beam_[i] = static_cast<float>(std::sin(theta));
    }
    cached_rad0_ = line.rad0_rad;
    cached_radstep_ = line.radstep_rad;
  }

  const double dt_us = options_.beam_interval_s * 1e6;
  const double t_end = static_cast<double>(line.utime_end);
  const Eigen::Isometry3d X_BP = options_.extrinsics.X_BH * options_.extrinsics.X_HP;
  const Eigen::Isometry3d& X_SL = options_.extrinsics.X_SL;

  // History cursors: found once by bisection, then advanced as beam times grow.
  const double t_first = t_end - dt_us * static_cast<double>(n - 1);
  auto first_at_or_before = [t_first](const auto& history) {
    auto it = std::partition_point(history.begin(), history.end(), [t_first](const auto& sample) {
      return static_cast<double>(sample.utime) <= t_first;
    });
    return it == history.begin() ? std::size_t{0} : static_cast<std::size_t>(it - history.begin() - 1);
  };
  const std::size_t s_first = first_at_or_before(spindle_);
  std::size_t s = s_first;
  std::size_t p = first_at_or_before(poses_);
  auto spindle_at = [&](double t) {
    while (s + 2 < spindle_.size() && static_cast<double>(spindle_[s + 1].utime) < t) ++s;
    const SpindleSample& a = spindle_[s];
    const SpindleSample& b = spindle_[s + 1 < spindle_.size() ? s + 1 : s];
    const double span = static_cast<double>(b.utime - a.utime);
    const double f = span > 0 ? std::clamp((t - static_cast<double>(a.utime)) / span, 0.0, 1.0) : 0.0;
    return a.unwrapped_rad + f * (b.unwrapped_rad - a.unwrapped_rad);
  };
  // Pose samples come at >= 100 Hz, where the rotation between two is well under a degree:
  // a normalised linear blend of the quaternions is then as good as slerp, and cheaper.
  auto pose_at = [&](double t, Eigen::Matrix3d* R_WB, Eigen::Vector3d* p_WB) {
    while (p + 2 < poses_.size() && static_cast<double>(poses_[p + 1].utime) < t) ++p;
    const PoseSample& a = poses_[p];
    const PoseSample& b = poses_[p + 1 < poses_.size() ? p + 1 : p];
    const double span = static_cast<double>(b.utime - a.utime);
    const double f = span > 0 ? std::clamp((t - static_cast<double>(a.utime)) / span, 0.0, 1.0) : 0.0;
    const double sign = a.q_WB.dot(b.q_WB) < 0 ? -1.0 : 1.0;
    Eigen::Quaterniond q(a.q_WB.coeffs() * (1.0 - f) + b.q_WB.coeffs() * (sign * f));
    *R_WB = q.normalized().toRotationMatrix();
    *p_WB = a.p_WB + f * (b.p_WB - a.p_WB);
  };

  // The half revolution the line ends in decides its sweep.
  const int64_t half_turn = static_cast<int64_t>(std::floor(spindle_at(t_end) / M_PI));
  s = s_first;
  if (half_turn_ && *half_turn_ != half_turn) emit_sweep();
  if (sweep_.points.empty()) {
    sweep_.channel_names.clear();
    sweep_.channels.clear();
    if (options_.keep_rejected) sweep_.add_channel("rejected");
    sweep_has_labels_ = !pending.labels.empty();
    if (sweep_has_labels_) sweep_.add_channel("label");
    for (std::vector<float>& channel : sweep_.channels) channel.reserve(expected_sweep_points_);
  }
  half_turn_ = half_turn;

  const bool check_self = !filter.self_boxes.empty();
  std::vector<float>* rejected_channel = options_.keep_rejected ? &sweep_.channels[0] : nullptr;
  std::vector<float>* label_channel = sweep_has_labels_ ? &sweep_.channels.back() : nullptr;
  Eigen::Matrix3d R_WB;
  Eigen::Vector3d p_WB;
  std::size_t kept = 0;
  for (std::size_t i = 0; i < n; ++i) {
    Verdict& verdict = verdicts_[i];
    if (verdict == Verdict::kNoReturn) continue;
    if (verdict != Verdict::kKept && !options_.keep_rejected) continue;
    const double t = t_end - dt_us * static_cast<double>(n - 1 - i);
    const double a = spindle_at(t);
    const double r = line.ranges_m[i];
    const Eigen::Vector3d p_S = X_SL * Eigen::Vector3d(r * cos_beam_[i], r * sin_beam_[i], 0.0);
    const double ca = std::cos(a), sa = std::sin(a);
    const Eigen::Vector3d p_P(ca * p_S.x() - sa * p_S.y(), sa * p_S.x() + ca * p_S.y(), p_S.z());
    const Eigen::Vector3d p_B = X_BP * p_P;
    if (verdict == Verdict::kKept && check_self && inside_any(filter.self_boxes, p_B)) {
      verdict = Verdict::kSelf;
      if (!options_.keep_rejected) continue;
    }
    pose_at(t, &R_WB, &p_WB);
    sweep_.points.push_back((R_WB * p_B + p_WB).cast<float>());
    if (rejected_channel) rejected_channel->push_back(verdict == Verdict::kKept ? 0.0f : 1.0f);
    if (label_channel) {
      label_channel->push_back(pending.labels.empty() ? -1.0f : static_cast<float>(pending.labels[i]));
    }
    if (verdict == Verdict::kKept) ++kept;
  }
  sweep_.utime = line.utime_end;

  apply_verdicts(line, verdicts_, filter, &free_ranges_m_);
  if (callbacks_.on_line) callbacks_.on_line(line, LineResult{verdicts_, free_ranges_m_, kept});
}

void SweepBuilder::emit_sweep() {
  // The next sweep will be about as large: reserving it keeps reallocation (and its
  // latency spikes) out of the per-line path.
  expected_sweep_points_ = std::max(expected_sweep_points_, sweep_.points.size());
  if (!sweep_.points.empty() && callbacks_.on_sweep) {
    sweep_.frame_id = "local";
    callbacks_.on_sweep(std::move(sweep_));
  }
  sweep_ = PointCloud();
  sweep_.points.reserve(expected_sweep_points_);
  half_turn_.reset();
}

}  // namespace foothold::lidar_filter
