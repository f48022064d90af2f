// A minimal parallel-for over index ranges for the per-point stages.
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <thread>
#include <vector>

namespace foothold::terrain_segmentation {

/// Calls fn(begin, end, thread_index) on chunks of [0, n) from `threads` threads (the caller's
/// among them). Chunks are handed out dynamically so uneven work (dense cells) balances.
template <class Fn>
void parallel_for(std::size_t n, int threads, std::size_t chunk, Fn&& fn) {
  const int workers = std::max(1, std::min<int>(threads, static_cast<int>((n + chunk - 1) / std::max<std::size_t>(chunk, 1))));
  if (workers <= 1) {
    if (n > 0) fn(std::size_t{0}, n, 0);
    return;
  }
  std::atomic<std::size_t> next{0};
  auto work = [&](int thread_index) {
    for (;;) {
      const std::size_t begin = next.fetch_add(chunk);
      if (begin >= n) return;
      fn(begin, std::min(n, begin + chunk), thread_index);
    }
  };
  std::vector<std::thread> pool;
  pool.reserve(static_cast<std::size_t>(workers - 1));
  for (int t = 1; t < workers; ++t) pool.emplace_back(work, t);
  work(0);
  for (auto& thread : pool) thread.join();
}

}  // namespace foothold::terrain_segmentation
