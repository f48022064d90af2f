// lcmlog-cut's library on a log written here: a window, a channel regex and a rate limit
// keep exactly the events they should, with their timestamps.
#include <gtest/gtest.h>

#include <filesystem>

#include "foothold/common/eventlog.hpp"
#include "foothold/replay/log_cut.hpp"

namespace foothold::replay {
namespace {

class LogCutTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::path(::testing::TempDir()) / "foothold_log_cut";
    std::filesystem::create_directories(dir_);
    input_ = (dir_ / "in.lcmlog").string();
    LogWriter writer(input_);
    const uint8_t payload[8] = {1, 2, 3, 4, 5, 6, 7, 8};
    // 4 s: SCAN at 40 Hz, CAMERA at 15 Hz (every 66.667 ms), POSE_BODY at 100 Hz.
    for (int64_t t_us = 0; t_us <= 4'000'000; t_us += 5'000) {
      const int64_t stamp = kStart_us + t_us;
      if (t_us % 25'000 == 0) writer.write_raw("SCAN", stamp, payload, sizeof payload);
      if ((t_us * 15) % 1'000'000 < 75'000) writer.write_raw("CAMERA", stamp, payload, sizeof payload);
      if (t_us % 10'000 == 0) writer.write_raw("POSE_BODY", stamp, payload, 4);
    }
  }

  std::vector<LogEvent> read(const std::string& path) {
    std::vector<LogEvent> events;
    LogReader reader(path);
    LogEvent e;
    while (reader.next(&e)) events.push_back(e);
    return events;
  }

  static constexpr int64_t kStart_us = 1'700'000'000'000'000;
  std::filesystem::path dir_;
  std::string input_;
};

TEST_F(LogCutTest, WindowRegexAndRateKeepWhatTheySay) {
  CutOptions options;
  options.from_s = 1.0;
  options.to_s = 3.0;
  options.channels = "SCAN|CAMERA";
  options.max_rate_hz["CAMERA"] = 2.0;
  const std::string out = (dir_ / "out.lcmlog").string();
  const CutSummary summary = cut_log(input_, out, options);

  int scans = 0, frames = 0;
  int64_t last_frame = 0;
  for (const LogEvent& e : read(out)) {
    const int64_t t_us = e.timestamp - kStart_us;
    EXPECT_GE(t_us, 1'000'000);
    EXPECT_LE(t_us, 3'000'000);
    ASSERT_NE(e.channel, "POSE_BODY");
    EXPECT_EQ(e.data.size(), 8u);
    if (e.channel == "SCAN") ++scans;
    if (e.channel == "CAMERA") {
      if (frames > 0) {
        EXPECT_GE(e.timestamp - last_frame, 500'000);
      }
      last_frame = e.timestamp;
      ++frames;
    }
  }
  EXPECT_EQ(scans, 81);          // 1.000, 1.025, ..., 3.000 s
  EXPECT_GE(frames, 4);          // 2 Hz over 2 s, each at the first frame 0.5 s after the last
  EXPECT_LE(frames, 5);
  EXPECT_EQ(summary.kept, static_cast<std::size_t>(scans + frames));
  EXPECT_NEAR(summary.first_kept_s, 1.0, 1e-9);
}

TEST_F(LogCutTest, BadArgumentsAreRefusedWithTheirReason) {
  CutOptions bad_regex;
  bad_regex.channels = "(SCAN";
  EXPECT_THROW(cut_log(input_, (dir_ / "x.lcmlog").string(), bad_regex), std::invalid_argument);
  CutOptions bad_window;
  bad_window.from_s = 2.0;
  bad_window.to_s = 1.0;
  EXPECT_THROW(cut_log(input_, (dir_ / "x.lcmlog").string(), bad_window), std::invalid_argument);
  CutOptions bad_rate;
  bad_rate.max_rate_hz["CAMERA"] = 0.0;
  EXPECT_THROW(cut_log(input_, (dir_ / "x.lcmlog").string(), bad_rate), std::invalid_argument);
  try {
    cut_log((dir_ / "missing.lcmlog").string(), (dir_ / "x.lcmlog").string(), CutOptions{});
    FAIL() << "a missing input must throw";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.lcmlog"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace foothold::replay
