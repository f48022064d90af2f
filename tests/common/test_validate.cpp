#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

std::string message_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const InvalidInput& e) {
    return e.what();
  }
  return "";
}

TEST(Validate, FiniteChecksNameTheElement) {
  const float ranges[3] = {1.0f, std::nanf(""), 2.0f};
  EXPECT_EQ(message_of([&] { require_finite(ranges, 3, "ranges"); }), "ranges[1] is NaN");
  EXPECT_EQ(message_of([] { require_finite(std::numeric_limits<double>::infinity(), "rpm"); }),
            "rpm is infinite");
  EXPECT_EQ(message_of([&] { require_finite(ranges, 1, "ranges"); }), "");
}

TEST(Validate, SizesCountsRanges) {
  EXPECT_EQ(message_of([] { require_size(1000, 1081, "ranges"); }),
            "ranges: declared 1081 elements, got 1000");
  EXPECT_NE(message_of([] { require_count(5'000'000, 1'000'000, "n_points"); }).find("exceeds"),
            std::string::npos);
  EXPECT_NE(message_of([] { require_count(-1, 10, "n"); }).find("negative"), std::string::npos);
  EXPECT_NE(message_of([] { require_in_range(-0.5, 0, 30, "range"); }).find("outside"), std::string::npos);
  const double not_unit[4] = {1, 1, 0, 0};
  EXPECT_NE(message_of([&] { require_unit_quaternion(not_unit, "quat"); }).find("unit"), std::string::npos);
}

TEST(Validate, UtimeGuardRejectsBackwardsAndStale) {
  UtimeGuard guard(0.25);
  const int64_t now = 1'000'000'000;
  guard.check(now - 100'000, now);
  EXPECT_NE(message_of([&] { guard.check(now - 200'000, now); }).find("backwards"), std::string::npos);
  EXPECT_NE(message_of([&] { guard.check(now - 100'000, now + 400'000); }).find("stale"), std::string::npos);
  EXPECT_NE(message_of([&] { guard.check(0, now); }).find("not positive"), std::string::npos);
  guard.check(now, now);
  EXPECT_EQ(guard.last_utime(), now);
  guard.reset();
  guard.check(now - 300'000 + 100'000, now);  // after a reset, earlier times are fine again
}

}  // namespace
}  // namespace foothold
