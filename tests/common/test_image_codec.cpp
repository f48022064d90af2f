#include <gtest/gtest.h>

#include <opencv2/core.hpp>
#include <zlib.h>

#include "foothold/common/image_codec.hpp"
#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

cv::Mat test_disparity() {
  // A MultiSense-sized disparity: a slanted floor (rows) plus a box with a sharp edge.
  cv::Mat d(544, 1024, CV_16UC1);
  for (int r = 0; r < d.rows; ++r) {
    for (int c = 0; c < d.cols; ++c) {
      uint16_t v = static_cast<uint16_t>(16 * (10 + r / 8));
      if (c > 400 && c < 600 && r > 200 && r < 300) v = 16 * 120 + (c % 7);
      if ((r * 31 + c * 17) % 97 == 0) v = 0;  // holes
      d.at<uint16_t>(r, c) = v;
    }
  }
  return d;
}

TEST(ImageCodec, DisparityZippedRoundTrip) {
  const cv::Mat d = test_disparity();
  const bot_core::image_t msg = encode_uint16_image(d, 42, /*zipped=*/true);
  EXPECT_EQ(msg.width, 1024);
  EXPECT_EQ(msg.height, 544);
  EXPECT_EQ(msg.row_stride, 2048);
  EXPECT_EQ(msg.size, static_cast<int32_t>(msg.data.size()));
  EXPECT_LT(msg.data.size(), d.total() * 2);  // it did compress
  const cv::Mat back = decode_uint16_image(msg, true);
  EXPECT_EQ(cv::norm(back, d, cv::NORM_INF), 0.0);
}

TEST(ImageCodec, StreamsInteroperateWithZlib) {
  // The wire format is zlib's: what the original stack (zlib, Z_BEST_SPEED) sent decodes here,
  // and what we send decodes with zlib.
  const cv::Mat d = test_disparity();
  const uLong raw_bytes = static_cast<uLong>(d.total() * 2);
  for (int level : {0, 1, 6}) {
    bot_core::image_t leveled;
    encode_uint16_image(d, 1, true, &leveled, level);
    cv::Mat inflated(d.size(), CV_16UC1);
    uLongf produced = raw_bytes;
    ASSERT_EQ(uncompress(inflated.data, &produced, leveled.data.data(), leveled.data.size()), Z_OK) << level;
    EXPECT_EQ(produced, raw_bytes);
    EXPECT_EQ(cv::norm(inflated, d, cv::NORM_INF), 0.0);
  }
  std::vector<Bytef> theirs(compressBound(raw_bytes));
  uLongf theirs_bytes = static_cast<uLongf>(theirs.size());
  ASSERT_EQ(compress2(theirs.data(), &theirs_bytes, d.data, raw_bytes, Z_BEST_SPEED), Z_OK);
  bot_core::image_t msg = encode_uint16_image(d, 1, false);
  msg.data.assign(theirs.begin(), theirs.begin() + theirs_bytes);
  msg.size = static_cast<int32_t>(msg.data.size());
  EXPECT_EQ(cv::norm(decode_uint16_image(msg, true), d, cv::NORM_INF), 0.0);
}

TEST(ImageCodec, RawDepthRoundTripAndPaddedRows) {
  const cv::Mat d = test_disparity();
  bot_core::image_t msg = encode_uint16_image(d, 1, /*zipped=*/false);
  EXPECT_EQ(cv::norm(decode_uint16_image(msg, false), d, cv::NORM_INF), 0.0);
  // A producer with padded rows (row_stride > 2 * width) still decodes.
  bot_core::image_t padded = msg;
  padded.row_stride = msg.row_stride + 8;
  padded.data.assign(static_cast<std::size_t>(padded.row_stride) * msg.height, 0);
  for (int r = 0; r < msg.height; ++r) {
    std::copy_n(msg.data.begin() + r * msg.row_stride, msg.row_stride, padded.data.begin() + r * padded.row_stride);
  }
  padded.size = static_cast<int32_t>(padded.data.size());
  EXPECT_EQ(cv::norm(decode_uint16_image(padded, false), d, cv::NORM_INF), 0.0);
}

