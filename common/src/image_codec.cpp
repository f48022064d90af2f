#include "foothold/common/image_codec.hpp"

#include <libdeflate.h>

#include <opencv2/imgcodecs.hpp>

#include <cstring>
#include <stdexcept>
#include <string>

#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

void require_dimensions(const bot_core::image_t& image, int bytes_per_pixel) {
  if (image.width <= 0 || image.height <= 0 || image.width > kMaxImageSide ||
      image.height > kMaxImageSide) {
    throw InvalidInput("image size " + std::to_string(image.width) + " x " +
                       std::to_string(image.height) + " is outside 1.." + std::to_string(kMaxImageSide));
  }
  if (image.row_stride < image.width * bytes_per_pixel) {
    throw InvalidInput("row_stride " + std::to_string(image.row_stride) + " is below width * " +
                       std::to_string(bytes_per_pixel));
  }
  require_size(image.data.size(), static_cast<std::size_t>(std::max(0, image.size)), "data");
}

}  // namespace

namespace {

// libdeflate writes and reads the standard zlib format 4-5x faster than zlib itself on
// 1024 x 544 disparity frames (stereo-filter-bench: inflate 1.2-1.5 ms vs 7 ms, deflate at
// level 1 8.4 ms vs 20-29 ms, 4 % smaller). Its (de)compressors are costly to allocate, so
// each thread keeps one per level.
libdeflate_compressor* compressor_for(int level) {
  struct Cache {
    libdeflate_compressor* by_level[13] = {};
    ~Cache() {
      for (auto* c : by_level) libdeflate_free_compressor(c);
    }
  };
  thread_local Cache cache;
  if (level < 0 || level > 12) throw std::invalid_argument("zlib_compress: level must be in 0..12");
  if (!cache.by_level[level]) cache.by_level[level] = libdeflate_alloc_compressor(level);
  if (!cache.by_level[level]) throw std::runtime_error("libdeflate: out of memory");
  return cache.by_level[level];
}

libdeflate_decompressor* decompressor() {
  struct Holder {
    libdeflate_decompressor* d = libdeflate_alloc_decompressor();
    ~Holder() { libdeflate_free_decompressor(d); }
  };
  thread_local Holder holder;
  if (!holder.d) throw std::runtime_error("libdeflate: out of memory");
  return holder.d;
}

}  // namespace

void zlib_compress(const uint8_t* data, std::size_t size, int level, std::vector<uint8_t>* out) {
  libdeflate_compressor* c = compressor_for(level);
  out->resize(libdeflate_zlib_compress_bound(c, size));
  const std::size_t written = libdeflate_zlib_compress(c, data, size, out->data(), out->size());
  if (written == 0) throw std::runtime_error("zlib compress failed");
  out->resize(written);
}

std::vector<uint8_t> zlib_compress(const uint8_t* data, std::size_t size, int level) {
  std::vector<uint8_t> out;
  zlib_compress(data, size, level, &out);
  return out;
}

void zlib_decompress(const uint8_t* data, std::size_t size, uint8_t* out, std::size_t expected_size) {
  std::size_t produced = 0;
  const libdeflate_result status = libdeflate_zlib_decompress(decompressor(), data, size, out, expected_size, &produced);
  if (status == LIBDEFLATE_INSUFFICIENT_SPACE) {
    throw InvalidInput("zlib data inflates to more than the expected " + std::to_string(expected_size) + " bytes");
  }
  if (status != LIBDEFLATE_SUCCESS) {
    throw InvalidInput("zlib data of " + std::to_string(size) + " bytes is corrupt or truncated");
  }
  if (produced != expected_size) {
    throw InvalidInput("zlib data inflates to " + std::to_string(produced) + " bytes, expected " +
                       std::to_string(expected_size));
  }
}

void decode_uint16_image(const bot_core::image_t& image, bool zipped, cv::Mat* out) {
  require_dimensions(image, 2);
  const std::size_t raw_size = static_cast<std::size_t>(image.row_stride) * image.height;
  out->create(image.height, image.width, CV_16UC1);
  const bool packed = image.row_stride == image.width * 2;
  if (zipped) {
    if (packed) {
      zlib_decompress(image.data.data(), image.data.size(), out->data, raw_size);
      return;
    }
    std::vector<uint8_t> raw(raw_size);
    zlib_decompress(image.data.data(), image.data.size(), raw.data(), raw_size);
    for (int r = 0; r < image.height; ++r) {
      std::memcpy(out->ptr(r), raw.data() + static_cast<std::size_t>(r) * image.row_stride, image.width * 2);
    }
    return;
  }
  require_size(image.data.size(), raw_size, "data (uncompressed 16-bit image)");
  for (int r = 0; r < image.height; ++r) {
    std::memcpy(out->ptr(r), image.data.data() + static_cast<std::size_t>(r) * image.row_stride, image.width * 2);
  }
}

