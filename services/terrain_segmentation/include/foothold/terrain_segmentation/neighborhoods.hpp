// Bounded neighbourhoods for the normals (step 3) and region growing (step 5).
#pragma once

#include <Eigen/Core>

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "foothold/terrain_segmentation/options.hpp"

namespace foothold::terrain_segmentation {

/// For each point, up to `stride` other points within the radius, nearest first (to within
/// one of 8 rings of equal area).
struct Neighborhoods {
  struct Free {
    void operator()(uint32_t* p) const;
  };
  int stride = 0;
  std::unique_ptr<uint32_t[], Free> index;  // point i's neighbours: index[i * stride + 0 .. count[i])
  std::vector<uint16_t> count;

  const uint32_t* of(std::size_t i) const { return index.get() + i * static_cast<std::size_t>(stride); }
  int size_of(std::size_t i) const { return count[i]; }
  /// Asks the cache for point i's list ahead of its use, for loops that visit points out of
  /// memory order (a list is 1.5 cache lines; growing's loop takes a sixth less with it).
  void prefetch(std::size_t i) const {
    const uint32_t* first = of(i);
    __builtin_prefetch(first);
    __builtin_prefetch(first + stride - 1);
  }
};

/// Reorders *points by vertical column of cells of edge radius_m, then by height (so that
/// neighbours lie close in memory), then finds every point's neighbours within radius_m among
/// the 3 x 3 surrounding columns and the heights within one cell. Where more than
/// max_neighbors qualify, an even subsample of them is kept (it still covers the whole ball):
/// the nearest few alone would span a millimetre-scale patch near the sensor, too small for a
/// normal on centimetre LIDAR noise. Cost per point is bounded (dense neighbourhoods are
/// scanned with a stride); no allocation per point.
///
/// on_lists, when given, is called on the worker threads with the lists so far and each
/// range [begin, end) of (reordered) points whose lists are complete, once per point, as
/// soon as they are: work on those lists (the normals) then finds them and the neighbours'
/// coordinates still in cache, and there is no wait for the whole search in between.
/// thread is the worker's index in [0, threads).
using ListsReady = std::function<void(const Neighborhoods& lists, std::size_t begin, std::size_t end, int thread)>;
Neighborhoods build_neighborhoods(std::vector<Eigen::Vector3f>* points,
                                  const SegmentationOptions::Neighborhood& options, int threads,
                                  const ListsReady& on_lists = {});

}  // namespace foothold::terrain_segmentation
