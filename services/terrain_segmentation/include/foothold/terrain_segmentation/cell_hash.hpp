// Integer 3D cells and an open-addressing map from cell to a dense id, shared by the voxel
// grid and the neighbour grid. Written by hand because std::unordered_map allocates a node per
// cell (tens of thousands per cloud) and chases a pointer per lookup; this map is two flat
// arrays, sized once per call where the caller knows the count.
#pragma once

#include <Eigen/Core>

#include <cmath>
#include <cstdint>
#include <vector>

namespace foothold::terrain_segmentation {

/// Packs the cell of p (cell size 1/inv_size) into 64 bits, 21 bits per axis. Coordinates are
/// offset by 2^20 cells, so the grid spans +-2^20 cells (+-5 km at 0.5 cm) around the origin.
inline uint64_t cell_key(int64_t ix, int64_t iy, int64_t iz) {
  constexpr int64_t kOffset = int64_t{1} << 20;
  constexpr uint64_t kMask = (uint64_t{1} << 21) - 1;
  return ((static_cast<uint64_t>(ix + kOffset) & kMask) << 42) |
         ((static_cast<uint64_t>(iy + kOffset) & kMask) << 21) |
         (static_cast<uint64_t>(iz + kOffset) & kMask);
}

inline Eigen::Vector3i cell_of(const Eigen::Vector3f& p, float inv_size) {
  return Eigen::Vector3i(static_cast<int>(std::floor(p.x() * inv_size)),
                         static_cast<int>(std::floor(p.y() * inv_size)),
                         static_cast<int>(std::floor(p.z() * inv_size)));
}

/// Cell key -> dense id (0, 1, 2, ... in insertion order). Fixed capacity, linear probing.
class CellHashMap {
 public:
  static constexpr int32_t kMissing = -1;

  /// Room for expected_entries cells; the table doubles when it fills beyond half.
  explicit CellHashMap(std::size_t expected_entries) { allocate(expected_entries); }

  /// The id of `key`, inserting it with id size() when new.
  int32_t insert(uint64_t key) {
    std::size_t slot = hash(key);
    for (;;) {
      if (keys_[slot] == key) return ids_[slot];
      if (keys_[slot] == kEmpty) break;
      slot = (slot + 1) & mask_;
    }
    if (2 * static_cast<std::size_t>(size_) + 2 > mask_ + 1) {
      grow();
      return insert(key);
    }
    keys_[slot] = key;
    ids_[slot] = size_;
    return size_++;
  }

  int32_t find(uint64_t key) const {
    std::size_t slot = hash(key);
    for (;;) {
      if (keys_[slot] == key) return ids_[slot];
      if (keys_[slot] == kEmpty) return kMissing;
      slot = (slot + 1) & mask_;
    }
  }

  int32_t size() const { return size_; }

  /// Asks the cache for the slot where `key` is looked up first: a loop over keys in no
  /// spatial order calls it some keys ahead, each lookup being a cache miss otherwise.
  void prefetch(uint64_t key) const {
    const std::size_t slot = hash(key);
    __builtin_prefetch(keys_.data() + slot);
    __builtin_prefetch(ids_.data() + slot);
  }

 private:
  static constexpr uint64_t kEmpty = ~uint64_t{0};  // never a valid key (top bit unused)
  void allocate(std::size_t entries) {
    std::size_t capacity = 16;
    shift_ = 60;
    while (capacity < 2 * entries + 2) {
      capacity <<= 1;
      --shift_;
    }
    mask_ = capacity - 1;
    keys_.assign(capacity, kEmpty);
    ids_.resize(capacity);
  }
  void grow() {
    std::vector<uint64_t> keys;
    std::vector<int32_t> ids;
    keys.swap(keys_);
    ids.swap(ids_);
    allocate(2 * static_cast<std::size_t>(size_) + 2);
    for (std::size_t i = 0; i < keys.size(); ++i) {
      if (keys[i] == kEmpty) continue;
      std::size_t slot = hash(keys[i]);
      while (keys_[slot] != kEmpty) slot = (slot + 1) & mask_;
      keys_[slot] = keys[i];
      ids_[slot] = ids[i];
    }
  }
  std::size_t hash(uint64_t key) const {
    return static_cast<std::size_t>((key * 0x9E3779B97F4A7C15ull) >> shift_);
  }
  std::vector<uint64_t> keys_;
  std::vector<int32_t> ids_;
  std::size_t mask_ = 0;
  int shift_ = 60;  // 64 - log2(capacity): the hash takes the product's top bits
  int32_t size_ = 0;
};

}  // namespace foothold::terrain_segmentation