cv::Mat decode_uint16_image(const bot_core::image_t& image, bool zipped) {
  cv::Mat out;
  decode_uint16_image(image, zipped, &out);
  return out;
}

void encode_uint16_image(const cv::Mat& image16, int64_t utime, bool zipped, bot_core::image_t* out, int level) {
  if (image16.type() != CV_16UC1) throw std::invalid_argument("encode_uint16_image: need CV_16UC1");
  cv::Mat packed = image16.isContinuous() ? image16 : image16.clone();
  out->utime = utime;
  out->width = packed.cols;
  out->height = packed.rows;
  out->row_stride = packed.cols * 2;
  out->pixelformat = bot_core::image_t::PIXEL_FORMAT_LE_GRAY16;
  const std::size_t raw_size = static_cast<std::size_t>(out->row_stride) * packed.rows;
  if (zipped) {
    zlib_compress(packed.data, raw_size, level, &out->data);
  } else {
    out->data.assign(packed.data, packed.data + raw_size);
  }
  out->size = static_cast<int32_t>(out->data.size());
  out->nmetadata = 0;
  out->metadata.clear();
}

bot_core::image_t encode_uint16_image(const cv::Mat& image16, int64_t utime, bool zipped) {
  bot_core::image_t out;
  encode_uint16_image(image16, utime, zipped, &out);
  return out;
}

cv::Mat decode_gray_image(const bot_core::image_t& image) {
  if (image.pixelformat == bot_core::image_t::PIXEL_FORMAT_MJPEG) {
    require_size(image.data.size(), static_cast<std::size_t>(std::max(0, image.size)), "data");
    cv::Mat decoded = cv::imdecode(image.data, cv::IMREAD_GRAYSCALE);
    if (decoded.empty()) throw InvalidInput("MJPEG data does not decode");
    if (decoded.cols != image.width || decoded.rows != image.height) {
      throw InvalidInput("MJPEG data decodes to " + std::to_string(decoded.cols) + " x " +
                         std::to_string(decoded.rows) + ", the header says " + std::to_string(image.width) +
                         " x " + std::to_string(image.height));
    }
    return decoded;
  }
  if (image.pixelformat != bot_core::image_t::PIXEL_FORMAT_GRAY) {
    throw InvalidInput("pixelformat " + std::to_string(image.pixelformat) + " is not GRAY or MJPEG");
  }
  require_dimensions(image, 1);
  require_size(image.data.size(), static_cast<std::size_t>(image.row_stride) * image.height,
               "data (raw gray image)");
  cv::Mat out(image.height, image.width, CV_8UC1);
  for (int r = 0; r < image.height; ++r) {
    std::memcpy(out.ptr(r), image.data.data() + static_cast<std::size_t>(r) * image.row_stride, image.width);
  }
  return out;
}

namespace {

// An 8-bit image_t of the matrix's size (row_stride = width) whose data the caller fills.
bot_core::image_t gray_header(const cv::Mat& gray, int64_t utime, int32_t pixelformat, const char* caller) {
  if (gray.type() != CV_8UC1) throw std::invalid_argument(std::string(caller) + ": need CV_8UC1");
  bot_core::image_t out;
  out.utime = utime;
  out.width = gray.cols;
  out.height = gray.rows;
  out.row_stride = gray.cols;
  out.pixelformat = pixelformat;
  out.nmetadata = 0;
  return out;
}

}  // namespace

bot_core::image_t encode_gray_image(const cv::Mat& gray, int64_t utime) {
  bot_core::image_t out = gray_header(gray, utime, bot_core::image_t::PIXEL_FORMAT_GRAY, "encode_gray_image");
  const cv::Mat packed = gray.isContinuous() ? gray : gray.clone();
  out.data.assign(packed.data, packed.data + packed.total());
  out.size = static_cast<int32_t>(out.data.size());
  return out;
}

bot_core::image_t encode_jpeg_image(const cv::Mat& gray, int64_t utime, int quality) {
  bot_core::image_t out = gray_header(gray, utime, bot_core::image_t::PIXEL_FORMAT_MJPEG, "encode_jpeg_image");
  if (quality < 1 || quality > 100) throw std::invalid_argument("encode_jpeg_image: quality outside 1..100");
  if (!cv::imencode(".jpg", gray, out.data, {cv::IMWRITE_JPEG_QUALITY, quality})) {
    throw std::runtime_error("encode_jpeg_image: OpenCV has no JPEG encoder");
  }
  out.size = static_cast<int32_t>(out.data.size());
  return out;
}

const bot_core::image_t* find_image(const bot_core::images_t& images, int16_t type) {
  require_size(images.image_types.size(), static_cast<std::size_t>(std::max(0, images.n_images)),
               "image_types");
  require_size(images.images.size(), static_cast<std::size_t>(std::max(0, images.n_images)), "images");
  for (std::size_t i = 0; i < images.images.size(); ++i) {
    if (images.image_types[i] == type) return &images.images[i];
  }
  return nullptr;
}

}  // namespace foothold
