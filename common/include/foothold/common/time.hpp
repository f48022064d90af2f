// Time: int64 microseconds ("utime") on the wire, seconds (double, *_s) or std::chrono inside.
#pragma once

#include <chrono>
#include <cstdint>

namespace foothold {

/// Wall-clock time in microseconds since the Unix epoch (the LCM utime convention).
inline int64_t now_utime() {
  return std::chrono::duration_cast<std::chrono::microseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

inline double utime_to_s(int64_t utime) { return static_cast<double>(utime) * 1e-6; }
inline int64_t s_to_utime(double seconds) { return static_cast<int64_t>(seconds * 1e6 + (seconds >= 0 ? 0.5 : -0.5)); }

/// Measures elapsed monotonic time, for stage timings and benchmarks.
class Stopwatch {
 public:
  Stopwatch() : start_(std::chrono::steady_clock::now()) {}
  void reset() { start_ = std::chrono::steady_clock::now(); }
  double elapsed_s() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  double elapsed_ms() const { return elapsed_s() * 1e3; }

 private:
  std::chrono::steady_clock::time_point start_;
};

}  // namespace foothold
