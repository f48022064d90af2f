// Speckle removal: the connectivity rule, the size threshold, agreement with
// cv::filterSpeckles, the max-range cut and quality on frames with planted speckles.
#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>

#include "foothold/stereo_filter/speckle_filter.hpp"
#include "synthetic_frame.hpp"

namespace foothold::stereo_filter {
namespace {

SpeckleOptions small(int min_px) {
  SpeckleOptions options;
  options.min_component_px = min_px;
  options.step_px = 2.0;  // 32 in 1/16 px
  return options;
}

TEST(SpeckleFilter, NeighboursConnectOnlyWhenCloserThanTheStep) {
  // Two 2 x 2 blocks side by side: one component of 8 px when they differ by 31/16 px,
  // two of 4 px when by 32/16 px.
  for (int delta : {31, 32}) {
    cv::Mat d = cv::Mat::zeros(4, 6, CV_16UC1);
    d(cv::Rect(1, 1, 2, 2)).setTo(400);
    d(cv::Rect(3, 1, 2, 2)).setTo(400 + delta);
    SpeckleFilter filter(small(5));
    const std::size_t cleared = filter.apply(&d);
    EXPECT_EQ(cleared, delta == 31 ? 0u : 8u) << "delta " << delta;
  }
}

TEST(SpeckleFilter, DiagonalPixelsAreNotConnected) {
  cv::Mat d = cv::Mat::zeros(4, 4, CV_16UC1);
  d.at<uint16_t>(0, 0) = d.at<uint16_t>(1, 1) = d.at<uint16_t>(2, 2) = 100;
  SpeckleFilter filter(small(2));
  EXPECT_EQ(filter.apply(&d), 3u);
  EXPECT_EQ(cv::countNonZero(d), 0);
}

TEST(SpeckleFilter, ComponentsOfTheMinimumSizeStay) {
  cv::Mat d = cv::Mat::zeros(20, 20, CV_16UC1);
  d(cv::Rect(0, 0, 5, 4)).setTo(300);   // 20 px
  d(cv::Rect(10, 0, 9, 2)).setTo(300);  // 18 px
  // A U of 20 px whose arms are separate runs in every row but the last: only the union
  // through the bottom row makes it one component.
  d(cv::Rect(0, 10, 1, 8)).setTo(900);
  d(cv::Rect(0, 18, 6, 1)).setTo(905);
  d(cv::Rect(5, 12, 1, 6)).setTo(910);
  SpeckleFilter filter(small(20));
  EXPECT_EQ(filter.apply(&d), 18u);
  EXPECT_EQ(d.at<uint16_t>(0, 0), 300) << "a 20 px component is not under 20 px";
  EXPECT_EQ(d.at<uint16_t>(0, 10), 0) << "an 18 px component is";
  EXPECT_EQ(d.at<uint16_t>(10, 0), 900);
  EXPECT_EQ(d.at<uint16_t>(12, 5), 910);
}

TEST(SpeckleFilter, SameResultAsOpenCVsFilterSpeckles) {
  for (uint32_t seed : {1u, 2u, 3u}) {
    testing::SyntheticFrame frame = testing::make_frame(seed);
    cv::Mat ours = frame.disparity.clone();
    SpeckleFilter filter(SpeckleOptions{});
    filter.apply(&ours);
    // filterSpeckles wants CV_16S (disparities here stay under 2048 px). It removes blobs of
    // <= maxSpeckleSize px whose neighbours differ by <= maxDiff.
    cv::Mat theirs;
    frame.disparity.convertTo(theirs, CV_16SC1);
    cv::filterSpeckles(theirs, 0, 3999, 15);
    theirs.convertTo(theirs, CV_16UC1);
    EXPECT_GT(cv::countNonZero(frame.disparity != ours), 20000) << "nothing was filtered";
    EXPECT_EQ(cv::countNonZero(ours != theirs), 0) << "seed " << seed;
  }
}

TEST(SpeckleFilter, MaxRangeClearsFarReturns) {
  // MultiSense SL: fx 556 px, baseline 7 cm -> 10 m is 3.89 px = 62.3 / 16 px.
  const uint16_t min_d = min_disparity_for_range(556.0, 0.07, 10.0);
  EXPECT_EQ(min_d, 63);
  EXPECT_EQ(min_disparity_for_range(556.0, 0.07, 0.0), 0);
  cv::Mat d(100, 100, CV_16UC1, cv::Scalar(200));
  d(cv::Rect(0, 0, 100, 50)).setTo(40);  // beyond 10 m
  SpeckleOptions options;
  options.min_component_px = 100;
  options.min_disparity_16 = min_d;
  SpeckleFilter filter(options);
  EXPECT_EQ(filter.apply(&d), 5000u);
  EXPECT_EQ(d.at<uint16_t>(10, 10), 0);
  EXPECT_EQ(d.at<uint16_t>(80, 10), 200);
}

TEST(SpeckleFilter, RemovesPlantedSpecklesAndKeepsTheSurface) {
  SpeckleFilter filter(SpeckleOptions{});
  long speckle_px = 0, speckle_removed = 0, surface_px = 0, surface_kept = 0;
  for (uint32_t seed = 10; seed < 16; ++seed) {
    const testing::SyntheticFrame frame = testing::make_frame(seed);
    cv::Mat filtered = frame.disparity.clone();
    filter.apply(&filtered);
    for (int v = 0; v < filtered.rows; ++v) {
      for (int u = 0; u < filtered.cols; ++u) {
        if (frame.disparity.at<uint16_t>(v, u) == 0) continue;
        const bool kept = filtered.at<uint16_t>(v, u) != 0;
        if (frame.speckle.at<uint8_t>(v, u)) {
          ++speckle_px;
          speckle_removed += !kept;
        } else {
          ++surface_px;
          surface_kept += kept;
        }
      }
    }
  }
  ASSERT_GT(speckle_px, 50000);
  EXPECT_GE(static_cast<double>(speckle_removed) / speckle_px, 0.99)
      << speckle_removed << " of " << speckle_px << " speckle px removed";
  EXPECT_GE(static_cast<double>(surface_kept) / surface_px, 0.99)
      << surface_kept << " of " << surface_px << " surface px kept";
}

}  // namespace
}  // namespace foothold::stereo_filter
