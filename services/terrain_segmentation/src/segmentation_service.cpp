#include "foothold/terrain_segmentation/segmentation_service.hpp"

#include <cmath>

#include <foothold/common/geometry.hpp>
#include <foothold/common/log.hpp>
#include <foothold/common/pointcloud.hpp>
#include <foothold/common/time.hpp>
#include <foothold/common/validate.hpp>

#include "foothold/terrain_segmentation/lcm_regions.hpp"
#include "foothold/terrain_segmentation/terrain_segmenter.hpp"

namespace foothold::terrain_segmentation {

ServiceOptions service_options_from_config(const Config& config) {
  ServiceOptions o;
  const std::string source = config.get<std::string>("service.source", "lidar");
  if (source == "lidar") {
    o.source = ServiceOptions::Source::kLidar;
  } else if (source == "stereo") {
    o.source = ServiceOptions::Source::kStereo;
  } else if (source == "both") {
    o.source = ServiceOptions::Source::kBoth;
  } else {
    config.fail("service.source", "expected lidar, stereo or both, got \"" + source + "\"");
  }
  o.lidar_channel = config.get<std::string>("service.lidar_channel", o.lidar_channel);
  o.stereo_channel = config.get<std::string>("service.stereo_channel", o.stereo_channel);
  o.state_channel = config.get<std::string>("service.state_channel", o.state_channel);
  o.request_channel = config.get<std::string>("service.request_channel", o.request_channel);
  o.output_channel = config.get<std::string>("service.output_channel", o.output_channel);
  o.segment_every_cloud = config.get<bool>("service.segment_every_cloud", o.segment_every_cloud);
  const long long max_points = config.get<long long>("service.max_cloud_points", static_cast<long long>(o.max_cloud_points));
  if (max_points <= 0) config.fail("service.max_cloud_points", "must be > 0");
  o.max_cloud_points = static_cast<std::size_t>(max_points);
  o.lcm_url = config.get<std::string>("service.lcm_url", o.lcm_url);
  if (config.has("service.sensor_in_pelvis_m")) {
    const std::vector<double> xyz = config.get_vector("service.sensor_in_pelvis_m", 3);
    o.sensor_in_pelvis_m = Eigen::Vector3d(xyz[0], xyz[1], xyz[2]);
    if (!o.sensor_in_pelvis_m.allFinite() || o.sensor_in_pelvis_m.norm() > 5.0) {
      config.fail("service.sensor_in_pelvis_m", "must be finite and within 5 m of the pelvis");
    }
  }
  o.use_viewpoint = config.get<bool>("service.use_viewpoint", o.use_viewpoint);
  o.prepared_match_m = config.get<double>("service.prepared_match_m", o.prepared_match_m);
  if (!(o.prepared_match_m >= 0 && o.prepared_match_m <= 1.0)) config.fail("service.prepared_match_m", "must be in [0, 1] m");
  const double match_deg = config.get<double>("service.prepared_match_deg", o.prepared_match_rad * 180 / M_PI);
  if (!(match_deg >= 0 && match_deg <= 45)) config.fail("service.prepared_match_deg", "must be in [0, 45] deg");
  o.prepared_match_rad = match_deg * M_PI / 180;
  return o;
}

SegmentationService::SegmentationService(const SegmentationOptions& options, const ServiceOptions& service)
    : options_(options), service_(service), node_(service.lcm_url) {
  SubscribeOptions latest;
  latest.latest_only = true;  // a sweep that waited behind a newer one is not worth segmenting
  using Source = ServiceOptions::Source;
  if (service_.source != Source::kStereo) {
    node_.subscribe<bot_core::pointcloud_t>(
        service_.lidar_channel,
        [this](const bot_core::pointcloud_t& msg, const Received&) { CloudReceived(Source::kLidar, msg); }, latest);
  }
  if (service_.source != Source::kLidar) {
    node_.subscribe<bot_core::pointcloud_t>(
        service_.stereo_channel,
        [this](const bot_core::pointcloud_t& msg, const Received&) { CloudReceived(Source::kStereo, msg); }, latest);
  }
  node_.subscribe<bot_core::robot_state_t>(
      service_.state_channel, [this](const bot_core::robot_state_t& msg, const Received&) { StateReceived(msg); },
      latest);
  node_.subscribe<foothold::segmentation_request_t>(
      service_.request_channel,
      [this](const foothold::segmentation_request_t& msg, const Received&) { RequestReceived(msg); });
}

int SegmentationService::run() {
  log::info("segmenting ", service_.source == ServiceOptions::Source::kStereo ? service_.stereo_channel
                           : service_.source == ServiceOptions::Source::kLidar
                               ? service_.lidar_channel
                               : service_.lidar_channel + " and " + service_.stereo_channel,
            " -> ", service_.output_channel);
  return node_.run();
}

void SegmentationService::CloudReceived(ServiceOptions::Source source, const bot_core::pointcloud_t& msg) {
  require(msg.utime > 0, "utime must be > 0");
  PointCloud cloud = from_lcm(msg, service_.max_cloud_points);
  require(cloud.size() > 0, "the cloud is empty");
  StoredCloud& stored = source == ServiceOptions::Source::kLidar ? lidar_ : stereo_;
  stored.utime = msg.utime;
  stored.points_W = std::move(cloud.points);
  if (service_.segment_every_cloud) {
    SegmentAndPublish(stored, 0, X_WS_from_state_.value_or(Eigen::Isometry3d::Identity()));
  }
  // A request waiting for this cloud goes first; a prepared stance then gets the cloud too
  // (it is consumed by the request it was prepared for, so this is rarely both).
  AnswerPendingRequest();
  Prepare();
}

void SegmentationService::StateReceived(const bot_core::robot_state_t& msg) {
  const double q[4] = {msg.pose.rotation.w, msg.pose.rotation.x, msg.pose.rotation.y, msg.pose.rotation.z};
  require_unit_quaternion(q, "pose.rotation");
  const Eigen::Vector3d p(msg.pose.translation.x, msg.pose.translation.y, msg.pose.translation.z);
  require_finite(p.data(), 3, "pose.translation");
  // The stance frame is gravity-aligned: keep the pelvis heading, drop its roll and pitch.
  const double yaw_rad = yaw_of(quaternion_from_wxyz(q).toRotationMatrix());
  Eigen::Isometry3d X_WS = Eigen::Isometry3d::Identity();
  X_WS.linear() = Eigen::AngleAxisd(yaw_rad, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  X_WS.translation() = p;
  X_WS_from_state_ = X_WS;
  sensor_W_ = p + quaternion_from_wxyz(q).toRotationMatrix() * service_.sensor_in_pelvis_m;
}

void SegmentationService::RequestReceived(const foothold::segmentation_request_t& msg) {
  require(msg.request_id > 0, "request_id must be > 0");
  require(msg.source >= foothold::segmentation_request_t::SOURCE_CONFIGURED &&
              msg.source <= foothold::segmentation_request_t::SOURCE_STEREO,
          "source " + std::to_string(msg.source) + " is not a SOURCE_* value");
  const double q[4] = {msg.stance_frame.rotation.w, msg.stance_frame.rotation.x, msg.stance_frame.rotation.y,
                       msg.stance_frame.rotation.z};
  require_unit_quaternion(q, "stance_frame.rotation");
  require_finite(&msg.stance_frame.translation.x, 1, "stance_frame.translation.x");
  require_finite(&msg.stance_frame.translation.y, 1, "stance_frame.translation.y");
  require_finite(&msg.stance_frame.translation.z, 1, "stance_frame.translation.z");
  if (msg.purpose == foothold::segmentation_request_t::PURPOSE_PREPARE) {
    prepare_ = msg;
    prepared_.reset();
    Prepare();
    return;
  }
  require(msg.purpose == foothold::segmentation_request_t::PURPOSE_ANSWER,
          "purpose " + std::to_string(msg.purpose) + " is not a PURPOSE_* value");
  if (pending_) log::warn(service_.request_channel, ": request ", pending_->request_id,
                          " superseded by ", msg.request_id, " before a cloud arrived");
  pending_ = msg;
  AnswerPendingRequest();
}

const SegmentationService::StoredCloud* SegmentationService::LatestCloud(int8_t request_source) const {
  using Request = foothold::segmentation_request_t;
  const StoredCloud* lidar = lidar_.points_W.empty() ? nullptr : &lidar_;
  const StoredCloud* stereo = stereo_.points_W.empty() ? nullptr : &stereo_;
  if (request_source == Request::SOURCE_LIDAR) return lidar;
  if (request_source == Request::SOURCE_STEREO) return stereo;
  switch (service_.source) {
    case ServiceOptions::Source::kLidar: return lidar;
    case ServiceOptions::Source::kStereo: return stereo;
    case ServiceOptions::Source::kBoth:
      if (lidar && stereo) return lidar->utime >= stereo->utime ? lidar : stereo;
      return lidar ? lidar : stereo;
  }
  return nullptr;
}

void SegmentationService::AnswerPendingRequest() {
  if (!pending_) return;
  const StoredCloud* cloud = LatestCloud(pending_->source);
  if (!cloud || cloud->utime < pending_->min_cloud_utime) return;  // answered when one arrives
  const foothold::segmentation_request_t request = *pending_;
  pending_.reset();
  std::optional<foothold::planar_region_list_t> answer;
  if (const foothold::planar_region_list_t* prepared = PreparedAnswer(request)) answer = *prepared;
  // The prepared stance is spent either way: the next one comes with the next plan.
  prepare_.reset();
  prepared_.reset();
  if (!answer) {
    SegmentAndPublish(*cloud, request.request_id, to_isometry(request.stance_frame));
    return;
  }
  answer->request_id = request.request_id;
  node_.publish(service_.output_channel, *answer);
  log::debug("request ", request.request_id, ": answered with the regions prepared for it at ", answer->utime);
}

bool SegmentationService::PreparedFor(const StoredCloud* cloud) const {
  return cloud && prepared_ && prepared_->cloud == cloud && prepared_->regions.cloud_utime == cloud->utime;
}

void SegmentationService::Prepare() {
  if (!prepare_) return;
  const StoredCloud* cloud = LatestCloud(prepare_->source);
  if (!cloud || cloud->utime < prepare_->min_cloud_utime) return;
  if (PreparedFor(cloud)) return;
  const Eigen::Isometry3d X_WS = to_isometry(prepare_->stance_frame);
  prepared_ = Prepared{cloud, X_WS, Segment(*cloud, X_WS)};
}

const foothold::planar_region_list_t* SegmentationService::PreparedAnswer(
    const foothold::segmentation_request_t& request) const {
  const StoredCloud* cloud = LatestCloud(request.source);
  if (!PreparedFor(cloud) || cloud->utime < request.min_cloud_utime) return nullptr;
  const Eigen::Isometry3d X_WS = to_isometry(request.stance_frame);
  const double moved_m = (X_WS.translation() - prepared_->X_WS.translation()).norm();
  const double turned_rad = Eigen::AngleAxisd(X_WS.linear().transpose() * prepared_->X_WS.linear()).angle();
  if (moved_m > service_.prepared_match_m || turned_rad > service_.prepared_match_rad) return nullptr;
  return &prepared_->regions;
}

void SegmentationService::SegmentAndPublish(const StoredCloud& cloud, int64_t request_id,
                                            const Eigen::Isometry3d& X_WS) {
  foothold::planar_region_list_t regions = Segment(cloud, X_WS);
  regions.request_id = request_id;
  node_.publish(service_.output_channel, regions);
  log::debug("cloud ", cloud.utime, ": ", regions.n_regions, " regions (request ", request_id, ")");
}

foothold::planar_region_list_t SegmentationService::Segment(const StoredCloud& cloud, const Eigen::Isometry3d& X_WS) {
  SegmentationResult result;
  try {
    // World-frame clouds are gravity-aligned: up is +z.
    std::optional<Eigen::Vector3f> viewpoint_W;
    if (service_.use_viewpoint && sensor_W_) viewpoint_W = sensor_W_->cast<float>();
    result = segment_terrain(cloud.points_W, options_, Eigen::Vector3f::UnitZ(), X_WS.cast<float>(), viewpoint_W);
  } catch (const SegmentationError& e) {
    log::warn("cloud ", cloud.utime, ": ", e.what());
  }
  for (const std::string& note : result.notes) log::warn("cloud ", cloud.utime, ": ", note);
  log::debug("cloud ", cloud.utime, ": ", result.regions.size(), " regions in ", result.timing_ms.total, " ms");
  return to_region_list(result.regions, now_utime(), cloud.utime, 0, X_WS);
}

}  // namespace foothold::terrain_segmentation
