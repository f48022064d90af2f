// A dense TSDF volume on a world-aligned voxel grid that can move with the robot.
//
// The grid is the world's: voxel g (an integer triple) covers [g s, (g + 1) s) for voxel size
// s and has its sample at the centre (g + 0.5) s. Voxels are grouped in blocks of 8^3,
// block b holding voxels 8 b .. 8 b + 7. The volume holds a box of nb = (nbx, nby, nbz)
// blocks starting at world block `origin_block()`, and stores world block b at ring-buffer
// slot (b mod nb) per axis. Moving the volume therefore only changes the origin and clears
// the slots whose block left: nothing is copied. Moves are in whole blocks (8 voxels), so
// that each block stays one contiguous 512-voxel run, which the integrator and raycaster
// walk with unit strides.
#pragma once

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "foothold/fusion/huge_page_allocator.hpp"

namespace foothold::fusion {

/// 4 bytes: raycasting is bound by memory traffic, and half the bytes of two floats ran it
/// about a quarter faster (fusion-bench). The distance is stored relative to the largest
/// truncation (FusionOptions::truncation_max_m), so its step is 1/32767 of that (5 um at 16 cm).
struct Voxel {
  static constexpr float kTsdfScale = 32767.0f;
  int16_t tsdf_q = 0;   // signed distance / truncation_max, in [-1, 1], times kTsdfScale; > 0 in front
  uint16_t weight = 0;  // observations so far (capped); 0 = never observed

  float tsdf() const { return static_cast<float>(tsdf_q) * (1.0f / kTsdfScale); }
  /// `tsdf` must lie in [-1, 1].
  void set_tsdf(float tsdf) { tsdf_q = static_cast<int16_t>(tsdf * kTsdfScale + (tsdf >= 0.0f ? 0.5f : -0.5f)); }
};

class TsdfVolume {
 public:
  static constexpr int kBlockShift = 3;
  static constexpr int kBlockSide = 1 << kBlockShift;  // voxels per block edge
  static constexpr int kBlockVoxels = kBlockSide * kBlockSide * kBlockSide;

  /// `blocks` per axis must be positive. Starts empty, origin at world block (0, 0, 0).
  TsdfVolume(double voxel_size_m, const Eigen::Vector3i& blocks);

  double voxel_size_m() const { return voxel_size_m_; }
  double block_size_m() const { return voxel_size_m_ * kBlockSide; }
  const Eigen::Vector3i& blocks() const { return blocks_; }
  int block_count() const { return blocks_.prod(); }
  /// World block index of the volume's minimum corner.
  const Eigen::Vector3i& origin_block() const { return origin_block_; }
  /// The world box the volume covers, metres.
  Eigen::Vector3d min_corner_W() const;
  Eigen::Vector3d max_corner_W() const;

  /// Clears every voxel and places the volume at `origin_block`.
  void reset(const Eigen::Vector3i& origin_block);
  /// Moves the volume to `origin_block`. Blocks inside both the old and the new box keep
  /// their voxels; the slots of blocks that left are cleared and now hold the blocks that
  /// entered. Returns the number of blocks cleared.
  int shift_to(const Eigen::Vector3i& origin_block);

  /// Ring-buffer slot of world block b, or -1 when b is outside the volume.
  int slot_of_block(const Eigen::Vector3i& b) const;
  /// World block held by slot `slot` (in [0, block_count())).
  Eigen::Vector3i block_of_slot(int slot) const;
  /// The 512 voxels of a slot, x fastest: voxel (i, j, k) of the block at i + 8 j + 64 k.
  Voxel* block_voxels(int slot) { return &voxels_[static_cast<std::size_t>(slot) * kBlockVoxels]; }
  const Voxel* block_voxels(int slot) const {
    return &voxels_[static_cast<std::size_t>(slot) * kBlockVoxels];
  }
  /// True once any voxel of the slot's block has been observed since it was last cleared.
  bool block_observed(int slot) const { return observed_[static_cast<std::size_t>(slot)] != 0; }
  void mark_block_observed(int slot) { observed_[static_cast<std::size_t>(slot)] = 1; }

  /// The voxel with world index g, or nullptr outside the volume.
  const Voxel* voxel(const Eigen::Vector3i& g) const;
  Voxel* voxel(const Eigen::Vector3i& g);

  /// Per-axis address terms for fast lookups: for a world voxel index g inside the volume on
  /// axis a, address(g) = term(a, g) summed over the three axes indexes the voxel array.
  /// Returns -1 when g is outside the volume on that axis.
  inline int64_t axis_term(int axis, int g) const {
    const int rel = g - origin_block_[axis] * kBlockSide;
    if (rel < 0 || rel >= axis_voxels(axis)) return -1;
    return axis_table_[axis][static_cast<std::size_t>(rel)];
  }
  /// The same terms as a table over voxel indices relative to the volume's minimum corner
  /// (g - 8 origin_block), valid for [0, axis_voxels(axis)). The raycaster's inner loop reads
  /// these instead of recomputing the ring-buffer wrap per sample.
  const int32_t* axis_table(int axis) const { return axis_table_[axis].data(); }
  int axis_voxels(int axis) const { return blocks_[axis] * kBlockSide; }
  const Voxel* data() const { return voxels_.data(); }
  Voxel* data() { return voxels_.data(); }

 private:
  void clear_slot(int slot);
  void set_origin(const Eigen::Vector3i& origin_block);

  double voxel_size_m_;
  Eigen::Vector3i blocks_;
  Eigen::Vector3i origin_block_ = Eigen::Vector3i::Zero();
  Eigen::Vector3i origin_mod_ = Eigen::Vector3i::Zero();  // origin_block_ mod blocks_
  int64_t slot_stride_[3];   // voxels between neighbouring slots on each axis
  int64_t voxel_stride_[3];  // 1, 8, 64
  std::vector<int32_t> axis_table_[3];
  std::vector<Voxel, HugePageAllocator<Voxel>> voxels_;
  std::vector<uint8_t> observed_;
};

}  // namespace foothold::fusion
