// Image codecs: zlib for DISPARITY_ZIPPED / DEPTH_MM_ZIPPED (the MultiSense convention),
// raw and JPEG gray images, and bot_core.image_t <-> cv::Mat.
//
// Disparity images are CV_16UC1 in 1/16 pixel (0 = no match); depth images are CV_16UC1
// in millimetres (0 = no depth).
#pragma once

#include <opencv2/core.hpp>

#include <bot_core/image_t.hpp>
#include <bot_core/images_t.hpp>

#include <cstdint>
#include <vector>

namespace foothold {

/// zlib-format compression (libdeflate underneath; level 1 = fastest, as the MultiSense
/// driver's Z_BEST_SPEED; 0 = stored blocks, still valid zlib).
std::vector<uint8_t> zlib_compress(const uint8_t* data, std::size_t size, int level = 1);
void zlib_compress(const uint8_t* data, std::size_t size, int level, std::vector<uint8_t>* out);
/// Inflates into exactly `expected_size` bytes; throws InvalidInput when the stream is
/// corrupt or inflates to another size.
void zlib_decompress(const uint8_t* data, std::size_t size, uint8_t* out, std::size_t expected_size);

/// Largest width or height accepted from the wire.
constexpr int kMaxImageSide = 8192;

/// Decodes a 16-bit single-channel image_t (disparity or depth). `zipped` selects zlib.
/// Throws InvalidInput on bad dimensions, a row stride too small, or a size mismatch.
cv::Mat decode_uint16_image(const bot_core::image_t& image, bool zipped);
/// Same, into a preallocated matrix (reallocated only when the size changes).
void decode_uint16_image(const bot_core::image_t& image, bool zipped, cv::Mat* out);
/// Encodes a CV_16UC1 matrix; pixelformat LE_GRAY16, row_stride = 2 * width; `level` is the
/// zlib level when zipped.
bot_core::image_t encode_uint16_image(const cv::Mat& image16, int64_t utime, bool zipped);
void encode_uint16_image(const cv::Mat& image16, int64_t utime, bool zipped, bot_core::image_t* out,
                         int level = 1);

/// Decodes GRAY (raw 8-bit) or MJPEG images to CV_8UC1.
cv::Mat decode_gray_image(const bot_core::image_t& image);
/// Encodes CV_8UC1 as raw GRAY.
bot_core::image_t encode_gray_image(const cv::Mat& gray, int64_t utime);
/// Encodes CV_8UC1 as JPEG (pixelformat MJPEG, as the MultiSense driver sends its left
/// image); `quality` 1..100. row_stride is the width, as for the decoded image.
bot_core::image_t encode_jpeg_image(const cv::Mat& gray, int64_t utime, int quality);

/// The first image of `type` (bot_core::images_t::LEFT, ...) or nullptr; throws InvalidInput
/// when n_images disagrees with the arrays.
const bot_core::image_t* find_image(const bot_core::images_t& images, int16_t type);

}  // namespace foothold
