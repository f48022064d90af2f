#include "foothold/fusion/fusion_service.hpp"

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <cmath>
#include <string>

#include <foothold/common/geometry.hpp>
#include <foothold/common/image_codec.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/time.hpp>
#include <foothold/common/validate.hpp>

namespace foothold::fusion {

void PoseHistory::add(int64_t utime, const Eigen::Isometry3d& X_WP) {
  if (!poses_.empty() && utime < poses_.back().first) poses_.clear();
  poses_.emplace_back(utime, X_WP);
  while (poses_.size() > capacity_) poses_.pop_front();
}

std::optional<Eigen::Isometry3d> PoseHistory::at(int64_t utime, double max_gap_s) const {
  if (poses_.empty()) return std::nullopt;
  const int64_t max_gap_us = s_to_utime(max_gap_s);
  // First pose not earlier than utime.
  auto after = poses_.begin();
  while (after != poses_.end() && after->first < utime) ++after;
  if (after != poses_.end() && after != poses_.begin()) {
    const auto before = std::prev(after);
    if (utime - before->first <= max_gap_us && after->first - utime <= max_gap_us) {
      const double span = static_cast<double>(after->first - before->first);
      const double t = span > 0.0 ? static_cast<double>(utime - before->first) / span : 0.0;
      return interpolate(before->second, after->second, t);
    }
  }
  const auto& nearest = (after == poses_.end()) ? poses_.back()
                        : (after == poses_.begin() || after->first - utime < utime - std::prev(after)->first)
                            ? *after
                            : *std::prev(after);
  if (std::llabs(nearest.first - utime) <= max_gap_us) return nearest.second;
  return std::nullopt;
}

FusionService::FusionService(const FusionConfig& config, const std::string& lcm_url)
    : config_(config),
      node_(lcm_url),
      fusion_(config.camera, config.fusion, config.reset_jump_m),
      octomap_(config.octomap_resolution_m, config.octomap_max_range_m) {
  node_.subscribe<bot_core::pose_t>("POSE_BODY",
                                    [this](const bot_core::pose_t& msg, const Received&) { PoseReceived(msg); });
  SubscribeOptions camera_options;
  camera_options.latest_only = true;  // fuse the newest frame when behind, never queue up
  node_.subscribe<bot_core::images_t>(
      "CAMERA_FILTERED", [this](const bot_core::images_t& msg, const Received&) { CameraReceived(msg); },
      camera_options);
  node_.subscribe<foothold::segmentation_request_t>(
      "SEGMENTATION_REQUEST",
      [this](const foothold::segmentation_request_t& msg, const Received&) { RequestReceived(msg); });
  SubscribeOptions sweep_options;
  sweep_options.latest_only = true;
  node_.subscribe<bot_core::pointcloud_t>(
      "LIDAR_SWEEP_CLOUD", [this](const bot_core::pointcloud_t& msg, const Received&) { SweepReceived(msg); },
      sweep_options);
  octomap_thread_ = std::thread([this] { InsertSweeps(); });
}

FusionService::~FusionService() {
  {
    std::lock_guard<std::mutex> lock(sweep_mutex_);
    stopping_ = true;
  }
  sweep_ready_.notify_one();
  if (octomap_thread_.joinable()) octomap_thread_.join();
}

int FusionService::run() {
  const Eigen::Vector3d extent = fusion_.fusion().volume().max_corner_W() - fusion_.fusion().volume().min_corner_W();
  log::info("fusing CAMERA_FILTERED ", config_.camera.width, "x", config_.camera.height, " into a ", extent.x(), " x ",
            extent.y(), " x ", extent.z(), " m volume of ", config_.fusion.voxel_size_m, " m voxels; publishing ",
            config_.publish_every_frame ? "every frame" : "on SEGMENTATION_REQUEST", "; sensor model from ",
            config_.sensor_source);
  return node_.run();
}

void FusionService::PoseReceived(const bot_core::pose_t& msg) {
  require(msg.utime > 0, "utime must be positive");
  require_finite(msg.pos, 3, "pos");
  require_unit_quaternion(msg.orientation, "orientation");
  poses_.add(msg.utime, to_isometry(msg));
}

void FusionService::CameraReceived(const bot_core::images_t& msg) {
  const bot_core::image_t* image = find_image(msg, bot_core::images_t::DISPARITY_ZIPPED);
  bool zipped = true;
  if (image == nullptr) {
    image = find_image(msg, bot_core::images_t::DISPARITY);
    zipped = false;
  }
  require(image != nullptr, "no DISPARITY_ZIPPED or DISPARITY image");
  decode_uint16_image(*image, zipped, &disparity_);
  std::optional<Eigen::Isometry3d> X_WC;
  if (const auto X_WP = poses_.at(msg.utime, config_.max_pose_gap_s)) X_WC = *X_WP * config_.X_PH * config_.X_HC;
  const std::string name = "CAMERA_FILTERED utime " + std::to_string(msg.utime);
  const FrameOutcome outcome = fusion_.process_disparity(disparity_, X_WC, name, config_.publish_every_frame);
  if (!outcome.fused) return;
  last_fused_utime_ = msg.utime;
  ++frames_fused_;
  if (render_from_utime_ > 0 && msg.utime >= render_from_utime_) {
    // The first frame as new as a prepared request wants: render for it now.
    render_from_utime_ = 0;
    fusion_.render(fusion_.last_X_WC());
    Publish(last_fused_utime_);
  }
  log::debug(name, ": integrate ", outcome.integrate.ms, " ms (", outcome.integrate.blocks_integrated,
             " blocks), raycast ", outcome.raycast.ms, " ms");
  if (config_.publish_every_frame) Publish(msg.utime);
}

void FusionService::RequestReceived(const foothold::segmentation_request_t& msg) {
  if (config_.publish_every_frame || msg.source == foothold::segmentation_request_t::SOURCE_LIDAR) return;
  if (msg.purpose == foothold::segmentation_request_t::PURPOSE_PREPARE) {
    // Rendered once a frame is that new, so segmentation can prepare from it before the
    // answer request comes. Without a time there is nothing to render ahead for.
    if (msg.min_cloud_utime > 0) render_from_utime_ = msg.min_cloud_utime;
    return;
  }
  // The cloud rendered for the request's PREPARE, when new enough, serves it.
  if (msg.min_cloud_utime > 0 && last_published_utime_ >= msg.min_cloud_utime) return;
  render_from_utime_ = 0;
  if (!fusion_.has_fused()) {
    log::warn("SEGMENTATION_REQUEST ", msg.request_id, ": nothing fused yet, no STEREO_FUSED_CLOUD");
    return;
  }
  fusion_.render(fusion_.last_X_WC());
  Publish(last_fused_utime_);
}

void FusionService::SweepReceived(const bot_core::pointcloud_t& msg) {
  PointCloud cloud = from_lcm(msg);
  // The sweep is already in world; the rays start at the head (the spindle is a few cm away).
  const auto X_WP = poses_.at(msg.utime, 1.0);
  require(X_WP.has_value(), "no POSE_BODY within 1 s of the sweep: sensor origin unknown");
  {
    std::lock_guard<std::mutex> lock(sweep_mutex_);
    if (next_sweep_) log::warn("LIDAR_SWEEP_CLOUD: the OctoMap is behind; a waiting sweep is replaced by a newer one");
    next_sweep_ = Sweep{std::move(cloud.points), (*X_WP * config_.X_PH).translation()};
  }
  sweep_ready_.notify_one();
}

void FusionService::InsertSweeps() {
  // Below the frame path: on two cores an insert must not delay a frame or a request.
  setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), 10);
  for (;;) {
    Sweep sweep;
    {
      std::unique_lock<std::mutex> lock(sweep_mutex_);
      sweep_ready_.wait(lock, [this] { return stopping_ || next_sweep_.has_value(); });
      if (stopping_) return;
      sweep = std::move(*next_sweep_);
      next_sweep_.reset();
    }
    const double ms = octomap_.insert_sweep(sweep.points_W, sweep.origin_W);
    ++sweeps_inserted_;
    log::debug("LIDAR_SWEEP_CLOUD: ", sweep.points_W.size(), " points into the OctoMap in ", ms, " ms, ",
               octomap_.leaf_count(), " leaves");
  }
}

void FusionService::Publish(int64_t utime) {
  last_published_utime_ = utime;
  depth_m_to_mm(fusion_.fused_depth_m(), &depth_mm_);
  fused_msg_.utime = utime;
  fused_msg_.n_images = 1;
  fused_msg_.image_types.assign(1, bot_core::images_t::DEPTH_MM_ZIPPED);
  fused_msg_.images.resize(1);
  encode_uint16_image(depth_mm_, utime, /*zipped=*/true, &fused_msg_.images[0]);
  node_.publish("CAMERA_FUSED", fused_msg_);

  cloud_.clear();
  cloud_.utime = utime;
  cloud_.frame_id = "local";
  if (config_.cloud_from_volume) {
    fusion_.fusion().extract_surface_W(&cloud_.points);
  } else {
    depth_to_points_W(fusion_.fused_depth_m(), config_.camera, fusion_.last_X_WC(), config_.fusion.raycast_stride_px,
                      &cloud_.points);
  }
  node_.publish("STEREO_FUSED_CLOUD", to_lcm(cloud_, cloud_seq_++));
}

}  // namespace foothold::fusion