TEST(ImageCodec, TruncatedAndCorruptImagesAreInvalidInput) {
  const bot_core::image_t good = encode_uint16_image(test_disparity(), 1, true);
  bot_core::image_t truncated = good;
  truncated.data.resize(good.data.size() / 2);
  truncated.size = static_cast<int32_t>(truncated.data.size());
  EXPECT_THROW(decode_uint16_image(truncated, true), InvalidInput);

  bot_core::image_t corrupt = good;
  for (std::size_t i = 0; i < corrupt.data.size(); i += 3) corrupt.data[i] ^= 0x5a;
  EXPECT_THROW(decode_uint16_image(corrupt, true), InvalidInput);

  bot_core::image_t wrong_size = good;
  wrong_size.height = 600;  // inflates to fewer bytes than declared
  EXPECT_THROW(decode_uint16_image(wrong_size, true), InvalidInput);

  bot_core::image_t huge = good;
  huge.width = 100000;
  EXPECT_THROW(decode_uint16_image(huge, true), InvalidInput);

  bot_core::image_t bad_stride = good;
  bad_stride.row_stride = 10;
  EXPECT_THROW(decode_uint16_image(bad_stride, true), InvalidInput);
}

TEST(ImageCodec, GrayImagesAndFindImage) {
  cv::Mat gray(32, 48, CV_8UC1);
  cv::randu(gray, 0, 255);
  bot_core::images_t images;
  images.utime = 5;
  images.n_images = 2;
  images.image_types = {bot_core::images_t::LEFT, bot_core::images_t::DISPARITY_ZIPPED};
  images.images = {encode_gray_image(gray, 5), encode_uint16_image(test_disparity(), 5, true)};
  const bot_core::image_t* left = find_image(images, bot_core::images_t::LEFT);
  ASSERT_NE(left, nullptr);
  EXPECT_EQ(cv::norm(decode_gray_image(*left), gray, cv::NORM_INF), 0.0);
  EXPECT_EQ(find_image(images, bot_core::images_t::DEPTH_MM_ZIPPED), nullptr);
  images.n_images = 3;  // declared more images than present
  EXPECT_THROW(find_image(images, bot_core::images_t::LEFT), InvalidInput);
}

// The simulator sends its left image as JPEG, as the MultiSense driver does: a smooth image
// comes back within a few grey levels, far smaller than raw, and a JPEG whose header
// disagrees with the image_t's size is refused.
TEST(ImageCodec, JpegGrayImages) {
  cv::Mat gray(120, 160, CV_8UC1);
  for (int r = 0; r < gray.rows; ++r) {
    for (int c = 0; c < gray.cols; ++c) gray.at<uint8_t>(r, c) = static_cast<uint8_t>(40 + r + c / 2);
  }
  bot_core::image_t jpeg = encode_jpeg_image(gray, 7, 90);
  EXPECT_EQ(jpeg.pixelformat, bot_core::image_t::PIXEL_FORMAT_MJPEG);
  EXPECT_EQ(jpeg.size, static_cast<int32_t>(jpeg.data.size()));
  EXPECT_LT(jpeg.data.size(), gray.total() / 4);
  const cv::Mat decoded = decode_gray_image(jpeg);
  ASSERT_EQ(decoded.size(), gray.size());
  EXPECT_LE(cv::norm(decoded, gray, cv::NORM_INF), 4.0);
  jpeg.width = 80;
  EXPECT_THROW(decode_gray_image(jpeg), InvalidInput);
  jpeg.width = 160;
  jpeg.data.resize(40);
  jpeg.size = 40;
  EXPECT_THROW(decode_gray_image(jpeg), InvalidInput);
  EXPECT_THROW(encode_jpeg_image(gray, 7, 0), std::invalid_argument);
}

}  // namespace
}  // namespace foothold
