#include "foothold/fusion/frames_io.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <foothold/common/config.hpp>

namespace foothold::fusion {
namespace {

double positive_number(const Config& config, const std::string& key) {
  const double value = config.get<double>(key);
  if (!(std::isfinite(value) && value > 0.0)) config.fail(key, "expected a positive number");
  return value;
}

}  // namespace

PinholeCamera read_camera_yaml(const std::string& path) {
  try {
    const Config config = Config::load(path);
    PinholeCamera camera;
    camera.width = static_cast<int>(positive_number(config, "width"));
    camera.height = static_cast<int>(positive_number(config, "height"));
    camera.fx = positive_number(config, "fx_px");
    camera.fy = positive_number(config, "fy_px");
    camera.cx = config.get<double>("cx_px");
    camera.cy = config.get<double>("cy_px");
    camera.baseline_m = positive_number(config, "baseline_m");
    if (!camera.valid()) throw std::runtime_error(path + ": invalid camera model");
    return camera;
  } catch (const ConfigError& e) {
    throw std::runtime_error(e.what());
  }
}

std::vector<FrameRecord> read_frames_txt(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot read");
  const std::filesystem::path folder = std::filesystem::path(path).parent_path();
  std::vector<FrameRecord> frames;
  std::string line;
  for (int line_number = 1; std::getline(in, line); ++line_number) {
    std::istringstream fields(line);
    std::string image;
    if (!(fields >> image) || image[0] == '#') continue;
    FrameRecord frame;
    const std::filesystem::path image_path(image);
    frame.image_path = (image_path.is_absolute() ? image_path : folder / image_path).string();
    static const char* const kFields[7] = {"x", "y", "z", "qw", "qx", "qy", "qz"};
    const std::string where = path + ":" + std::to_string(line_number) + ": ";
    double v[7];
    int count = 0;
    std::string token;
    while (frame.problem.empty() && count < 7 && fields >> token) {
      char* end = nullptr;
      v[count] = std::strtod(token.c_str(), &end);
      if (end == token.c_str() || *end != '\0') frame.problem = where + kFields[count] + " is not a number: '" + token + "'";
      ++count;
    }
    if (!frame.problem.empty()) {
    } else if (count < 7) {
      frame.problem = where + "expected 7 pose numbers (x y z qw qx qy qz), got " + std::to_string(count);
    } else if (fields >> token) {
      frame.problem = where + "unexpected '" + token + "' after the pose";
    } else {
      bool finite = true;
      for (double x : v) finite = finite && std::isfinite(x);
      const Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
      if (!finite) {
        frame.problem = where + "pose is not finite";
      } else if (std::abs(q.norm() - 1.0) > 1e-3) {
        frame.problem = where + "quaternion norm " + std::to_string(q.norm()) + " is not 1";
      } else {
        Eigen::Isometry3d X_WC = Eigen::Isometry3d::Identity();
        X_WC.linear() = q.normalized().toRotationMatrix();
        X_WC.translation() = Eigen::Vector3d(v[0], v[1], v[2]);
        frame.X_WC = X_WC;
      }
    }
    frames.push_back(std::move(frame));
  }
  return frames;
}

}  // namespace foothold::fusion
