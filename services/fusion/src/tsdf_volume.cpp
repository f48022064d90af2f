#include "foothold/fusion/tsdf_volume.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <stdexcept>

namespace foothold::fusion {
namespace {

int positive_mod(int a, int n) {
  const int r = a % n;
  return r < 0 ? r + n : r;
}

}  // namespace

TsdfVolume::TsdfVolume(double voxel_size_m, const Eigen::Vector3i& blocks)
    : voxel_size_m_(voxel_size_m), blocks_(blocks) {
  if (!(std::isfinite(voxel_size_m) && voxel_size_m > 0.0))
    throw std::invalid_argument("TsdfVolume: voxel size must be positive");
  if ((blocks.array() <= 0).any()) throw std::invalid_argument("TsdfVolume: block counts must be positive");
  slot_stride_[0] = kBlockVoxels;
  slot_stride_[1] = static_cast<int64_t>(kBlockVoxels) * blocks_.x();
  slot_stride_[2] = static_cast<int64_t>(kBlockVoxels) * blocks_.x() * blocks_.y();
  voxel_stride_[0] = 1;
  voxel_stride_[1] = kBlockSide;
  voxel_stride_[2] = kBlockSide * kBlockSide;
  if (static_cast<int64_t>(block_count()) * kBlockVoxels > INT32_MAX)
    throw std::invalid_argument("TsdfVolume: more than 2^31 voxels");
  voxels_.resize(static_cast<std::size_t>(block_count()) * kBlockVoxels);
  for (int a = 0; a < 3; ++a) axis_table_[a].resize(static_cast<std::size_t>(axis_voxels(a)));
  set_origin(origin_block_);
  observed_.assign(static_cast<std::size_t>(block_count()), 0);
}

Eigen::Vector3d TsdfVolume::min_corner_W() const { return origin_block_.cast<double>() * block_size_m(); }

Eigen::Vector3d TsdfVolume::max_corner_W() const {
  return (origin_block_ + blocks_).cast<double>() * block_size_m();
}

void TsdfVolume::reset(const Eigen::Vector3i& origin_block) {
  std::fill(voxels_.begin(), voxels_.end(), Voxel{});
  std::fill(observed_.begin(), observed_.end(), 0);
  set_origin(origin_block);
}

void TsdfVolume::set_origin(const Eigen::Vector3i& origin_block) {
  origin_block_ = origin_block;
  for (int a = 0; a < 3; ++a) {
    origin_mod_[a] = positive_mod(origin_block[a], blocks_[a]);
    for (int rel = 0; rel < axis_voxels(a); ++rel) {
      int slot = (rel >> kBlockShift) + origin_mod_[a];
      if (slot >= blocks_[a]) slot -= blocks_[a];
      axis_table_[a][static_cast<std::size_t>(rel)] =
          static_cast<int32_t>(slot * slot_stride_[a] + (rel & (kBlockSide - 1)) * voxel_stride_[a]);
    }
  }
}

int TsdfVolume::shift_to(const Eigen::Vector3i& origin_block) {
  if (origin_block == origin_block_) return 0;
  int cleared = 0;
  const int n = block_count();
  for (int slot = 0; slot < n; ++slot) {
    const Eigen::Vector3i old_block = block_of_slot(slot);
    const Eigen::Vector3i rel = old_block - origin_block;
    const bool stays = (rel.array() >= 0).all() && (rel.array() < blocks_.array()).all();
    if (!stays) {
      clear_slot(slot);
      ++cleared;
    }
  }
  set_origin(origin_block);
  return cleared;
}

void TsdfVolume::clear_slot(int slot) {
  if (!observed_[static_cast<std::size_t>(slot)]) return;  // never written since last clear
  Voxel* v = block_voxels(slot);
  std::fill(v, v + kBlockVoxels, Voxel{});
  observed_[static_cast<std::size_t>(slot)] = 0;
}

int TsdfVolume::slot_of_block(const Eigen::Vector3i& b) const {
  int s[3];
  for (int a = 0; a < 3; ++a) {
    const int rel = b[a] - origin_block_[a];
    if (rel < 0 || rel >= blocks_[a]) return -1;
    s[a] = rel + origin_mod_[a];
    if (s[a] >= blocks_[a]) s[a] -= blocks_[a];
  }
  return s[0] + blocks_.x() * (s[1] + blocks_.y() * s[2]);
}

Eigen::Vector3i TsdfVolume::block_of_slot(int slot) const {
  const int s[3] = {slot % blocks_.x(), (slot / blocks_.x()) % blocks_.y(), slot / (blocks_.x() * blocks_.y())};
  Eigen::Vector3i b;
  for (int a = 0; a < 3; ++a) b[a] = origin_block_[a] + positive_mod(s[a] - origin_mod_[a], blocks_[a]);
  return b;
}

const Voxel* TsdfVolume::voxel(const Eigen::Vector3i& g) const {
  const int64_t x = axis_term(0, g.x()), y = axis_term(1, g.y()), z = axis_term(2, g.z());
  if (x < 0 || y < 0 || z < 0) return nullptr;
  return &voxels_[static_cast<std::size_t>(x + y + z)];
}

Voxel* TsdfVolume::voxel(const Eigen::Vector3i& g) {
  return const_cast<Voxel*>(static_cast<const TsdfVolume*>(this)->voxel(g));
}

}  // namespace foothold::fusion
