#include "foothold/stereo_filter/speckle_filter.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>

namespace foothold::stereo_filter {

SpeckleFilter::SpeckleFilter(SpeckleOptions options) : options_(options) {}

int32_t SpeckleFilter::find(int32_t r) {
  while (parent_[r] != r) {
    parent_[r] = parent_[parent_[r]];  // path halving
    r = parent_[r];
  }
  return r;
}

std::size_t SpeckleFilter::apply(cv::Mat* disparity16) {
  if (disparity16->type() != CV_16UC1) throw std::invalid_argument("SpeckleFilter: need CV_16UC1");
  const int width = disparity16->cols, height = disparity16->rows;
  const int step = static_cast<int>(std::lround(options_.step_px * 16.0));
  const uint16_t min_d = options_.min_disparity_16;
  std::size_t cleared = 0;

  runs_.clear();
  parent_.clear();
  row_begin_.resize(static_cast<std::size_t>(height) + 1);
  for (int y = 0; y < height; ++y) {
    uint16_t* row = disparity16->ptr<uint16_t>(y);
    if (min_d > 0) {
      for (int x = 0; x < width; ++x) {
        if (row[x] != 0 && row[x] < min_d) {
          row[x] = 0;
          ++cleared;
        }
      }
    }
    row_begin_[y] = static_cast<int32_t>(runs_.size());
    int x = 0;
    while (x < width) {
      if (row[x] == 0) {
        ++x;
        continue;
      }
      const int x0 = x++;
      while (x < width && row[x] != 0 && std::abs(int(row[x]) - int(row[x - 1])) < step) ++x;
      const int32_t id = static_cast<int32_t>(runs_.size());
      runs_.push_back({x0, x, y});
      parent_.push_back(id);
    }
    if (y == 0) continue;
    // Join this row's runs to the touching runs above, walking both sorted run lists once.
    const uint16_t* above = disparity16->ptr<uint16_t>(y - 1);
    int32_t i = row_begin_[y - 1], j = row_begin_[y];
    const int32_t i_end = row_begin_[y], j_end = static_cast<int32_t>(runs_.size());
    while (i < i_end && j < j_end) {
      const Run& a = runs_[i];
      const Run& b = runs_[j];
      const int lo = std::max(a.x0, b.x0), hi = std::min(a.x1, b.x1);
      for (int c = lo; c < hi; ++c) {
        if (std::abs(int(row[c]) - int(above[c])) < step) {
          const int32_t ra = find(i), rb = find(j);
          if (ra != rb) parent_[std::max(ra, rb)] = std::min(ra, rb);
          break;
        }
      }
      if (a.x1 < b.x1) {
        ++i;
      } else {
        ++j;
      }
    }
  }
  row_begin_[height] = static_cast<int32_t>(runs_.size());

  const std::size_t n = runs_.size();
  area_.assign(n, 0);
  for (std::size_t r = 0; r < n; ++r) area_[find(static_cast<int32_t>(r))] += runs_[r].x1 - runs_[r].x0;
  for (std::size_t r = 0; r < n; ++r) {
    if (area_[find(static_cast<int32_t>(r))] >= options_.min_component_px) continue;
    const Run& run = runs_[r];
    std::memset(disparity16->ptr<uint16_t>(run.y) + run.x0, 0, sizeof(uint16_t) * (run.x1 - run.x0));
    cleared += static_cast<std::size_t>(run.x1 - run.x0);
  }
  return cleared;
}

uint16_t min_disparity_for_range(double fx_px, double baseline_m, double max_range_m) {
  if (max_range_m <= 0.0) return 0;
  const double d16 = std::ceil(16.0 * fx_px * baseline_m / max_range_m);
  return static_cast<uint16_t>(std::clamp(d16, 1.0, 65535.0));
}

}  // namespace foothold::stereo_filter
