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
  if (!positive(o.truncation_m) || o.truncation_m < o.voxel_size_m)
    throw std::invalid_argument("fusion: truncation_m must be at least one voxel");
  if (!(o.max_weight >= 1.0f && o.max_weight <= 65535.0f) || !(o.min_weight >= 0.0f))
    throw std::invalid_argument("fusion: max_weight must be in [1, 65535] and min_weight >= 0");
  if (!positive(o.min_depth_m) || !(o.max_depth_m > o.min_depth_m))
    throw std::invalid_argument("fusion: need 0 < min_depth_m < max_depth_m");
  if (o.block_sample_stride_px < 1 || o.raycast_stride_px < 1)
    throw std::invalid_argument("fusion: strides must be >= 1 pixel");
  if (!std::isfinite(o.lookahead_m) || !std::isfinite(o.center_below_camera_m) ||
      !positive(o.recenter_distance_m))
    throw std::invalid_argument("fusion: volume placement values must be finite");
  return o;
}

inline int floor_to_int(float x) {
  const int i = static_cast<int>(x);
  return i - (static_cast<float>(i) > x);
}

}  // namespace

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
  const double distance_m =
      offset_blocks.cwiseAbs().maxCoeff() * volume_.block_size_m();
  if (distance_m <= options_.recenter_distance_m) return false;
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
  const float trunc = static_cast<float>(options_.truncation_m);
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
        const float z0 = std::max(min_depth, d - trunc);
        const float z1 = d + trunc;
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
  const float cx = static_cast<float>(camera_.cx), cy = static_cast<float>(camera_.cy);
  const float u_max = static_cast<float>(camera_.width) - 0.5f;
  const float v_max = static_cast<float>(camera_.height) - 0.5f;
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float trunc = static_cast<float>(options_.truncation_m);
  const float inv_trunc = 1.0f / trunc;
  const uint16_t max_weight = static_cast<uint16_t>(options_.max_weight);
  const float* depth = depth_m.ptr<float>(0);
  const std::size_t row_step = depth_m.step1();

  Voxel* voxels = volume_.block_voxels(slot);
  bool updated = false;
  for (int k = 0; k < kSide; ++k) {
    for (int j = 0; j < kSide; ++j) {
      const Eigen::Vector3f row_C = p0_C + static_cast<float>(j) * step_y + static_cast<float>(k) * step_z;
      Voxel* row = voxels + kSide * (j + kSide * k);
      for (int i = 0; i < kSide; ++i) {
        const Eigen::Vector3f p_C = row_C + static_cast<float>(i) * step_x;
        if (p_C.z() < min_depth) continue;
        const float inv_z = 1.0f / p_C.z();
        const float u = fx * p_C.x() * inv_z + cx;
        const float v = fy * p_C.y() * inv_z + cy;
        if (!(u >= -0.5f && u < u_max && v >= -0.5f && v < v_max)) continue;
        const float d = depth[static_cast<std::size_t>(v + 0.5f) * row_step + static_cast<std::size_t>(u + 0.5f)];
        if (d <= 0.0f) continue;
        const float sdf = d - p_C.z();
        if (sdf < -trunc) continue;  // hidden behind the measured surface: no information
        const float tsdf = std::min(1.0f, sdf * inv_trunc);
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

bool TsdfFusion::sample_trilinear(const Eigen::Vector3f& p_W, float* tsdf) const {
  const float inv_s = static_cast<float>(1.0 / volume_.voxel_size_m());
  const Eigen::Vector3f q = p_W * inv_s - Eigen::Vector3f::Constant(0.5f);
  int64_t terms[3][2];
  float frac[3];
  for (int a = 0; a < 3; ++a) {
    const int g = floor_to_int(q[a]);
    frac[a] = q[a] - static_cast<float>(g);
    terms[a][0] = volume_.axis_term(a, g);
    terms[a][1] = volume_.axis_term(a, g + 1);
    if (terms[a][0] < 0 || terms[a][1] < 0) return false;
  }
  // Unobserved corners (the edge of what the camera saw) are left out and the others
  // renormalised, as long as they carry most of the interpolation weight.
  const Voxel* data = volume_.data();
  float sum = 0.0f, total = 0.0f;
  for (int c = 0; c < 8; ++c) {
    const Voxel& v = data[terms[0][c & 1] + terms[1][(c >> 1) & 1] + terms[2][(c >> 2) & 1]];
    if (v.weight == 0) continue;
    const float w = ((c & 1) ? frac[0] : 1.0f - frac[0]) * ((c & 2) ? frac[1] : 1.0f - frac[1]) *
                    ((c & 4) ? frac[2] : 1.0f - frac[2]);
    sum += w * v.tsdf();
    total += w;
  }
  if (total < 0.5f) return false;
  *tsdf = sum / total;
  return true;
}

float TsdfFusion::refine_crossing(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float ta, float fa,
                                  float tb, float fb, float voxel_step) const {
  // The nearest-voxel samples bracket the crossing to within a step; the trilinear field can
  // place it a little outside that bracket, so widen by up to two voxels each way before
  // regula falsi on the trilinear field.
  float trilinear_a = 0.0f, trilinear_b = 0.0f;
  bool ok_a = sample_trilinear(origin_W + ta * dir_W, &trilinear_a);
  for (int i = 0; i < 2 && ok_a && trilinear_a < 0.0f; ++i) {
    ta -= voxel_step;
    ok_a = sample_trilinear(origin_W + ta * dir_W, &trilinear_a);
  }
  bool ok_b = ok_a && sample_trilinear(origin_W + tb * dir_W, &trilinear_b);
  for (int i = 0; i < 2 && ok_b && trilinear_b >= 0.0f; ++i) {
    tb += voxel_step;
    ok_b = sample_trilinear(origin_W + tb * dir_W, &trilinear_b);
  }
  if (ok_a && ok_b && trilinear_a >= 0.0f && trilinear_b < 0.0f) {
    fa = trilinear_a;
    fb = trilinear_b;
    // The TSDF is a projective distance along the optical axis, so f * truncation is a depth
    // error: stop once it is under 2 % of the truncation (1.6 mm at 8 cm). Grazing views,
    // where f changes slowly along the ray, need the extra iterations.
    for (int iteration = 0; iteration < 4; ++iteration) {
      const float tm = ta + (tb - ta) * fa / (fa - fb);
      float fm;
      if (!sample_trilinear(origin_W + tm * dir_W, &fm)) break;
      if (std::abs(fm) < 0.02f) return tm;
      if (fm >= 0.0f) {
        ta = tm, fa = fm;
      } else {
        tb = tm, fb = fm;
      }
    }
  }
  return ta + (tb - ta) * fa / (fa - fb);
}

float TsdfFusion::trace(const Eigen::Vector3f& origin_W, const Eigen::Vector3f& dir_W, float t_near,
                        float t_far, float t_hint) const {
  // t is depth along the optical axis; dir_W has unit z in the camera frame, so one unit of t
  // moves |dir_W| metres.
  const float s = static_cast<float>(volume_.voxel_size_m());
  const float inv_s = 1.0f / s;
  const float block_m = static_cast<float>(volume_.block_size_m());
  const float metres_per_t = dir_W.norm();
  const float voxel_step = s / metres_per_t;
  const float free_step = 0.8f * static_cast<float>(options_.truncation_m) / metres_per_t;
  const float unobserved_step = 0.5f * static_cast<float>(options_.truncation_m) / metres_per_t;
  const float min_weight = options_.min_weight;
  const Voxel* data = volume_.data();

  float t = t_near;
  float prev_t = 0.0f, prev_f = 0.0f;
  bool prev_positive = false;
  // A measured depth starts the march just in front of it, provided that point is observed
  // free space (positive): then no surface lies between it and the band being approached
  // except one thinner than the start offset, which terrain does not have. Anything else
  // (a hint inside or behind a surface, or in unobserved space) marches from t_near.
  const float hint_start = t_hint - static_cast<float>(options_.truncation_m);
  if (t_hint > 0.0f && hint_start > t_near && hint_start < t_far) {
    const Eigen::Vector3f p = origin_W + hint_start * dir_W;
    const int64_t ax = volume_.axis_term(0, floor_to_int(p.x() * inv_s));
    const int64_t ay = volume_.axis_term(1, floor_to_int(p.y() * inv_s));
    const int64_t az = volume_.axis_term(2, floor_to_int(p.z() * inv_s));
    if (ax >= 0 && ay >= 0 && az >= 0) {
      const Voxel& voxel = data[ax + ay + az];
      if (voxel.weight >= min_weight && voxel.tsdf_q > 0) t = hint_start;
    }
  }
  while (t <= t_far) {
    const Eigen::Vector3f p = origin_W + t * dir_W;
    const int g[3] = {floor_to_int(p.x() * inv_s), floor_to_int(p.y() * inv_s), floor_to_int(p.z() * inv_s)};
    const int64_t ax = volume_.axis_term(0, g[0]), ay = volume_.axis_term(1, g[1]), az = volume_.axis_term(2, g[2]);
    if (ax < 0 || ay < 0 || az < 0) {  // outside the volume (the ray may still enter it)
      prev_positive = false;
      t += 0.5f * block_m / metres_per_t;
      continue;
    }
    const int64_t address = ax + ay + az;
    const Voxel& voxel = data[address];
    if (voxel.weight < min_weight) {
      prev_positive = false;
      if (volume_.block_observed(static_cast<int>(address >> (3 * TsdfVolume::kBlockShift)))) {
        t += unobserved_step;
      } else {  // skip to where the ray leaves this block
        float t_exit = std::numeric_limits<float>::infinity();
        for (int a = 0; a < 3; ++a) {
          if (std::abs(dir_W[a]) < 1e-9f) continue;
          const int b = g[a] >> TsdfVolume::kBlockShift;
          const float face = static_cast<float>(dir_W[a] > 0.0f ? b + 1 : b) * block_m;
          t_exit = std::min(t_exit, (face - origin_W[a]) / dir_W[a]);
        }
        t = std::max(t + 0.25f * voxel_step, t_exit + 0.25f * voxel_step);
      }
      continue;
    }
    const float f = voxel.tsdf();
    if (f < 0.0f) {
      if (prev_positive) return refine_crossing(origin_W, dir_W, prev_t, prev_f, t, f, voxel_step);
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

  const Eigen::Matrix3f R_WC = X_WC.linear().cast<float>();
  const Eigen::Vector3f origin_W = X_WC.translation().cast<float>();
  const float min_depth = static_cast<float>(options_.min_depth_m);
  const float max_depth = static_cast<float>(options_.max_depth_m);
  // Rays go out in 32 x 16 pixel tiles rather than image rows: neighbouring rays read the same
  // voxel blocks, which then stay in the core's cache.
  const int stride = options_.raycast_stride_px;
  constexpr int kTaskW = 32, kTaskH = 16;
  const int tasks_x = (camera_.width + kTaskW - 1) / kTaskW;
  const int tasks_y = (camera_.height + kTaskH - 1) / kTaskH;
  pool_.parallel_for(tasks_x * tasks_y, [&](int task, int) {
    const int u0 = (task % tasks_x) * kTaskW, v0 = (task / tasks_x) * kTaskH;
    const int u_end = std::min(camera_.width, u0 + kTaskW), v_end = std::min(camera_.height, v0 + kTaskH);
    // First traced pixel at or after the tile corner: traced pixels are the multiples of stride.
    const int u_first = (u0 + stride - 1) / stride * stride, v_first = (v0 + stride - 1) / stride * stride;
    for (int v = v_first; v < v_end; v += stride) {
      float* out = depth_m->ptr<float>(v);
      const float* hint = use_hint ? hint_depth_m->ptr<float>(v) : nullptr;
      const int tile_row = (v / kTilePx) * tiles_x_;
      for (int u = u_first; u < u_end; u += stride) {
        const std::size_t tile = static_cast<std::size_t>(tile_row + u / kTilePx);
        const float t_near = std::max(min_depth, tile_near_[tile]);
        const float t_far = std::min(max_depth, tile_far_[tile]);
        if (t_near > t_far) {
          out[u] = 0.0f;
          continue;
        }
        const Eigen::Vector3f dir_W = R_WC * Eigen::Vector3f(static_cast<float>((u - camera_.cx) / camera_.fx),
                                                             static_cast<float>((v - camera_.cy) / camera_.fy), 1.0f);
        out[u] = trace(origin_W, dir_W, t_near, t_far, hint ? hint[u] : 0.0f);
      }
    }
  });
  if (stride > 1) fill_between_rays(depth_m);

  for (int v = 0; v < depth_m->rows; ++v) {
    const float* row = depth_m->ptr<float>(v);
    for (int u = 0; u < depth_m->cols; ++u) stats.pixels_with_depth += row[u] > 0.0f;
  }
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
      for (int u = 0; u < camera_.width; ++u) {
        if (v == v0 && u % stride == 0) continue;
        const int u0 = (u / stride) * stride;
        const int u1 = std::min(u0 + stride, last_u);
        const float fu = static_cast<float>(u - u0) * inv_stride;
        const float d00 = r0[u0], d01 = r0[u1], d10 = r1[u0], d11 = r1[u1];
        const float lo = std::min(std::min(d00, d01), std::min(d10, d11));
        const float hi = std::max(std::max(d00, d01), std::max(d10, d11));
        if (lo > 0.0f && hi - lo <= agree_m + 0.02f * lo) {
          const float top = d00 + fu * (d01 - d00), bottom = d10 + fu * (d11 - d10);
          out[u] = top + fv * (bottom - top);
        } else {
          const bool right = fu > 0.5f, down = fv > 0.5f;
          out[u] = down ? (right ? d11 : d10) : (right ? d01 : d00);
        }
      }
    }
  });
}

void TsdfFusion::extract_surface_W(std::vector<Eigen::Vector3f>* points_W) {
  constexpr int kSide = TsdfVolume::kBlockSide;
  const float s = static_cast<float>(volume_.voxel_size_m());
  const float min_weight = std::max(options_.min_weight, 1e-6f);
  surface_per_thread_.resize(static_cast<std::size_t>(pool_.threads()));
  for (auto& list : surface_per_thread_) list.clear();
  const int slots = volume_.block_count();
  constexpr int kSlotsPerTask = 64;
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
            if (a.weight < min_weight || std::abs(a.tsdf()) >= 1.0f) continue;
            const Eigen::Vector3i g = g0 + Eigen::Vector3i(i, j, k);
            const int local[3] = {i, j, k};
            for (int axis = 0; axis < 3; ++axis) {
              const Voxel* b;
              if (local[axis] + 1 < kSide) {
                b = &a + (axis == 0 ? 1 : axis == 1 ? kSide : kSide * kSide);
              } else {
                Eigen::Vector3i n = g;
                ++n[axis];
                b = volume_.voxel(n);
                if (b == nullptr) continue;
              }
              const float fa = a.tsdf(), fb = b->tsdf();
              if (b->weight < min_weight || std::abs(fb) >= 1.0f) continue;
              if ((fa >= 0.0f) == (fb >= 0.0f)) continue;
              Eigen::Vector3f p = (g.cast<float>() + Eigen::Vector3f::Constant(0.5f)) * s;
              p[axis] += s * fa / (fa - fb);
              out.push_back(p);
            }
          }
    }
  });
  points_W->clear();
  for (const auto& list : surface_per_thread_) points_W->insert(points_W->end(), list.begin(), list.end());
}

}  // namespace foothold::fusion
