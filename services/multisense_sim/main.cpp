// multisense-sim: the simulated MultiSense SL on a terrain course.
//
// One-shot modes (other tools call them with exactly these flags):
//   --terrain F --sweep-at X,Y,YAW_DEG --output sweep.pcd [--truth truth.json] [--seed N]
//   --terrain F --sweep-at X,Y,YAW_DEG --log raw.lcmlog [--seed N]
//   --terrain F --stereo-walk X,Y,YAW_DEG --frames N [--step M] --output-dir D [--seed N]
//   --terrain F --render course.png
// Without them: the LCM service (SCAN, PRE_SPINDLE_TO_POST_SPINDLE, MULTISENSE_STATE, CAMERA,
// SIM_TRUTH_*), following POSE_BODY and obeying MULTISENSE_COMMAND.
#include <bot_core/images_t.hpp>
#include <bot_core/joint_state_t.hpp>
#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <foothold/planar_region_list_t.hpp>
#include <foothold/scan_labels_t.hpp>
#include <multisense/command_t.hpp>

#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cmath>
#include <deque>
#include <filesystem>
#include <fstream>
#include <iomanip>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/eventlog.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/image_codec.hpp"
#include "foothold/common/terrain_render.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/common/time.hpp"
#include "foothold/common/validate.hpp"
#include "foothold/multisense_sim/lidar.hpp"
#include "foothold/multisense_sim/stereo.hpp"
#include "foothold/multisense_sim/truth.hpp"

namespace fm = foothold::multisense_sim;
namespace ft = foothold::terrain;
using foothold::InvalidInput;

