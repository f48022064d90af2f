#include "foothold/terrain_segmentation/render.hpp"

#include <opencv2/imgproc.hpp>

#include <zlib.h>

#include <algorithm>
#include <cstdint>
#include <fstream>
#include <stdexcept>

namespace foothold::terrain_segmentation {
namespace {

cv::Scalar region_colour(int id) {
  // Golden-angle hues: neighbouring ids get clearly different colours.
  cv::Mat hsv(1, 1, CV_8UC3, cv::Scalar((id * 47) % 180, 200, 255));
  cv::Mat bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  const cv::Vec3b c = bgr.at<cv::Vec3b>(0, 0);
  return cv::Scalar(c[0], c[1], c[2]);
}

}  // namespace

cv::Mat render_top_view(const SegmentationResult& result, int max_side_px) {
  if (result.points_A.empty()) return cv::Mat(64, 64, CV_8UC3, cv::Scalar(0, 0, 0));
  Eigen::Vector2f lo = result.points_A.front().head<2>(), hi = lo;
  for (const Eigen::Vector3f& p : result.points_A) {
    lo = lo.cwiseMin(p.head<2>());
    hi = hi.cwiseMax(p.head<2>());
  }
  const float margin_m = 0.05f;
  lo -= Eigen::Vector2f::Constant(margin_m);
  hi += Eigen::Vector2f::Constant(margin_m);
  const float pixel_m = std::max(hi.x() - lo.x(), hi.y() - lo.y()) / static_cast<float>(max_side_px);
  const int cols = static_cast<int>((hi.x() - lo.x()) / pixel_m) + 1;
  const int rows = static_cast<int>((hi.y() - lo.y()) / pixel_m) + 1;
  cv::Mat image(rows, cols, CV_8UC3, cv::Scalar(24, 24, 24));
  // Image rows grow downward; world y grows upward in the picture.
  auto pixel = [&](const Eigen::Vector3f& p_A) {
    return cv::Point(static_cast<int>((p_A.x() - lo.x()) / pixel_m), static_cast<int>((hi.y() - p_A.y()) / pixel_m));
  };
  for (std::size_t i = 0; i < result.points_A.size(); ++i) {
    const int label = result.labels[i];
    const cv::Scalar colour = label >= 0 ? region_colour(label)
                              : label == kLabelGround ? cv::Scalar(70, 70, 70)
                                                      : cv::Scalar(150, 150, 150);
    cv::circle(image, pixel(result.points_A[i]), 1, colour, cv::FILLED);
  }
  auto draw = [&](const Polygon3& polygon_C, const cv::Scalar& colour, int thickness) {
    std::vector<cv::Point> polyline;
    for (const Eigen::Vector3f& p : polygon_C) polyline.push_back(pixel(result.R_AC * p));
    if (polyline.size() >= 2) cv::polylines(image, polyline, true, colour, thickness, cv::LINE_AA);
  };
  for (const PlanarRegion& region : result.regions) {
    const cv::Scalar colour = region.is_ground ? cv::Scalar(120, 120, 120) : region_colour(region.id);
    draw(region.hull, cv::Scalar(255, 255, 255), 1);
    draw(region.rectangle, cv::Scalar(0, 220, 255), 1);
    if (region.rectangle.size() == 4) {
      cv::line(image, pixel(result.R_AC * region.rectangle[0]), pixel(result.R_AC * region.rectangle[1]),
               cv::Scalar(0, 220, 255), 3, cv::LINE_AA);
    }
    for (const Polygon3& piece : region.convex_pieces) draw(piece, colour, 2);
    const cv::Point at = pixel(result.R_AC * region.rectangle_center);
    cv::putText(image, std::to_string(region.id), at, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
  }
  return image;
}

namespace {

// PNG by hand (zlib does the compression): OpenCV's imgcodecs would load about 120 shared
// libraries into the one-shot, several times the cost of the segmentation itself.
void append_chunk(std::string* png, const char type[4], const std::string& data) {
  auto append_u32 = [png](uint32_t v) {
    const char bytes[4] = {static_cast<char>(v >> 24), static_cast<char>(v >> 16), static_cast<char>(v >> 8),
                           static_cast<char>(v)};
    png->append(bytes, 4);
  };
  append_u32(static_cast<uint32_t>(data.size()));
  const std::string typed = std::string(type, 4) + data;
  png->append(typed);
  append_u32(static_cast<uint32_t>(
      crc32(0L, reinterpret_cast<const Bytef*>(typed.data()), static_cast<uInt>(typed.size()))));
}

std::string encode_png(const cv::Mat& bgr) {
  // Rows of RGB, each behind filter byte 0 (none).
  std::string raw;
  raw.reserve(static_cast<std::size_t>(bgr.rows) * (3 * bgr.cols + 1));
  for (int r = 0; r < bgr.rows; ++r) {
    raw.push_back(0);
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(r);
    for (int c = 0; c < bgr.cols; ++c) {
      raw.push_back(static_cast<char>(row[c][2]));
      raw.push_back(static_cast<char>(row[c][1]));
      raw.push_back(static_cast<char>(row[c][0]));
    }
  }
  uLongf packed_size = compressBound(static_cast<uLong>(raw.size()));
  std::string packed(packed_size, '\0');
  if (compress2(reinterpret_cast<Bytef*>(packed.data()), &packed_size, reinterpret_cast<const Bytef*>(raw.data()),
                static_cast<uLong>(raw.size()), 6) != Z_OK) {
    throw std::runtime_error("zlib failed");
  }
  packed.resize(packed_size);
  std::string header(13, '\0');
  const uint32_t size[2] = {static_cast<uint32_t>(bgr.cols), static_cast<uint32_t>(bgr.rows)};
  for (int i = 0; i < 2; ++i) {
    for (int b = 0; b < 4; ++b) header[4 * i + b] = static_cast<char>(size[i] >> (24 - 8 * b));
  }
  header[8] = 8;  // bits per channel
  header[9] = 2;  // RGB
  std::string png = "\x89PNG\r\n\x1a\n";
  append_chunk(&png, "IHDR", header);
  append_chunk(&png, "IDAT", packed);
  append_chunk(&png, "IEND", "");
  return png;
}

}  // namespace

void write_render(const std::string& path, const SegmentationResult& result) {
  const std::string extension = path.size() >= 4 ? path.substr(path.size() - 4) : "";
  if (extension != ".png" && extension != ".PNG") throw std::runtime_error(path + ": the render is written as PNG (.png)");
  const std::string png = encode_png(render_top_view(result));
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(png.data(), static_cast<std::streamsize>(png.size()));
  out.close();
  if (!out) throw std::runtime_error(path + ": cannot write the image");
}

}  // namespace foothold::terrain_segmentation
