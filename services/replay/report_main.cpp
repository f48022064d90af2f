// replay-report: what the perception services made of a replayed log (scripts/replay runs it).
//   replay-report --log replay.lcmlog --output-dir D
// Writes D/regions_<cloud channel>.json (terrain-segmentation's one-shot format),
// D/regions_<cloud channel>.png and the cloud itself, D/cloud_<cloud channel>.pcd (for
// terrain-segmentation --input), for the last segmented cloud of each kind; prints a summary.
// Exit status 0 when some cloud was segmented into regions, 1 when none was, 2 on bad
// arguments or an unreadable log.
#include <opencv2/imgcodecs.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "foothold/common/args.hpp"
#include "foothold/common/pointcloud.hpp"
#include "foothold/replay/replay_summary.hpp"

int main(int argc, char** argv) {
  const char* usage = "usage: replay-report --log replay.lcmlog --output-dir D\n";
  const auto args = foothold::Args::parse_or_exit(argc, argv, {"--log", "--output-dir"}, {}, usage);
  if (!args.has("--log") || !args.has("--output-dir")) {
    std::fprintf(stderr, "replay-report: --log and --output-dir are required\n%s", usage);
    return 2;
  }
  try {
    const std::string dir = *args.get("--output-dir");
    std::filesystem::create_directories(dir);
    const auto s = foothold::replay::summarize_replay(*args.get("--log"));
    for (const auto& [channel, n] : s.clouds) std::printf("%s: %d clouds\n", channel.c_str(), n);
    std::vector<int> counts = s.regions_per_list;
    std::sort(counts.begin(), counts.end());
    std::printf("TERRAIN_REGIONS: %zu lists", counts.size());
    if (!counts.empty()) std::printf(", %d..%d regions (median %d)", counts.front(), counts.back(), counts[counts.size() / 2]);
    std::printf("\n");
    for (const auto& [channel, snapshot] : s.last) {
      const std::string base = dir + "/regions_" + channel;
      std::ofstream(base + ".json") << foothold::replay::regions_to_json(snapshot.regions).dump(1) << "\n";
      cv::imwrite(base + ".png", foothold::replay::render_snapshot(snapshot));
      foothold::PointCloud cloud;
      cloud.points = snapshot.points_W;
      foothold::write_pcd(dir + "/cloud_" + channel + ".pcd", cloud);
      std::printf("last %s snapshot: %d regions from %zu points -> %s.json, %s.png\n", channel.c_str(),
                  snapshot.regions.n_regions, snapshot.points_W.size(), base.c_str(), base.c_str());
    }
    if (s.undecodable > 0) std::printf("%zu messages did not decode\n", s.undecodable);
    const bool any = std::any_of(s.last.begin(), s.last.end(), [](const auto& kv) { return kv.second.regions.n_regions > 0; });
    return any ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "replay-report: %s\n", e.what());
    return 2;
  }
}