namespace {

constexpr char kUsage[] =
    "usage: multisense-sim --terrain COURSE.yaml [--config multisense_sim.yaml] [--seed N]\n"
    "         [--sweep-at X,Y,YAW_DEG (--output sweep.pcd [--truth truth.json] | --log raw.lcmlog)]\n"
    "         [--stereo-walk X,Y,YAW_DEG --frames N [--step M] --output-dir DIR]\n"
    "         [--render course.png]\n"
    "With no one-shot option it runs as the LCM service.";

// Logs and one-shot outputs start at a fixed time so that runs with one seed are identical.
constexpr int64_t kOneShotUtime0 = 1'700'000'000'000'000;
constexpr double kDegToRad = M_PI / 180.0;

bot_core::rigid_transform_t spindle_transform(int64_t utime, double angle_rad) {
  bot_core::rigid_transform_t t;
  t.utime = utime;
  t.trans[0] = t.trans[1] = t.trans[2] = 0.0;
  t.quat[0] = std::cos(angle_rad / 2);
  t.quat[1] = t.quat[2] = 0.0;
  t.quat[3] = std::sin(angle_rad / 2);
  return t;
}

void to_messages(const fm::ScanLine& line, bot_core::planar_lidar_t* scan,
                 foothold::scan_labels_t* labels) {
  scan->utime = line.utime;
  scan->nranges = static_cast<int32_t>(line.ranges.size());
  scan->ranges = line.ranges;
  scan->nintensities = static_cast<int32_t>(line.intensities.size());
  scan->intensities = line.intensities;
  scan->rad0 = static_cast<float>(line.rad0);
  scan->radstep = static_cast<float>(line.radstep);
  labels->utime = line.utime;
  labels->nranges = static_cast<int32_t>(line.labels.size());
  labels->labels = line.labels;
}

foothold::planar_region_list_t to_region_list(const std::vector<fm::TruthSurface>& surfaces,
                                              const Eigen::Isometry3d& X_WS, int64_t utime) {
  foothold::planar_region_list_t list;
  list.utime = utime;
  list.cloud_utime = utime;
  list.request_id = 0;
  list.stance_frame = foothold::to_position_3d(X_WS);
  for (const fm::TruthSurface& s : surfaces) {
    foothold::planar_region_t r;
    r.id = s.id;
    for (int k = 0; k < 3; ++k) r.normal[k] = s.plane[k];
    r.offset = s.plane[3];
    r.num_points = 0;
    r.rms_m = 0.0f;
    for (const Eigen::Vector3d& p : s.hull) r.hull.push_back({float(p.x()), float(p.y()), float(p.z())});
    r.n_hull = static_cast<int32_t>(r.hull.size());
    const fm::SurfaceRectangle rect = fm::min_area_rectangle(s, X_WS.linear().col(0));
    for (int c = 0; c < 4; ++c) {
      for (int k = 0; k < 3; ++k) r.rectangle[c][k] = static_cast<float>(rect.corners[c][k]);
    }
    r.rectangle_frame = foothold::to_position_3d(rect.X_WR);
    r.rectangle_size[0] = static_cast<float>(rect.size_x_m);
    r.rectangle_size[1] = static_cast<float>(rect.size_y_m);
    r.n_outline = 0;
    r.n_convex_pieces = 0;
    list.regions.push_back(std::move(r));
  }
  list.n_regions = static_cast<int32_t>(list.regions.size());
  return list;
}

// Fills CAMERA (LEFT, as JPEG unless the quality is 0, + DISPARITY_ZIPPED) and SIM_TRUTH_DEPTH
// (DEPTH_MM_ZIPPED), reusing the messages' buffers from frame to frame.
void fill_camera_messages(const fm::StereoFrame& frame, int64_t utime, int left_jpeg_quality,
                          bot_core::images_t* camera, bot_core::images_t* depth) {
  camera->utime = utime;
  camera->n_images = 2;
  camera->image_types = {bot_core::images_t::LEFT, bot_core::images_t::DISPARITY_ZIPPED};
  camera->images.resize(2);
  camera->images[0] = left_jpeg_quality > 0 ? foothold::encode_jpeg_image(frame.left, utime, left_jpeg_quality)
                                             : foothold::encode_gray_image(frame.left, utime);
  foothold::encode_uint16_image(frame.disparity, utime, true, &camera->images[1]);
  depth->utime = utime;
  depth->n_images = 1;
  depth->image_types = {bot_core::images_t::DEPTH_MM_ZIPPED};
  depth->images.resize(1);
  foothold::encode_uint16_image(frame.depth_mm, utime, true, &depth->images[0]);
}

struct Stance {
  double x, y, yaw_rad;
};

Stance parse_stance(const foothold::Args& args, const std::string& option) {
  const std::vector<double> v = args.get_doubles(option, 3);
  for (double x : v) {
    if (!std::isfinite(x) || std::abs(x) > 1e4) {
      throw InvalidInput(option + ": X,Y,YAW_DEG must be finite and within 10 km");
    }
  }
  return {v[0], v[1], v[2] * kDegToRad};
}

// ---------------------------------------------------------------------------------------
// One-shot modes

int run_sweep(const ft::World& world, const fm::SimOptions& options, const foothold::Args& args,
              uint64_t seed) {
  const Stance st = parse_stance(args, "--sweep-at");
  const Eigen::Isometry3d X_WS = fm::stance_on_course(world, options.robot, st.x, st.y, st.yaw_rad);
  const Eigen::Isometry3d X_WP = fm::pelvis_from_stance(options.robot, X_WS);
  const std::vector<fm::ScanLine> sweep = fm::simulate_sweep(world, options, X_WP, kOneShotUtime0, seed);

  if (args.has("--output")) {
    foothold::PointCloud cloud;
    cloud.utime = sweep.back().utime;
    cloud.frame_id = "local";
    cloud.add_channel("intensity");
    cloud.add_channel("label");
    for (const fm::ScanLine& line : sweep) {
      for (std::size_t i = 0; i < line.ranges.size(); ++i) {
        if (line.labels[i] == fm::kNone) continue;
        cloud.push_back(line.points_W[i], {line.intensities[i], static_cast<float>(line.labels[i])});
      }
    }
    foothold::write_pcd(*args.get("--output"), cloud);
    foothold::log::info("wrote ", cloud.size(), " points of ", sweep.size(), " scan lines to ",
                        *args.get("--output"));
  }
  if (args.has("--truth")) {
    std::vector<fm::TruthSurface> surfaces = fm::walkable_surfaces(world, options.walkable_slope_deg);
    fm::count_returns(sweep, &surfaces);
    std::ofstream out(*args.get("--truth"));
    if (!out) throw std::runtime_error(*args.get("--truth") + ": cannot write");
    out << fm::truth_json(surfaces, options.truth_min_points);
  }
  if (args.has("--log")) {
    struct Event {
      int64_t utime;
      int order;  // keeps a line's start transform before its pose, scan and labels
      std::string channel;
      std::vector<uint8_t> bytes;
    };
    std::vector<Event> events;
    auto add = [&](int64_t utime, int order, const std::string& channel, const auto& msg) {
      Event e{utime, order, channel, std::vector<uint8_t>(static_cast<std::size_t>(msg.getEncodedSize()))};
      msg.encode(e.bytes.data(), 0, static_cast<int>(e.bytes.size()));
      events.push_back(std::move(e));
    };
    for (const fm::ScanLine& line : sweep) {
      bot_core::planar_lidar_t scan;
      foothold::scan_labels_t labels;
      to_messages(line, &scan, &labels);
      add(line.utime_start, 0, "PRE_SPINDLE_TO_POST_SPINDLE", spindle_transform(line.utime_start, line.spindle_start_rad));
      add(line.utime, 2, "PRE_SPINDLE_TO_POST_SPINDLE", spindle_transform(line.utime, line.spindle_end_rad));
      add(line.utime, 3, "SCAN", scan);
      add(line.utime, 4, "SIM_TRUTH_SCAN_LABELS", labels);
    }
    // The state estimator's body pose at 100 Hz over the whole sweep, standing still.
    for (int64_t t = kOneShotUtime0; t <= sweep.back().utime + 10'000; t += 10'000) {
      add(t, 1, "POSE_BODY", foothold::to_pose(X_WP, t));
    }
    std::stable_sort(events.begin(), events.end(), [](const Event& a, const Event& b) {
      return a.utime != b.utime ? a.utime < b.utime : a.order < b.order;
    });
    foothold::LogWriter writer(*args.get("--log"));
    for (const Event& e : events) writer.write_raw(e.channel, e.utime, e.bytes.data(), e.bytes.size());
    foothold::log::info("wrote ", events.size(), " events (", sweep.size(), " scan lines) to ", *args.get("--log"));
  }
  return 0;
}

void write_png(const std::string& path, const cv::Mat& image) {
  if (!cv::imwrite(path, image)) throw std::runtime_error(path + ": cannot write PNG");
}

int run_stereo_walk(const ft::World& world, const fm::SimOptions& options, const foothold::Args& args,
                    uint64_t seed) {
  const Stance st = parse_stance(args, "--stereo-walk");
  const int frames = args.get_int("--frames", 0);
  const double step_m = args.get_double("--step", 0.05);
  if (frames < 1 || frames > 100000) throw InvalidInput("--frames: must be in [1, 100000]");
  if (!std::isfinite(step_m) || std::abs(step_m) > 10.0) throw InvalidInput("--step: must be finite, |M| <= 10 m");
  const std::string dir = args.get("--output-dir", "");
  if (dir.empty()) throw InvalidInput("--stereo-walk needs --output-dir");
  std::filesystem::create_directories(dir);

  fm::StereoSimulator stereo(world, options.stereo, seed);
  fm::StereoFrame frame;
  std::ofstream index(dir + "/frames.txt");
  if (!index) throw std::runtime_error(dir + "/frames.txt: cannot write");
  index << std::setprecision(9);
  for (int k = 0; k < frames; ++k) {
    const double x = st.x + k * step_m * std::cos(st.yaw_rad);
    const double y = st.y + k * step_m * std::sin(st.yaw_rad);
    const Eigen::Isometry3d X_WS = fm::stance_on_course(world, options.robot, x, y, st.yaw_rad);
    const Eigen::Isometry3d X_WC =
        fm::left_camera_from_pelvis(options.robot, fm::pelvis_from_stance(options.robot, X_WS));
    stereo.render(X_WC, &frame);
    char name[64];
    std::snprintf(name, sizeof(name), "%04d.png", k);
    write_png(dir + "/disparity_" + name, frame.disparity);
    write_png(dir + "/depth_" + name, frame.depth_mm);
    write_png(dir + "/left_" + name, frame.left);
    const Eigen::Quaterniond q(X_WC.linear());
    const Eigen::Vector3d t = X_WC.translation();
    index << "disparity_" << name << ' ' << t.x() << ' ' << t.y() << ' ' << t.z() << ' ' << q.w() << ' '
          << q.x() << ' ' << q.y() << ' ' << q.z() << '\n';
  }
  const fm::StereoOptions& s = options.stereo;
  std::ofstream cam(dir + "/camera.yaml");
  cam << std::setprecision(9)
      << "# Left camera of the simulated MultiSense SL: pinhole, z forward, x right, y down.\n"
      << "# disparity_*.png: uint16, 1/16 px, 0 = no match; depth_*.png: uint16 mm along z, 0 = none;\n"
      << "# frames.txt: disparity file, then the left camera pose in world: x y z qw qx qy qz.\n"
      << "width: " << s.width << "\nheight: " << s.height << "\nfx_px: " << s.fx_px << "\nfy_px: " << s.fy_px
      << "\ncx_px: " << s.cx_px << "\ncy_px: " << s.cy_px << "\nbaseline_m: " << s.baseline_m
      << "\ndisparity_scale: 16\ndepth_scale_mm: 1\nmin_disparity_px: " << s.min_disparity_px
      << "\nmax_disparity_px: " << s.max_disparity_px << "\n";
  foothold::log::info("wrote ", frames, " stereo frames to ", dir);
  return 0;
}

// ---------------------------------------------------------------------------------------
// LCM service

class MultisenseService {
 public:
  MultisenseService(const ft::World& world, const fm::SimOptions& options, uint64_t seed)
      : world_(world),
        options_(options),
        lidar_(world, options.robot, options.lidar, seed),
        stereo_(world, options.stereo, seed + 1),
        rpm_(options.lidar.spindle_rpm),
        camera_rate_hz_(options.stereo.rate_hz),
        surfaces_(fm::walkable_surfaces(world, options.walkable_slope_deg)) {
    const ft::Course& c = world.course();
    X_WS_default_ = fm::stance_on_course(world, options.robot, c.start_x, c.start_y, c.start_yaw_rad);
    node_.subscribe<bot_core::pose_t>(
        "POSE_BODY", [this](const bot_core::pose_t& msg, const foothold::Received&) { on_pose(msg); });
    node_.subscribe<multisense::command_t>(
        "MULTISENSE_COMMAND",
        [this](const multisense::command_t& msg, const foothold::Received&) { on_command(msg); });
    node_.every(0.005, [this] { on_tick(); });
    node_.every(1.0, [this] { publish_regions(); });
  }

