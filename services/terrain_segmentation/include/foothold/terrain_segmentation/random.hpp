// The random source of the RANSAC stages.
#pragma once

#include <cstdint>

namespace foothold::terrain_segmentation {

/// xorshift32: a tiny deterministic generator (a std::mt19937 is 5 kB of state per stream,
/// and the normals keep one stream per point). `state` must not be 0.
inline uint32_t next_random(uint32_t* state) {
  uint32_t x = *state;
  x ^= x << 13;
  x ^= x >> 17;
  x ^= x << 5;
  *state = x;
  return x;
}

}  // namespace foothold::terrain_segmentation
