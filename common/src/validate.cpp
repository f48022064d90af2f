#include "foothold/common/validate.hpp"

#include "foothold/common/time.hpp"

#include <sstream>

namespace foothold {
namespace {

[[noreturn]] void throw_non_finite(double value, const char* field, long index) {
  std::ostringstream out;
  out << field;
  if (index >= 0) out << '[' << index << ']';
  out << (std::isnan(value) ? " is NaN" : " is infinite");
  throw InvalidInput(out.str());
}

template <class T>
void require_all_finite(const T* values, std::size_t n, const char* field) {
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i])) throw_non_finite(values[i], field, static_cast<long>(i));
  }
}

}  // namespace

void require_finite(double value, const char* field) {
  if (!std::isfinite(value)) throw_non_finite(value, field, -1);
}

void require_finite(const double* values, std::size_t n, const char* field) {
  require_all_finite(values, n, field);
}

void require_finite(const float* values, std::size_t n, const char* field) {
  require_all_finite(values, n, field);
}

void require_size(std::size_t actual, std::size_t declared, const char* field) {
  if (actual != declared) {
    std::ostringstream out;
    out << field << ": declared " << declared << " elements, got " << actual;
    throw InvalidInput(out.str());
  }
}

void require_count(int64_t count, int64_t max_count, const char* field) {
  if (count < 0 || count > max_count) {
    std::ostringstream out;
    out << field << ": " << count;
    if (count < 0) out << " is negative";
    else out << " exceeds the limit of " << max_count;
    throw InvalidInput(out.str());
  }
}

void require_in_range(double value, double lo, double hi, const char* field) {
  require_finite(value, field);
  if (value < lo || value > hi) {
    std::ostringstream out;
    out << field << " = " << value << " is outside [" << lo << ", " << hi << "]";
    throw InvalidInput(out.str());
  }
}

void require_unit_quaternion(const double wxyz[4], const char* field) {
  require_finite(wxyz, 4, field);
  const double norm2 = wxyz[0] * wxyz[0] + wxyz[1] * wxyz[1] + wxyz[2] * wxyz[2] + wxyz[3] * wxyz[3];
  if (std::abs(std::sqrt(norm2) - 1.0) > 1e-3) {
    std::ostringstream out;
    out << field << " is not a unit quaternion (norm " << std::sqrt(norm2) << ")";
    throw InvalidInput(out.str());
  }
}

void UtimeGuard::check(int64_t utime, int64_t now) {
  if (utime <= 0) {
    throw InvalidInput("utime " + std::to_string(utime) + " is not positive");
  }
  if (utime < last_utime_) {
    std::ostringstream out;
    out << "utime went backwards by " << utime_to_s(last_utime_ - utime) << " s";
    throw InvalidInput(out.str());
  }
  if (max_age_s_ > 0.0 && utime_to_s(now - utime) > max_age_s_) {
    std::ostringstream out;
    out << "stale: " << utime_to_s(now - utime) << " s old (limit " << max_age_s_ << " s)";
    throw InvalidInput(out.str());
  }
  last_utime_ = utime;
}

}  // namespace foothold