  int run() {
    foothold::log::info("simulating the MultiSense on '", world_.course().name, "' at ", rpm_, " rpm, camera ",
                        camera_rate_hz_, " Hz");
    return node_.run();
  }

 private:
  void on_pose(const bot_core::pose_t& msg) {
    foothold::require_finite(msg.pos, 3, "pos");
    foothold::require_unit_quaternion(msg.orientation, "orientation");
    if (!poses_.empty() && msg.utime < poses_.back().first - 1'000'000) {
      // The robot side restarted (or a log was rewound): start the history afresh.
      foothold::log::warn("POSE_BODY: time went back ", (poses_.back().first - msg.utime) / 1e6,
                          " s; pose history cleared");
      poses_.clear();
      pose_guard_.reset();
    }
    pose_guard_.check(msg.utime, msg.utime);
    poses_.emplace_back(msg.utime, foothold::to_isometry(msg));
    while (poses_.size() > 400) poses_.pop_front();
  }

  void on_command(const multisense::command_t& msg) {
    foothold::require_in_range(msg.rpm, -60.0, 60.0, "rpm");
    rpm_ = msg.rpm;
    if (std::isfinite(msg.fps) && msg.fps > 0.0f) {
      foothold::require_in_range(msg.fps, 0.1, 60.0, "fps");
      camera_rate_hz_ = msg.fps;
    }
    foothold::log::info("MULTISENSE_COMMAND: spindle ", rpm_, " rpm, camera ", camera_rate_hz_, " Hz");
  }

