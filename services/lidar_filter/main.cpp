// lidar-filter: rejects flying points, self-observations and too-close returns from the
// MultiSense SL's scan lines and accumulates world-frame sweeps.
//   in:  SCAN (bot_core.planar_lidar_t), PRE_SPINDLE_TO_POST_SPINDLE (bot_core.rigid_transform_t),
//        POSE_BODY (bot_core.pose_t)
//   out: SCAN_FREE (bot_core.planar_lidar_t, rejected returns out of range),
//        LIDAR_SWEEP_CLOUD (bot_core.pointcloud_t, world frame, one per half spindle turn)
// One-shot: lidar-filter --input raw.lcmlog --output sweep.pcd [--keep-rejected]
#include <bot_core/planar_lidar_t.hpp>
#include <bot_core/pose_t.hpp>
#include <bot_core/rigid_transform_t.hpp>
#include <foothold/scan_labels_t.hpp>

#include <exception>
#include <iostream>
#include <map>

#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/eventlog.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/lidar_filter/messages.hpp"
#include "foothold/lidar_filter/options.hpp"
#include "foothold/lidar_filter/sweep_builder.hpp"

namespace {

using namespace foothold;
using namespace foothold::lidar_filter;

const char* kUsage =
    "usage: lidar-filter [--config lidar_filter.yaml] [--sensor-config multisense_overlay.yaml]\n"
    "         [--input raw.lcmlog --output sweep.pcd [--keep-rejected]]\n"
    "  Without --input: the LCM service (SCAN, PRE_SPINDLE_TO_POST_SPINDLE, POSE_BODY in;\n"
    "  SCAN_FREE, LIDAR_SWEEP_CLOUD out). With --input: filters a log and writes every sweep\n"
    "  into one world-frame PCD; --keep-rejected keeps rejected returns with a field\n"
    "  'rejected' (0/1) and the simulator's truth 'label' when the log has\n"
    "  SIM_TRUTH_SCAN_LABELS. --sensor-config: a MultiSense file whose head.* keys replace\n"
    "  the config's (the walking overlay that pitches the neck for stereo).\n";

void drop_line(const std::string& where, const ScanLine& line, const std::string& reason) {
  log::warn(where, "SCAN: dropped line ", line.utime_end, ": ", reason);
}

int run_one_shot(const SweepOptions& options_in, const std::string& input, const std::string& output) {
  std::map<int64_t, std::vector<int8_t>> labels_by_utime;
  {
    LogReader reader(input);
    LogEvent event;
    while (reader.next(&event)) {
      if (event.channel != "SIM_TRUTH_SCAN_LABELS") continue;
      try {
        const auto msg = event.decode<foothold::scan_labels_t>();
        labels_by_utime[msg.utime] = labels_from_message(msg);
      } catch (const InvalidInput& e) {
        log::warn(input, ": SIM_TRUTH_SCAN_LABELS: dropped message: ", e.what());
      }
    }
  }

  PointCloud all;
  bool has_labels = false;
  std::size_t scans = 0, lines = 0, sweeps = 0, dropped = 0;
  SweepCallbacks callbacks;
  callbacks.on_line = [&](const ScanLine&, const LineResult&) { ++lines; };
  callbacks.on_sweep = [&](PointCloud&& sweep) {
    ++sweeps;
    if (all.points.empty()) {
      all.channel_names = sweep.channel_names;
      all.channels.assign(sweep.channels.size(), {});
      has_labels = sweep.channel("label") != nullptr;
    }
    // Sweeps agree on their channels except where only some lines had labels.
    for (std::size_t c = 0; c < all.channel_names.size(); ++c) {
      const std::vector<float>* values = sweep.channel(all.channel_names[c]);
      if (values) {
        all.channels[c].insert(all.channels[c].end(), values->begin(), values->end());
      } else {
        all.channels[c].insert(all.channels[c].end(), sweep.size(), -1.0f);
      }
    }
    all.points.insert(all.points.end(), sweep.points.begin(), sweep.points.end());
    all.utime = sweep.utime;
  };
  callbacks.on_drop = [&](const ScanLine& line, const std::string& reason) {
    ++dropped;
    drop_line(input + ": ", line, reason);
  };
  SweepBuilder builder(options_in, callbacks);

  LogReader reader(input);
  LogEvent event;
  while (reader.next(&event)) {
    try {
      if (event.channel == "SCAN") {
        ++scans;
        ScanLine line = from_message(event.decode<bot_core::planar_lidar_t>());
        std::vector<int8_t> labels;
        if (options_in.keep_rejected) {
          auto it = labels_by_utime.find(line.utime_end);
          if (it != labels_by_utime.end()) labels = it->second;
        }
        builder.add_line(std::move(line), std::move(labels));
      } else if (event.channel == "PRE_SPINDLE_TO_POST_SPINDLE") {
        const auto msg = event.decode<bot_core::rigid_transform_t>();
        builder.add_spindle_angle(msg.utime, spindle_angle_rad(msg));
      } else if (event.channel == "POSE_BODY") {
        const auto msg = event.decode<bot_core::pose_t>();
        builder.add_body_pose(msg.utime, body_pose(msg));
      }
    } catch (const InvalidInput& e) {
      ++dropped;
      log::warn(input, ": ", event.channel, ": dropped message: ", e.what());
    }
  }
  builder.finish();
  if (scans == 0) {
    log::error(input, ": no SCAN message in the log");
    return 1;
  }
  if (all.points.empty()) {
    log::error(input, ": no scan line could be placed (", dropped, " dropped): nothing written");
    return 1;
  }
  write_pcd(output, all);
  log::info(input, ": ", lines, " lines, ", sweeps, " sweeps, ", dropped, " dropped -> ", output, " (",
            all.size(), " points", has_labels ? ", with truth labels" : "", ")");
  return 0;
}

int run_service(const SweepOptions& options) {
  LcmNode node;
  SweepCallbacks callbacks;
  callbacks.on_line = [&node](const ScanLine& line, const LineResult& result) {
    node.publish("SCAN_FREE", to_message(line, result.free_ranges_m));
  };
  uint32_t seq = 0;
  callbacks.on_sweep = [&node, &seq](PointCloud&& sweep) {
    node.publish("LIDAR_SWEEP_CLOUD", to_lcm(sweep, static_cast<int32_t>(seq++)));
  };
  callbacks.on_drop = [](const ScanLine& line, const std::string& reason) { drop_line("", line, reason); };
  SweepBuilder builder(options, callbacks);

  node.subscribe<bot_core::planar_lidar_t>("SCAN", [&builder](const bot_core::planar_lidar_t& msg, const Received&) {
    builder.add_line(from_message(msg));
  });
  node.subscribe<bot_core::rigid_transform_t>(
      "PRE_SPINDLE_TO_POST_SPINDLE", [&builder](const bot_core::rigid_transform_t& msg, const Received&) {
        builder.add_spindle_angle(msg.utime, spindle_angle_rad(msg));
      });
  node.subscribe<bot_core::pose_t>("POSE_BODY", [&builder](const bot_core::pose_t& msg, const Received&) {
    builder.add_body_pose(msg.utime, body_pose(msg));
  });
  log::info("listening on SCAN, PRE_SPINDLE_TO_POST_SPINDLE, POSE_BODY");
  return node.run();
}

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("lidar-filter");
  const foothold::Args args = foothold::Args::parse_or_exit(
      argc, argv, {"--config", "--sensor-config", "--input", "--output"}, {"--keep-rejected"}, kUsage);
  try {
    const std::string config_file = args.get("--config", foothold::config_path("lidar_filter.yaml"));
    SweepOptions options = load_options(foothold::Config::load(config_file));
    if (const auto sensor = args.get("--sensor-config")) {
      options.extrinsics = load_extrinsics(foothold::Config::load(*sensor), options.extrinsics);
    }
    options.keep_rejected = args.has("--keep-rejected");
    if (args.has("--input") != args.has("--output")) {
      std::cerr << "lidar-filter: --input and --output go together\n" << kUsage;
      return 2;
    }
    if (args.has("--input")) return run_one_shot(options, *args.get("--input"), *args.get("--output"));
    return run_service(options);
  } catch (const std::exception& e) {
    foothold::log::error(e.what());
    return 1;
  }
}
