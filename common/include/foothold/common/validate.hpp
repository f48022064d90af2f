// Input validation at service boundaries. A check that fails throws InvalidInput with a
// message naming the field; LcmNode catches it, logs one line with the channel and drops
// the message; one-shot CLIs print it with the file name and exit non-zero.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace foothold {

class InvalidInput : public std::runtime_error {
 public:
  explicit InvalidInput(const std::string& what) : std::runtime_error(what) {}
};

/// Throws InvalidInput(what) unless ok.
inline void require(bool ok, const std::string& what) {
  if (!ok) throw InvalidInput(what);
}

/// Throws unless value is finite ("field is NaN" / "field is infinite").
void require_finite(double value, const char* field);
/// Throws at the first non-finite element ("field[i] is NaN").
void require_finite(const double* values, std::size_t n, const char* field);
void require_finite(const float* values, std::size_t n, const char* field);

/// Throws unless a declared array length matches the data actually present
/// ("field: declared 1081 elements, got 1000").
void require_size(std::size_t actual, std::size_t declared, const char* field);

/// Throws unless 0 <= count <= max_count ("field: 5000000 exceeds the limit of 1000000").
void require_count(int64_t count, int64_t max_count, const char* field);

/// Throws unless lo <= value <= hi.
void require_in_range(double value, double lo, double hi, const char* field);

/// Throws unless the quaternion (w, x, y, z) is finite with norm within 1e-3 of 1.
void require_unit_quaternion(const double wxyz[4], const char* field);

/// Tracks one stream's utime: rejects time going backwards and, optionally, stale messages.
class UtimeGuard {
 public:
  /// max_age_s <= 0 disables the staleness check.
  explicit UtimeGuard(double max_age_s = 0.0) : max_age_s_(max_age_s) {}
  /// Throws if utime <= 0, is earlier than the last accepted one, or is older than max_age_s
  /// relative to now_utime; otherwise records it.
  void check(int64_t utime, int64_t now_utime);
  /// Forgets the last utime (after a log rewind or a simulator restart).
  void reset() { last_utime_ = 0; }
  int64_t last_utime() const { return last_utime_; }

 private:
  double max_age_s_;
  int64_t last_utime_ = 0;
};

}  // namespace foothold