  // Pelvis at utime: interpolated in the POSE_BODY history, held beyond its ends; the
  // course start before any pose arrived.
  Eigen::Isometry3d pelvis_at(int64_t utime) const {
    if (poses_.empty()) return fm::pelvis_from_stance(options_.robot, X_WS_default_);
    if (utime <= poses_.front().first) return poses_.front().second;
    if (utime >= poses_.back().first) return poses_.back().second;
    const auto next = std::lower_bound(poses_.begin(), poses_.end(), utime,
                                       [](const auto& p, int64_t t) { return p.first < t; });
    const auto prev = std::prev(next);
    const double f = double(utime - prev->first) / double(next->first - prev->first);
    return foothold::interpolate(prev->second, next->second, f);
  }

  void on_tick() {
    const int64_t now = foothold::now_utime();
    const int64_t line_period = static_cast<int64_t>(std::llround(1e6 / options_.lidar.line_rate_hz));
    if (next_line_utime_ == 0 || now - next_line_utime_ > 1'000'000) {
      // Start (or, after a stall of over a second, restart) the schedule instead of bursting.
      next_line_utime_ = now + line_period;
      last_line_utime_ = now;
      next_frame_utime_ = now;
    }
    while (next_line_utime_ <= now) {
      publish_line(next_line_utime_, next_line_utime_ - last_line_utime_);
      last_line_utime_ = next_line_utime_;
      next_line_utime_ += line_period;
    }
    if (next_frame_utime_ <= now) {
      publish_frame(now);
      next_frame_utime_ += static_cast<int64_t>(std::llround(1e6 / camera_rate_hz_));
      if (next_frame_utime_ <= now) next_frame_utime_ = now + 1;  // slower than real time: skip
    }
  }

