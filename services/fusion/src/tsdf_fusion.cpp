#include "foothold/fusion/tsdf_fusion.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <foothold/common/time.hpp>

namespace foothold::fusion {
namespace {

Eigen::Vector3i blocks_for(const FusionOptions& options) {
  const double block_m = options.voxel_size_m * TsdfVolume::kBlockSide;
  Eigen::Vector3i blocks;
  for (int a = 0; a < 3; ++a) {
    const double size = options.volume_size_m[a];
    if (!(std::isfinite(size) && size > 0.0))
      throw std::invalid_argument("fusion: volume_size_m must be positive");
    blocks[a] = static_cast<int>(std::ceil(size / block_m - 1e-9));
  }
  return blocks;
}

const FusionOptions& checked(const FusionOptions& o) {
  const auto positive = [](double x) { return std::isfinite(x) && x > 0.0; };
  if (!positive(o.voxel_size_m)) throw std::invalid_argument("fusion: voxel_size_m must be positive");
  if (!positive(o.truncation_min_m) || o.truncation_min_m < o.voxel_size_m ||
      !(o.truncation_max_m >= o.truncation_min_m) || !std::isfinite(o.truncation_max_m))
    throw std::invalid_argument("fusion: need one voxel <= truncation_min_m <= truncation_max_m");
  if (!(o.truncation_sigmas >= 0.0 && o.disparity_sigma_px >= 0.0) || !std::isfinite(o.truncation_sigmas) ||
      !std::isfinite(o.disparity_sigma_px))
    throw std::invalid_argument("fusion: truncation_sigmas and disparity_sigma_px must be finite and >= 0");
  if (!(o.max_weight >= 1.0f && o.max_weight <= 65535.0f) || !(o.min_weight >= 0.0f))
    throw std::invalid_argument("fusion: max_weight must be in [1, 65535] and min_weight >= 0");
  if (!positive(o.min_depth_m) || !(o.max_depth_m > o.min_depth_m))
    throw std::invalid_argument("fusion: need 0 < min_depth_m < max_depth_m");
  if (o.block_sample_stride_px < 1 || o.raycast_stride_px < 1)
    throw std::invalid_argument("fusion: strides must be >= 1 pixel");
  if (o.align_stride_px < 1 || o.align_iterations < 0 || o.align_min_points < 1 || o.align_reset_after < 1 ||
      !(o.align_max_shift_m >= 0.0) ||
      !(o.align_max_free_space_fraction >= 0.0) || !(o.align_outlier_bands > 0.0))
    throw std::invalid_argument("fusion: alignment strides, counts and limits must be positive");
  if (!std::isfinite(o.lookahead_m) || !std::isfinite(o.center_below_camera_m) ||
      !positive(o.recenter_distance_m) || !positive(o.recenter_vertical_m))
    throw std::invalid_argument("fusion: volume placement values must be finite");
  return o;
}

inline int floor_to_int(float x) {
  const int i = static_cast<int>(x);
  return i - (static_cast<float>(i) > x);
}

// truncation(d) = clamp(c d^2, lo, hi), the band for one measurement at depth d.
struct TruncationModel {
  float c, lo, hi;
  TruncationModel(const FusionOptions& o, const PinholeCamera& camera)
      : c(static_cast<float>(o.truncation_sigmas * o.disparity_sigma_px / (camera.fx * camera.baseline_m))),
        lo(static_cast<float>(o.truncation_min_m)),
        hi(static_cast<float>(o.truncation_max_m)) {}
  float at(float d) const { return std::min(hi, std::max(lo, c * d * d)); }
};

}  // namespace

double truncation_at_m(const FusionOptions& options, const PinholeCamera& camera, double depth_m) {
  return TruncationModel(options, camera).at(static_cast<float>(depth_m));
}

TsdfFusion::TsdfFusion(const PinholeCamera& camera, const FusionOptions& options)
    : camera_(camera),
      options_(checked(options)),
      volume_(options.voxel_size_m, blocks_for(options)),
      pool_(options.threads) {
  if (!camera.valid()) throw std::invalid_argument("fusion: invalid camera model");
  const int n = volume_.block_count();
  mark_stamp_ = std::make_unique<std::atomic<uint32_t>[]>(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) mark_stamp_[i].store(0, std::memory_order_relaxed);
  marked_per_thread_.resize(static_cast<std::size_t>(pool_.threads()));
  for (auto& list : marked_per_thread_) list.reserve(static_cast<std::size_t>(n));
  marked_slots_.reserve(static_cast<std::size_t>(n));
  tiles_x_ = (camera.width + kTilePx - 1) / kTilePx;
  tiles_y_ = (camera.height + kTilePx - 1) / kTilePx;
  tile_near_.resize(static_cast<std::size_t>(tiles_x_ * tiles_y_));
  tile_far_.resize(tile_near_.size());
  align_sums_.resize(static_cast<std::size_t>(pool_.threads()));
}

void TsdfFusion::reset() { placed_ = false; }

Eigen::Vector3i TsdfFusion::wanted_origin_block(const Eigen::Isometry3d& X_WC) const {
  // The optical axis projected on the ground gives the walking direction the head looks at;
  // looking straight down there is none and the volume centres under the camera.
  Eigen::Vector3d forward = X_WC.linear().col(2);
  forward.z() = 0.0;
  const double norm = forward.norm();
  forward = norm > 1e-3 ? Eigen::Vector3d(forward / norm) : Eigen::Vector3d::Zero();
  const Eigen::Vector3d centre_W = X_WC.translation() + options_.lookahead_m * forward -
                                   Eigen::Vector3d(0.0, 0.0, options_.center_below_camera_m);
  const double block_m = volume_.block_size_m();
  Eigen::Vector3i origin;
  for (int a = 0; a < 3; ++a)
    origin[a] = static_cast<int>(std::floor(centre_W[a] / block_m - 0.5 * volume_.blocks()[a] + 0.5));
  return origin;
}

bool TsdfFusion::follow_camera(const Eigen::Isometry3d& X_WC, int* blocks_cleared) {
  *blocks_cleared = 0;
  const Eigen::Vector3i wanted = wanted_origin_block(X_WC);
  if (!placed_) {
    volume_.reset(wanted);
    placed_ = true;
    return true;
  }
  const Eigen::Vector3i offset_blocks = wanted - volume_.origin_block();
  const double horizontal_m = offset_blocks.head<2>().cwiseAbs().maxCoeff() * volume_.block_size_m();
  const double vertical_m = std::abs(offset_blocks.z()) * volume_.block_size_m();
  if (horizontal_m <= options_.recenter_distance_m && vertical_m <= options_.recenter_vertical_m) return false;
  *blocks_cleared = volume_.shift_to(wanted);
  return true;
}

IntegrateStats TsdfFusion::integrate(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC) {
  CV_Assert(depth_m.type() == CV_32FC1 && depth_m.cols == camera_.width && depth_m.rows == camera_.height);
  const Stopwatch stopwatch;
  IntegrateStats stats;
  stats.volume_moved = follow_camera(X_WC, &stats.blocks_cleared);

  mark_blocks(depth_m, X_WC);
  marked_slots_.clear();
  for (const auto& list : marked_per_thread_) marked_slots_.insert(marked_slots_.end(), list.begin(), list.end());
  stats.blocks_integrated = static_cast<int>(marked_slots_.size());

  const Eigen::Isometry3d X_CW = X_WC.inverse();
  constexpr int kBlocksPerTask = 8;
  const int tasks = (stats.blocks_integrated + kBlocksPerTask - 1) / kBlocksPerTask;
  pool_.parallel_for(tasks, [&](int task, int) {
    const int end = std::min(stats.blocks_integrated, (task + 1) * kBlocksPerTask);
    for (int i = task * kBlocksPerTask; i < end; ++i) integrate_block(marked_slots_[static_cast<std::size_t>(i)], depth_m, X_CW);
  });
  stats.ms = stopwatch.elapsed_ms();
  return stats;
}

void TsdfFusion::mark_blocks(const cv::Mat& depth_m, const Eigen::Isometry3d& X_WC) {
  if (++frame_stamp_ == 0) {  // wrapped: old stamps could collide, start over
    for (int i = 0; i < volume_.block_count(); ++i) mark_stamp_[i].store(0, std::memory_order_relaxed);
    frame_stamp_ = 1;
  }
  const uint32_t stamp = frame_stamp_;
  for (auto& list : marked_per_thread_) list.clear();

  const Eigen::Matrix3f R_WC = X_WC.linear().cast<float>();
  const Eigen::Vector3f p_WC = X_WC.translation().cast<float>();
  const float inv_block = static_cast<float>(1.0 / volume_.block_size_m());
  const TruncationModel truncation(options_, camera_);
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float half_block = static_cast<float>(0.5 * volume_.block_size_m());
  const int stride = options_.block_sample_stride_px;
  const int sampled_rows = (camera_.height + stride - 1) / stride;
  constexpr int kRowsPerTask = 4;

  pool_.parallel_for((sampled_rows + kRowsPerTask - 1) / kRowsPerTask, [&](int task, int thread) {
    std::vector<int>& marked = marked_per_thread_[static_cast<std::size_t>(thread)];
    const int row_end = std::min(sampled_rows, (task + 1) * kRowsPerTask);
    for (int row = task * kRowsPerTask; row < row_end; ++row) {
      const int v = std::min(camera_.height - 1, row * stride + stride / 2);
      const float* depth_row = depth_m.ptr<float>(v);
      for (int u = stride / 2; u < camera_.width; u += stride) {
        const float d = depth_row[u];
        if (d <= 0.0f) continue;
        const Eigen::Vector3f ray_C(static_cast<float>((u - camera_.cx) / camera_.fx),
                                    static_cast<float>((v - camera_.cy) / camera_.fy), 1.0f);
        const Eigen::Vector3f ray_W = R_WC * ray_C;
        const float band = truncation.at(d);
        const float z0 = std::max(min_depth, d - band);
        const float z1 = d + band;
        // Samples at most half a block apart along the band cannot step over a block.
        const int steps = 1 + static_cast<int>((z1 - z0) * ray_W.norm() / half_block);
        int last_slot = -1;
        for (int i = 0; i <= steps; ++i) {
          const Eigen::Vector3f p = p_WC + (z0 + (z1 - z0) * static_cast<float>(i) / steps) * ray_W;
          const Eigen::Vector3i b(floor_to_int(p.x() * inv_block), floor_to_int(p.y() * inv_block),
                                  floor_to_int(p.z() * inv_block));
          const int slot = volume_.slot_of_block(b);
          if (slot < 0 || slot == last_slot) continue;
          last_slot = slot;
          if (mark_stamp_[slot].exchange(stamp, std::memory_order_relaxed) != stamp) marked.push_back(slot);
        }
      }
    }
  });
}

void TsdfFusion::integrate_block(int slot, const cv::Mat& depth_m, const Eigen::Isometry3d& X_CW) {
  constexpr int kSide = TsdfVolume::kBlockSide;
  const float s = static_cast<float>(volume_.voxel_size_m());
  const Eigen::Vector3i g0 = volume_.block_of_slot(slot) * kSide;
  const Eigen::Vector3f p0_W = (g0.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * s;
  const Eigen::Matrix3f R_CW = X_CW.linear().cast<float>();
  const Eigen::Vector3f p0_C = R_CW * p0_W + X_CW.translation().cast<float>();
  const Eigen::Vector3f step_x = R_CW.col(0) * s, step_y = R_CW.col(1) * s, step_z = R_CW.col(2) * s;

  const float fx = static_cast<float>(camera_.fx), fy = static_cast<float>(camera_.fy);
  // +0.5: truncating u + 0.5 rounds to the nearest pixel for every u >= -0.5.
  const float cx = static_cast<float>(camera_.cx) + 0.5f, cy = static_cast<float>(camera_.cy) + 0.5f;
  const float width = static_cast<float>(camera_.width), height = static_cast<float>(camera_.height);
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const TruncationModel truncation(options_, camera_);
  const float inv_trunc_max = 1.0f / truncation.hi;
  const uint16_t max_weight = static_cast<uint16_t>(options_.max_weight);
  const float* depth = depth_m.ptr<float>(0);
  const int row_step = static_cast<int>(depth_m.step1());

  Voxel* voxels = volume_.block_voxels(slot);
  bool updated = false;
  for (int k = 0; k < kSide; ++k) {
    for (int j = 0; j < kSide; ++j) {
      const Eigen::Vector3f row_C = p0_C + static_cast<float>(j) * step_y + static_cast<float>(k) * step_z;
      // Projection of the row's 8 voxels first, with no data-dependent branch so that it
      // vectorises; the depth lookups and updates follow.
      int pixel[kSide];
      float z[kSide];
      for (int i = 0; i < kSide; ++i) {
        const float xc = row_C.x() + static_cast<float>(i) * step_x.x();
        const float yc = row_C.y() + static_cast<float>(i) * step_x.y();
        const float zc = row_C.z() + static_cast<float>(i) * step_x.z();
        const float inv_z = 1.0f / std::max(zc, min_depth);
        const float u = fx * xc * inv_z + cx, v = fy * yc * inv_z + cy;
        const bool in_view = zc >= min_depth && u >= 0.0f && u < width && v >= 0.0f && v < height;
        pixel[i] = in_view ? static_cast<int>(v) * row_step + static_cast<int>(u) : -1;
        z[i] = zc;
      }
      Voxel* row = voxels + kSide * (j + kSide * k);
      for (int i = 0; i < kSide; ++i) {
        if (pixel[i] < 0) continue;
        const float d = depth[pixel[i]];
        if (d <= 0.0f) continue;
        const float band = truncation.at(d);
        const float sdf = d - z[i];
        if (sdf < -band) continue;  // hidden behind the measured surface: no information
        const float tsdf = std::min(band, sdf) * inv_trunc_max;
        Voxel& voxel = row[i];
        const float weight = static_cast<float>(voxel.weight);
        voxel.set_tsdf((voxel.tsdf() * weight + tsdf) / (weight + 1.0f));
        if (voxel.weight < max_weight) ++voxel.weight;
        updated = true;
      }
    }
  }
  if (updated) volume_.mark_block_observed(slot);
}

void TsdfFusion::compute_ray_ranges(const Eigen::Isometry3d& X_WC) {
  std::fill(tile_near_.begin(), tile_near_.end(), std::numeric_limits<float>::infinity());
  std::fill(tile_far_.begin(), tile_far_.end(), 0.0f);
  const Eigen::Isometry3d X_CW = X_WC.inverse();
  const Eigen::Matrix3f R_CW = X_CW.linear().cast<float>();
  const Eigen::Vector3f t_CW = X_CW.translation().cast<float>();
  const float block_m = static_cast<float>(volume_.block_size_m());
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float max_depth = static_cast<float>(options_.max_depth_m);
  const float fx = static_cast<float>(camera_.fx), fy = static_cast<float>(camera_.fy);
  const float cx = static_cast<float>(camera_.cx), cy = static_cast<float>(camera_.cy);

  // Every observed block is projected (its 8 corners bound its image) and widens the depth
  // range of the 16 x 16 pixel tiles it covers; rays then start at their tile's nearest block
  // instead of marching through empty space (InfiniTAM's range image).
  for (int slot = 0; slot < volume_.block_count(); ++slot) {
    if (!volume_.block_observed(slot)) continue;
    const Eigen::Vector3f corner0_C = R_CW * (volume_.block_of_slot(slot).cast<float>() * block_m) + t_CW;
    float z_min = std::numeric_limits<float>::infinity(), z_max = -z_min;
    float u_min = z_min, u_max = -z_min, v_min = z_min, v_max = -z_min;
    for (int c = 0; c < 8; ++c) {
      const Eigen::Vector3f p = corner0_C + R_CW * Eigen::Vector3f((c & 1) ? block_m : 0.0f,
                                                                   (c & 2) ? block_m : 0.0f,
                                                                   (c & 4) ? block_m : 0.0f);
      z_min = std::min(z_min, p.z());
      z_max = std::max(z_max, p.z());
      if (p.z() > 0.0f) {
        const float u = fx * p.x() / p.z() + cx, v = fy * p.y() / p.z() + cy;
        u_min = std::min(u_min, u), u_max = std::max(u_max, u);
        v_min = std::min(v_min, v), v_max = std::max(v_max, v);
      }
    }
    if (z_max < min_depth || z_min > max_depth) continue;
    int tx0 = 0, tx1 = tiles_x_ - 1, ty0 = 0, ty1 = tiles_y_ - 1;
    if (z_min > min_depth) {  // wholly in front of the camera: its corners bound its image
      tx0 = std::max(0, static_cast<int>(std::floor((u_min + 0.5f) / kTilePx)));
      tx1 = std::min(tiles_x_ - 1, static_cast<int>(std::floor((u_max + 0.5f) / kTilePx)));
      ty0 = std::max(0, static_cast<int>(std::floor((v_min + 0.5f) / kTilePx)));
      ty1 = std::min(tiles_y_ - 1, static_cast<int>(std::floor((v_max + 0.5f) / kTilePx)));
    }
    for (int ty = ty0; ty <= ty1; ++ty) {
      for (int tx = tx0; tx <= tx1; ++tx) {
        const std::size_t t = static_cast<std::size_t>(ty * tiles_x_ + tx);
        tile_near_[t] = std::min(tile_near_[t], z_min);
        tile_far_[t] = std::max(tile_far_[t], z_max);
      }
    }
  }
}

bool TsdfFusion::trilinear_cell(const Eigen::Vector3f& q, const int32_t** tx, const int32_t** ty,
                                const int32_t** tz, float frac[3]) const {
  int i0[3];
  for (int a = 0; a < 3; ++a) {
    const float x = q[a] - 0.5f;  // voxel centres sit at integer + 0.5
    i0[a] = floor_to_int(x);
    frac[a] = x - static_cast<float>(i0[a]);
    if (static_cast<unsigned>(i0[a]) >= static_cast<unsigned>(volume_.axis_voxels(a) - 1)) return false;
  }
  *tx = volume_.axis_table(0) + i0[0];
  *ty = volume_.axis_table(1) + i0[1];
  *tz = volume_.axis_table(2) + i0[2];
  return true;
}

bool TsdfFusion::sample_trilinear(const Eigen::Vector3f& q, float* tsdf) const {
  const int32_t *tx, *ty, *tz;
  float frac[3];
  if (!trilinear_cell(q, &tx, &ty, &tz, frac)) return false;
  const Voxel* data = volume_.data();
  const float wx[2] = {1.0f - frac[0], frac[0]}, wy[2] = {1.0f - frac[1], frac[1]}, wz[2] = {1.0f - frac[2], frac[2]};
  // Unobserved corners (the edge of what the camera saw) are left out and the others
  // renormalised, as long as they carry most of the interpolation weight.
  float sum = 0.0f, total = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const Voxel& v = data[tx[c & 1] + ty[(c >> 1) & 1] + tz[c >> 2]];
    const float w = v.weight != 0 ? wx[c & 1] * wy[(c >> 1) & 1] * wz[c >> 2] : 0.0f;
    sum += w * static_cast<float>(v.tsdf_q);
    total += w;
  }
  if (total < 0.5f) return false;
  *tsdf = sum / (total * Voxel::kTsdfScale);
  return true;
}

float TsdfFusion::refine_crossing(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float ta, float fa, float tb,
                                  float fb, float voxel_step) const {
  // The nearest-voxel samples bracket the crossing to within a step; the trilinear field can
  // place it a little outside that bracket, so widen by up to two voxels each way before
  // regula falsi on the trilinear field.
  float trilinear_a = 0.0f, trilinear_b = 0.0f;
  bool ok_a = sample_trilinear(q0 + ta * dq, &trilinear_a);
  for (int i = 0; i < 2 && ok_a && trilinear_a < 0.0f; ++i) {
    ta -= voxel_step;
    ok_a = sample_trilinear(q0 + ta * dq, &trilinear_a);
  }
  bool ok_b = ok_a && sample_trilinear(q0 + tb * dq, &trilinear_b);
  for (int i = 0; i < 2 && ok_b && trilinear_b >= 0.0f; ++i) {
    tb += voxel_step;
    ok_b = sample_trilinear(q0 + tb * dq, &trilinear_b);
  }
  if (ok_a && ok_b && trilinear_a >= 0.0f && trilinear_b < 0.0f) return regula_falsi(q0, dq, ta, trilinear_a, tb, trilinear_b);
  return ta + (tb - ta) * fa / (fa - fb);
}

float TsdfFusion::regula_falsi(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float ta, float fa, float tb,
                               float fb) const {
  // f * truncation_max is a projective depth difference: stop once it is under 1 mm.
  // Grazing views, where f changes slowly along the ray, need the extra iterations.
  const float tolerance = 1e-3f / static_cast<float>(options_.truncation_max_m);
  for (int iteration = 0; iteration < 3; ++iteration) {
    const float tm = ta + (tb - ta) * fa / (fa - fb);
    float fm;
    if (!sample_trilinear(q0 + tm * dq, &fm)) break;
    if (std::abs(fm) < tolerance) return tm;
    if (fm >= 0.0f) {
      ta = tm, fa = fm;
    } else {
      tb = tm, fb = fm;
    }
  }
  return ta + (tb - ta) * fa / (fa - fb);
}

float TsdfFusion::crossing_near_measurement(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float t_measured,
                                            float band, float voxel_step) const {
  // f * truncation_max is how far ahead, in depth along the optical axis (t), the views that
  // integrated this voxel measured the surface: a Newton step with slope one, then regula
  // falsi once the crossing is bracketed. Views from about this pose agree with that slope.
  const float truncation_max = static_cast<float>(options_.truncation_max_m);
  const uint16_t min_weight = static_cast<uint16_t>(std::ceil(options_.min_weight));
  const float min_step = 0.5f * voxel_step;
  float tb = t_measured, fb;
  if (!sample_trilinear(q0 + tb * dq, &fb)) return 0.0f;
  for (int step = 0; step < 3; ++step) {
    float next = tb + fb * truncation_max;
    if (std::abs(next - tb) < min_step) next = tb + (fb >= 0.0f ? min_step : -min_step);
    if (std::abs(next - t_measured) > band) return 0.0f;
    const float ta = tb, fa = fb;
    tb = next;
    if (!sample_trilinear(q0 + tb * dq, &fb)) return 0.0f;
    if ((fa >= 0.0f) == (fb >= 0.0f)) continue;
    // The surface needs min_weight observations on both sides, as the march demands.
    const float t_front = fa >= 0.0f ? ta : tb, t_back = fa >= 0.0f ? tb : ta;
    if (nearest_voxel(q0 + t_front * dq).weight < min_weight || nearest_voxel(q0 + t_back * dq).weight < min_weight)
      return 0.0f;
    return fa >= 0.0f ? regula_falsi(q0, dq, ta, fa, tb, fb) : regula_falsi(q0, dq, tb, fb, ta, fa);
  }
  return 0.0f;
}

const Voxel& TsdfFusion::nearest_voxel(const Eigen::Vector3f& q) const {
  int g[3];
  for (int a = 0; a < 3; ++a) g[a] = std::min(volume_.axis_voxels(a) - 1, std::max(0, floor_to_int(q[a])));
  return volume_.data()[volume_.axis_table(0)[g[0]] + volume_.axis_table(1)[g[1]] + volume_.axis_table(2)[g[2]]];
}

float TsdfFusion::trace(const Eigen::Vector3f& q0, const Eigen::Vector3f& dq, float metres_per_t, float t_near,
                        float t_far, float t_measured, float band) const {
  // t is depth along the optical axis; one unit of t moves metres_per_t metres, |dq| voxels.
  const int n[3] = {volume_.axis_voxels(0), volume_.axis_voxels(1), volume_.axis_voxels(2)};
  // Clip the ray to the volume once, so that the march below never leaves it.
  for (int a = 0; a < 3; ++a) {
    if (std::abs(dq[a]) < 1e-12f) {
      if (q0[a] < 0.0f || q0[a] >= static_cast<float>(n[a])) return 0.0f;
      continue;
    }
    const float t0 = -q0[a] / dq[a], t1 = (static_cast<float>(n[a]) - q0[a]) / dq[a];
    t_near = std::max(t_near, std::min(t0, t1));
    t_far = std::min(t_far, std::max(t0, t1));
  }
  if (t_near > t_far) return 0.0f;

  const float voxel_step = static_cast<float>(volume_.voxel_size_m()) / metres_per_t;
  const float truncation_max = static_cast<float>(options_.truncation_max_m);
  const float free_step = 0.8f * truncation_max / metres_per_t;
  // Inside observed blocks a band is never thinner than the smallest truncation.
  const float unobserved_step = 0.75f * static_cast<float>(options_.truncation_min_m) / metres_per_t;
  const uint16_t min_weight = static_cast<uint16_t>(std::ceil(options_.min_weight));
  const int32_t* tx = volume_.axis_table(0);
  const int32_t* ty = volume_.axis_table(1);
  const int32_t* tz = volume_.axis_table(2);
  const Voxel* data = volume_.data();
  const auto address_at = [&](float t, int* g) {
    const Eigen::Vector3f q = q0 + t * dq;
    for (int a = 0; a < 3; ++a) g[a] = std::min(n[a] - 1, std::max(0, floor_to_int(q[a])));
    return tx[g[0]] + ty[g[1]] + tz[g[2]];
  };

  float t = t_near;
  int g[3];
  // A measured depth starts the march just in front of it, provided that point is observed
  // free space (positive): then no surface lies between it and the band being approached
  // except one thinner than the start offset, which terrain does not have. Anything else
  // (a hint inside or behind a surface, or in unobserved space) marches from t_near.
  const float hint_start = t_measured - band;
  if (t_measured > 0.0f && hint_start > t_near && hint_start < t_far) {
    const Voxel& voxel = data[address_at(hint_start, g)];
    if (voxel.weight >= min_weight && voxel.tsdf_q > 0) {
      // Most rays meet the fused surface within the band of their own measurement.
      const float t_surface = crossing_near_measurement(q0, dq, t_measured, band, voxel_step);
      if (t_surface > 0.0f) return t_surface;
      t = hint_start;
    }
  }
  float prev_t = 0.0f, prev_f = 0.0f;
  bool prev_positive = false;
  while (t <= t_far) {
    const int32_t address = address_at(t, g);
    const Voxel& voxel = data[address];
    if (voxel.weight < min_weight) {
      prev_positive = false;
      if (volume_.block_observed(address >> (3 * TsdfVolume::kBlockShift))) {
        t += unobserved_step;
      } else {  // skip to where the ray leaves this block
        float t_exit = std::numeric_limits<float>::infinity();
        for (int a = 0; a < 3; ++a) {
          if (std::abs(dq[a]) < 1e-12f) continue;
          const int block = g[a] >> TsdfVolume::kBlockShift;
          const float face = static_cast<float>((dq[a] > 0.0f ? block + 1 : block) * TsdfVolume::kBlockSide);
          t_exit = std::min(t_exit, (face - q0[a]) / dq[a]);
        }
        t = std::max(t, t_exit) + 0.25f * voxel_step;
      }
      continue;
    }
    const float f = voxel.tsdf();
    if (f < 0.0f) {
      if (prev_positive) return refine_crossing(q0, dq, prev_t, prev_f, t, f, voxel_step);
      t += voxel_step;  // behind a surface seen from its back or not yet entered from the front
      continue;
    }
    prev_positive = true;
    prev_t = t;
    prev_f = f;
    t += std::max(voxel_step, free_step * f);
  }
  return 0.0f;
}

RaycastStats TsdfFusion::raycast(const Eigen::Isometry3d& X_WC, cv::Mat* depth_m, const cv::Mat* hint_depth_m) {
  const Stopwatch stopwatch;
  RaycastStats stats;
  depth_m->create(camera_.height, camera_.width, CV_32FC1);
  if (!placed_) {
    depth_m->setTo(0.0f);
    stats.ms = stopwatch.elapsed_ms();
    return stats;
  }
  compute_ray_ranges(X_WC);
  const bool use_hint = hint_depth_m != nullptr && hint_depth_m->type() == CV_32FC1 &&
                        hint_depth_m->cols == camera_.width && hint_depth_m->rows == camera_.height;

  const float inv_s = static_cast<float>(1.0 / volume_.voxel_size_m());
  const Eigen::Matrix3f dq_C = X_WC.linear().cast<float>() * inv_s;  // camera ray -> voxel units
  const Eigen::Vector3f q0 = X_WC.translation().cast<float>() * inv_s -
                             (volume_.origin_block() * TsdfVolume::kBlockSide).cast<float>();
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float max_depth = static_cast<float>(options_.max_depth_m);
  const TruncationModel truncation(options_, camera_);
  const auto trace_pixel = [&](int u, int v) {
    const std::size_t tile = static_cast<std::size_t>((v / kTilePx) * tiles_x_ + u / kTilePx);
    const float t_near = std::max(min_depth, tile_near_[tile]);
    const float t_far = std::min(max_depth, tile_far_[tile]);
    if (t_near > t_far) return 0.0f;
    const Eigen::Vector3f ray_C(static_cast<float>((u - camera_.cx) / camera_.fx),
                                static_cast<float>((v - camera_.cy) / camera_.fy), 1.0f);
    const float d = use_hint ? hint_depth_m->ptr<float>(v)[u] : 0.0f;
    return trace(q0, dq_C * ray_C, ray_C.norm(), t_near, t_far, d, d > 0.0f ? truncation.at(d) : 0.0f);
  };

  // Rays go out in 32 x 16 pixel tiles rather than image rows: neighbouring rays read the same
  // voxel blocks, which then stay in the core's cache.
  const int stride = options_.raycast_stride_px;
  const int coarse = options_.raycast_coarse_first ? 2 * stride : stride;
  constexpr int kTaskW = 32, kTaskH = 16;
  const int tasks_x = (camera_.width + kTaskW - 1) / kTaskW;
  const int tasks_y = (camera_.height + kTaskH - 1) / kTaskH;
  pool_.parallel_for(tasks_x * tasks_y, [&](int task, int) {
    const int u0 = (task % tasks_x) * kTaskW, v0 = (task / tasks_x) * kTaskH;
    const int u_end = std::min(camera_.width, u0 + kTaskW), v_end = std::min(camera_.height, v0 + kTaskH);
    const int u_first = (u0 + coarse - 1) / coarse * coarse, v_first = (v0 + coarse - 1) / coarse * coarse;
    for (int v = v_first; v < v_end; v += coarse) {
      float* out = depth_m->ptr<float>(v);
      for (int u = u_first; u < u_end; u += coarse) out[u] = trace_pixel(u, v);
    }
  });
  if (coarse != stride) {
    // The rest of the stride lattice: a point inside a coarse cell whose four corners found
    // one smooth surface is interpolated from them; anywhere else (edges, holes, the image
    // border) it is traced. On a surface a coarse cell (4 px) spans under two voxels inside
    // 5.5 m, so the interpolation loses no detail the volume holds.
    const int last_u = (camera_.width - 1) / coarse * coarse, last_v = (camera_.height - 1) / coarse * coarse;
    const float agree_m = static_cast<float>(3.0 * options_.voxel_size_m);
    pool_.parallel_for(tasks_x * tasks_y, [&](int task, int) {
      // A task takes the coarse cells whose top-left corner lies in its tile.
      const int u_begin = (task % tasks_x) * kTaskW, v_begin = (task / tasks_x) * kTaskH;
      const int u_end = std::min(camera_.width, u_begin + kTaskW);
      const int v_end = std::min(camera_.height, v_begin + kTaskH);
      const int u_first = (u_begin + coarse - 1) / coarse * coarse;
      const int v_first = (v_begin + coarse - 1) / coarse * coarse;
      const float inv_coarse = 1.0f / static_cast<float>(coarse);
      for (int v0 = v_first; v0 < v_end; v0 += coarse) {
        const bool full_v = v0 + coarse <= last_v;
        const float* r0 = depth_m->ptr<float>(v0);
        const float* r1 = full_v ? depth_m->ptr<float>(v0 + coarse) : r0;
        for (int u0 = u_first; u0 < u_end; u0 += coarse) {
          bool smooth = full_v && u0 + coarse <= last_u;
          float d00 = 0.0f, d01 = 0.0f, d10 = 0.0f, d11 = 0.0f;
          if (smooth) {
            d00 = r0[u0], d01 = r0[u0 + coarse], d10 = r1[u0], d11 = r1[u0 + coarse];
            const float lo = std::min(std::min(d00, d01), std::min(d10, d11));
            const float hi = std::max(std::max(d00, d01), std::max(d10, d11));
            smooth = lo > 0.0f && hi - lo <= agree_m + 0.02f * lo;
          }
          for (int cv = 0; cv < coarse && v0 + cv < camera_.height; cv += stride) {
            float* out = depth_m->ptr<float>(v0 + cv);
            const float fv = static_cast<float>(cv) * inv_coarse;
            for (int cu = cv == 0 ? stride : 0; cu < coarse && u0 + cu < camera_.width; cu += stride) {
              if (smooth) {
                const float fu = static_cast<float>(cu) * inv_coarse;
                const float top = d00 + fu * (d01 - d00), bottom = d10 + fu * (d11 - d10);
                out[u0 + cu] = top + fv * (bottom - top);
              } else {
                out[u0 + cu] = trace_pixel(u0 + cu, v0 + cv);
              }
            }
          }
        }
      }
    });
  }
  if (stride > 1) fill_between_rays(depth_m);

  stats.pixels_with_depth = cv::countNonZero(*depth_m);  // depths are >= 0
  stats.ms = stopwatch.elapsed_ms();
  return stats;
}

void TsdfFusion::fill_between_rays(cv::Mat* depth_m) {
  // Pixels between traced ones interpolate bilinearly when the four traced neighbours all hit
  // and agree (the same surface); across a depth edge or a hole they copy the nearest traced
  // pixel, so edges stay within a stride of where the rays put them.
  const int stride = options_.raycast_stride_px;
  const int last_u = ((camera_.width - 1) / stride) * stride;
  const int last_v = ((camera_.height - 1) / stride) * stride;
  const float inv_stride = 1.0f / static_cast<float>(stride);
  const float agree_m = static_cast<float>(3.0 * options_.voxel_size_m);
  constexpr int kRowsPerTask = 16;
  pool_.parallel_for((camera_.height + kRowsPerTask - 1) / kRowsPerTask, [&](int task, int) {
    const int v_end = std::min(camera_.height, (task + 1) * kRowsPerTask);
    for (int v = task * kRowsPerTask; v < v_end; ++v) {
      const int v0 = (v / stride) * stride;
      const int v1 = std::min(v0 + stride, last_v);
      const float fv = static_cast<float>(v - v0) * inv_stride;
      const float* r0 = depth_m->ptr<float>(v0);
      const float* r1 = depth_m->ptr<float>(v1);
      float* out = depth_m->ptr<float>(v);
      // Cell by cell along the row, so that the pixel loop needs no division.
      for (int u0 = 0; u0 < camera_.width; u0 += stride) {
        const int u1 = std::min(u0 + stride, last_u);
        const float d00 = r0[u0], d01 = r0[u1], d10 = r1[u0], d11 = r1[u1];
        const float lo = std::min(std::min(d00, d01), std::min(d10, d11));
        const float hi = std::max(std::max(d00, d01), std::max(d10, d11));
        const bool smooth = lo > 0.0f && hi - lo <= agree_m + 0.02f * lo;
        const int u_end = std::min(camera_.width, u0 + stride);
        for (int u = (v == v0 ? u0 + 1 : u0); u < u_end; ++u) {
          const float fu = static_cast<float>(u - u0) * inv_stride;
          if (smooth) {
            const float top = d00 + fu * (d01 - d00), bottom = d10 + fu * (d11 - d10);
            out[u] = top + fv * (bottom - top);
          } else {
            const bool right = fu > 0.5f, down = fv > 0.5f;
            out[u] = down ? (right ? d11 : d10) : (right ? d01 : d00);
          }
        }
      }
    }
  });
}

void TsdfFusion::extract_surface_W(std::vector<Eigen::Vector3f>* points_W) {
  constexpr int kSide = TsdfVolume::kBlockSide;
  const float s = static_cast<float>(volume_.voxel_size_m());
  const float min_weight = std::max(options_.min_weight, 1e-6f);
  const float truncation_max = static_cast<float>(options_.truncation_max_m);
  const float max_jump_m = 4.0f * s;
  surface_per_thread_.resize(static_cast<std::size_t>(pool_.threads()));
  for (auto& list : surface_per_thread_) list.clear();
  const int slots = volume_.block_count();
  constexpr int kSlotsPerTask = 64;
  constexpr int kAxisStride[3] = {1, kSide, kSide * kSide};
  // The neighbour of voxel a (world index g, index `local` inside its block) one step along
  // `axis` in direction dir (+1 / -1); nullptr outside the volume.
  const auto neighbour = [&](const Voxel& a, const Eigen::Vector3i& g, const int local[3], int axis,
                             int dir) -> const Voxel* {
    const int next = local[axis] + dir;
    if (next >= 0 && next < kSide) return &a + dir * kAxisStride[axis];
    Eigen::Vector3i n = g;
    n[axis] += dir;
    return volume_.voxel(n);
  };
  // True when one of the four horizontal neighbours of voxel g has a zero crossing along z
  // (between seen voxels, levels g.z() - 1 .. g.z() + 1) within half a voxel of z (voxel units).
  const auto column_crossing_near = [&](const Eigen::Vector3i& g, float z) {
    static constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
    for (int n = 0; n < 4; ++n) {
      for (int level = g.z() - 1; level <= g.z(); ++level) {
        const Voxel* lo = volume_.voxel(Eigen::Vector3i(g.x() + kDx[n], g.y() + kDy[n], level));
        const Voxel* hi = volume_.voxel(Eigen::Vector3i(g.x() + kDx[n], g.y() + kDy[n], level + 1));
        if (lo == nullptr || hi == nullptr || lo->weight < min_weight || hi->weight < min_weight) continue;
        const float f_lo = lo->tsdf(), f_hi = hi->tsdf();
        if (!(f_lo < 0.0f && f_hi >= 0.0f)) continue;
        const float crossing = static_cast<float>(level) + 0.5f + f_lo / (f_lo - f_hi);
        if (std::abs(crossing - z) <= 0.5f) return true;
      }
    }
    return false;
  };
  pool_.parallel_for((slots + kSlotsPerTask - 1) / kSlotsPerTask, [&](int task, int thread) {
    std::vector<Eigen::Vector3f>& out = surface_per_thread_[static_cast<std::size_t>(thread)];
    const int end = std::min(slots, (task + 1) * kSlotsPerTask);
    for (int slot = task * kSlotsPerTask; slot < end; ++slot) {
      if (!volume_.block_observed(slot)) continue;
      const Eigen::Vector3i g0 = volume_.block_of_slot(slot) * kSide;
      const Voxel* block = volume_.block_voxels(slot);
      for (int k = 0; k < kSide; ++k)
        for (int j = 0; j < kSide; ++j)
          for (int i = 0; i < kSide; ++i) {
            const Voxel& a = block[i + kSide * (j + kSide * k)];
            if (a.weight < min_weight) continue;
            const Eigen::Vector3i g = g0 + Eigen::Vector3i(i, j, k);
            const int local[3] = {i, j, k};
            const float fa = a.tsdf();
            for (int axis = 0; axis < 3; ++axis) {
              const Voxel* b = neighbour(a, g, local, axis, +1);
              const bool b_seen = b != nullptr && b->weight >= min_weight;
              if (b_seen) {
                const float fb = b->tsdf();
                // A surface changes the distance by about a voxel between neighbours (more at
                // grazing views); a bigger jump is a silhouette: free space seen past an edge
                // beside the inside of the object.
                if ((fa >= 0.0f) != (fb >= 0.0f) && std::abs(fa - fb) * truncation_max <= max_jump_m) {
                  Eigen::Vector3f p = (g.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * s;
                  p[axis] += s * fa / (fa - fb);
                  out.push_back(p);
                }
              }
            }
            // The edge of what was seen: at the border of a view (the image's edge, the
            // shadow of a step's nose) the voxel just above a surface is observed while the
            // one just below it projects outside the image or behind the occluder and never
            // is, so no pair finds the crossing and the surface ends a voxel short of where
            // it was seen (2 cm of a stair tread's back, issue 11). Such a voxel, above a
            // surface and within a voxel of it, whose neighbour above is a voxel further out
            // (a surface facing up), continues the field down to the crossing, where a
            // neighbouring column has its crossing at the same height: the fused surface
            // goes on by one voxel. Only upward, the tops the planner stands on; carved
            // voxels inside a block beside a silhouette are positive too, but lie a voxel or
            // more below the block's top.
            if (fa <= 0.0f || fa * truncation_max > s) continue;
            const Voxel* above = neighbour(a, g, local, 2, +1);
            const Voxel* below = neighbour(a, g, local, 2, -1);
            if (above == nullptr || above->weight < min_weight || (below != nullptr && below->weight >= min_weight))
              continue;
            const float rise = (above->tsdf() - fa) * truncation_max;  // metres per voxel
            if (!(rise >= 0.5f * s && rise <= 1.5f * s) || fa * truncation_max > rise) continue;
            const float z = static_cast<float>(g.z()) + 0.5f - fa * truncation_max / rise;  // voxels
            if (!column_crossing_near(g, z)) continue;
            Eigen::Vector3f p = (g.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * s;
            p.z() = z * s;
            out.push_back(p);
          }
    }
  });
  points_W->clear();
  for (const auto& list : surface_per_thread_) points_W->insert(points_W->end(), list.begin(), list.end());
}

}  // namespace foothold::fusion