  void publish_line(int64_t utime_end, int64_t since_last_us) {
    const double rate_rad_s = rpm_ * 2.0 * M_PI / 60.0;
    spindle_rad_ = foothold::wrap_angle(spindle_rad_ + rate_rad_s * since_last_us * 1e-6);
    const int64_t utime_start =
        utime_end - static_cast<int64_t>(std::llround(options_.lidar.line_duration_s() * 1e6));
    lidar_.simulate_line(utime_end, spindle_rad_, rate_rad_s, pelvis_at(utime_start), pelvis_at(utime_end),
                         &line_);
    to_messages(line_, &scan_msg_, &labels_msg_);
    node_.publish("PRE_SPINDLE_TO_POST_SPINDLE", spindle_transform(line_.utime_start, line_.spindle_start_rad));
    node_.publish("PRE_SPINDLE_TO_POST_SPINDLE", spindle_transform(line_.utime, line_.spindle_end_rad));
    node_.publish("SCAN", scan_msg_);
    node_.publish("SIM_TRUTH_SCAN_LABELS", labels_msg_);
    bot_core::joint_state_t state;
    state.utime = utime_end;
    state.num_joints = 1;
    state.joint_name = {"hokuyo_joint"};
    state.joint_position = {static_cast<float>(spindle_rad_)};
    state.joint_velocity = {static_cast<float>(rate_rad_s)};
    state.joint_effort = {0.0f};
    node_.publish("MULTISENSE_STATE", state);
  }

  void publish_frame(int64_t utime) {
    const Eigen::Isometry3d X_WC = fm::left_camera_from_pelvis(options_.robot, pelvis_at(utime));
    stereo_.render(X_WC, &frame_);
    fill_camera_messages(frame_, utime, options_.stereo.left_jpeg_quality, &camera_msg_, &depth_msg_);
    node_.publish("CAMERA", camera_msg_);
    node_.publish("SIM_TRUTH_DEPTH", depth_msg_);
  }

  void publish_regions() {
    const int64_t now = foothold::now_utime();
    Eigen::Isometry3d X_WS = pelvis_at(now);
    X_WS.translation().z() -= options_.robot.pelvis_height_m;
    X_WS.linear() = Eigen::AngleAxisd(foothold::yaw_of(X_WS.linear()), Eigen::Vector3d::UnitZ()).toRotationMatrix();
    node_.publish("SIM_TRUTH_REGIONS", to_region_list(surfaces_, X_WS, now));
  }

  const ft::World& world_;
  fm::SimOptions options_;
  foothold::LcmNode node_;
  fm::LidarSimulator lidar_;
  fm::StereoSimulator stereo_;
  double rpm_;
  double camera_rate_hz_;
  std::vector<fm::TruthSurface> surfaces_;
  Eigen::Isometry3d X_WS_default_;
  std::deque<std::pair<int64_t, Eigen::Isometry3d>> poses_;
  foothold::UtimeGuard pose_guard_;
  double spindle_rad_ = 0.0;
  int64_t next_line_utime_ = 0, last_line_utime_ = 0, next_frame_utime_ = 0;
  fm::ScanLine line_;
  fm::StereoFrame frame_;
  bot_core::planar_lidar_t scan_msg_;
  foothold::scan_labels_t labels_msg_;
  bot_core::images_t camera_msg_, depth_msg_;
};

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("multisense-sim");
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv,
      {"--terrain", "--config", "--seed", "--sweep-at", "--output", "--truth", "--log", "--stereo-walk",
       "--frames", "--step", "--output-dir", "--render"},
      {}, kUsage);
  try {
    const std::string course_path = args.get("--terrain", "");
    if (course_path.empty()) throw InvalidInput("--terrain COURSE.yaml is required");
    const ft::World world(ft::load_course(course_path));
    const std::string config_path = args.get("--config", foothold::config_path("multisense_sim.yaml"));
    const fm::SimOptions options = fm::SimOptions::from_config(foothold::Config::load(config_path));
    const int seed_arg = args.get_int("--seed", 1);
    if (seed_arg < 0) throw InvalidInput("--seed: must be >= 0");
    const uint64_t seed = static_cast<uint64_t>(seed_arg);

    if (args.has("--render")) {
      write_png(*args.get("--render"), foothold::terrain::render_top_view(world).image);
      foothold::log::info("rendered '", world.course().name, "' to ", *args.get("--render"));
      return 0;
    }
    if (args.has("--sweep-at")) {
      if (!args.has("--output") && !args.has("--log")) throw InvalidInput("--sweep-at needs --output or --log");
      return run_sweep(world, options, args, seed);
    }
    if (args.has("--stereo-walk")) return run_stereo_walk(world, options, args, seed);
    for (const char* one_shot_only : {"--output", "--truth", "--log", "--frames", "--step", "--output-dir"}) {
      if (args.has(one_shot_only)) {
        throw InvalidInput(std::string(one_shot_only) + " needs --sweep-at or --stereo-walk");
      }
    }
    MultisenseService service(world, options, seed);
    return service.run();
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
}
