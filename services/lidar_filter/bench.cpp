// lidar-filter-bench: the speed of one 1081-beam line (filtering plus per-beam transform),
// and, with --measure, precision and recall of flying-point removal against the
// simulator's truth labels for eq. 2.1 and eq. 2.2 over a sweep of thresholds.
//   lidar-filter-bench [--lines N]
//   lidar-filter-bench --measure --logs a.lcmlog,b.lcmlog [--output RESULTS.md]
#include <bot_core/planar_lidar_t.hpp>
#include <foothold/scan_labels_t.hpp>

#include <time.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/common/stats.hpp"
#include "foothold/common/args.hpp"
#include "foothold/common/config.hpp"
#include "foothold/common/eventlog.hpp"
#include "foothold/common/geometry.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/time.hpp"
#include "foothold/lidar_filter/messages.hpp"
#include "foothold/lidar_filter/options.hpp"
#include "foothold/lidar_filter/sweep_builder.hpp"

namespace {

using namespace foothold;
using namespace foothold::lidar_filter;

const char* kUsage =
    "usage: lidar-filter-bench [--lines N] [--config lidar_filter.yaml]\n"
    "       lidar-filter-bench --measure --logs a.lcmlog,b.lcmlog [--output RESULTS.md]\n"
    "  The logs come from multisense-sim --terrain COURSE --sweep-at X,Y,YAW --log FILE.\n";

// CPU time of this thread, microseconds: on a shared machine the wall clock also counts the
// time other processes held the core.
double thread_cpu_us() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return t.tv_sec * 1e6 + t.tv_nsec * 1e-3;
}

int run_speed(SweepOptions options, int lines) {
  constexpr int kBeams = 1081;
  const double line_s = 0.025, duration_s = options.beam_interval_s * (kBeams - 1);
  const double spindle_rad_s = 5.0 / 60.0 * 2 * M_PI;  // the simulator's default 5 rpm
  for (FlyingMethod method : {FlyingMethod::kAngle, FlyingMethod::kRangeDelta}) {
    options.filter.flying.method = method;
    std::size_t points = 0;
    SweepCallbacks callbacks;
    callbacks.on_sweep = [&points](PointCloud&& sweep) { points += sweep.size(); };
    SweepBuilder builder(options, callbacks);
    ScanLine line;
    line.rad0_rad = static_cast<float>(-0.75 * M_PI);
    line.radstep_rad = static_cast<float>(1.5 * M_PI / (kBeams - 1));
    std::vector<double> line_us, line_cpu_us;
    int pose_k = 0;
    for (int k = 1; k <= lines; ++k) {
      const double t_end = k * line_s, t_start = t_end - duration_s;
      // Poses at 1 kHz, as the state estimator publishes them.
      for (; pose_k * 1e-3 <= t_end + 1e-3; ++pose_k) {
        const double t = pose_k * 1e-3;
        builder.add_body_pose(s_to_utime(t) + 1'000'000, make_isometry(0.3 * t, 0, 0.85, 0, 0, 0.1 * t));
      }
      builder.add_spindle_angle(s_to_utime(t_start) + 1'000'000, wrap_angle(spindle_rad_s * t_start));
      line.utime_end = s_to_utime(t_end) + 1'000'000;
      line.ranges_m.resize(kBeams);
      for (int i = 0; i < kBeams; ++i) {
        // Terrain-like ranges with depth edges every 60 beams.
        line.ranges_m[i] = static_cast<float>(2.0 + 1.5 * std::sin(0.01 * i + 0.1 * k) + ((i / 60) % 2) * 0.8);
      }
      ScanLine copy = line;
      const double cpu0 = thread_cpu_us();
      Stopwatch watch;
      builder.add_line(std::move(copy));
      builder.add_spindle_angle(line.utime_end, wrap_angle(spindle_rad_s * t_end));
      line_us.push_back(watch.elapsed_s() * 1e6);
      line_cpu_us.push_back(thread_cpu_us() - cpu0);
    }
    builder.finish();
    std::printf("%-8s %d lines of %d beams (validate + filter + self boxes + per-beam transform), per line: "
                "wall median %.1f us, p90 %.1f us, p99 %.1f us; CPU median %.1f us, p99 %.1f us; %zu points\n",
                method == FlyingMethod::kAngle ? "eq. 2.2" : "eq. 2.1", lines, kBeams, quantile(line_us, 0.5),
                quantile(line_us, 0.9), quantile(line_us, 0.99), quantile(line_cpu_us, 0.5),
                quantile(line_cpu_us, 0.99), points);
  }
  return 0;
}

// A mixed return closer than this (along its ray) to a neighbour's range lies within a few
// sigma of the UTM-30LX's range noise (1-3 cm) of a surface: no filter can tell it from a
// surface return, and it does little harm. The table gives recall with and without them.
constexpr float kOffSurface_m = 0.1f;

// Counts for one setting in one range bin: flying points rejected / kept, surface returns
// rejected / kept.
struct Counts {
  long tp = 0, fn = 0, fp = 0, tn = 0;
  long tp_off = 0, fn_off = 0;  // flying returns at least kOffSurface_m from both neighbours
  void add(const Counts& o) {
    tp += o.tp; fn += o.fn; fp += o.fp; tn += o.tn; tp_off += o.tp_off; fn_off += o.fn_off;
  }
  double recall_off() const { return tp_off + fn_off > 0 ? static_cast<double>(tp_off) / (tp_off + fn_off) : 1.0; }
  double precision() const { return tp + fp > 0 ? static_cast<double>(tp) / (tp + fp) : 1.0; }
  double recall() const { return tp + fn > 0 ? static_cast<double>(tp) / (tp + fn) : 1.0; }
  double surface_loss() const { return fp + tn > 0 ? static_cast<double>(fp) / (fp + tn) : 0.0; }
};

struct Setting {
  FlyingMethod method;
  double threshold;
  std::string name() const {
    std::ostringstream s;
    if (method == FlyingMethod::kAngle) {
      s << "eq. 2.2, A_f = " << threshold << " deg";
    } else {
      s << "eq. 2.1, T_f = " << threshold << " m";
    }
    return s.str();
  }
};

std::vector<std::string> split(const std::string& text) {
  std::vector<std::string> parts;
  std::stringstream s(text);
  std::string part;
  while (std::getline(s, part, ',')) {
    if (!part.empty()) parts.push_back(part);
  }
  return parts;
}

int run_measure(const SweepOptions& options, const std::vector<std::string>& logs, const std::string& output) {
  std::vector<Setting> settings;
  for (double a : {2.0, 4.0, 6.0, 8.0, 9.0, 10.0, 12.0, 15.0, 20.0}) settings.push_back({FlyingMethod::kAngle, a});
  for (double t : {0.02, 0.05, 0.1, 0.2, 0.3, 0.5, 1.0}) settings.push_back({FlyingMethod::kRangeDelta, t});
  constexpr int kBins = 9;  // [1, 2) ... [9, 10] m
  std::vector<std::vector<Counts>> counts(settings.size(), std::vector<Counts>(kBins));
  long lines = 0, flying_total = 0, surface_total = 0;

  for (const std::string& path : logs) {
    std::map<int64_t, std::vector<int8_t>> labels;
    std::vector<ScanLine> scans;
    LogReader reader(path);
    LogEvent event;
    while (reader.next(&event)) {
      try {
        if (event.channel == "SIM_TRUTH_SCAN_LABELS") {
          const auto msg = event.decode<foothold::scan_labels_t>();
          labels[msg.utime] = labels_from_message(msg);
        } else if (event.channel == "SCAN") {
          scans.push_back(from_message(event.decode<bot_core::planar_lidar_t>()));
        }
      } catch (const InvalidInput& e) {
        log::warn(path, ": ", event.channel, ": dropped message: ", e.what());
      }
    }
    std::vector<Verdict> verdicts;
    for (const ScanLine& line : scans) {
      auto it = labels.find(line.utime_end);
      if (it == labels.end() || it->second.size() != line.ranges_m.size()) continue;
      validate(line, options.filter);
      ++lines;
      const std::vector<int8_t>& truth = it->second;
      for (std::size_t s = 0; s < settings.size(); ++s) {
        ScanFilterOptions filter = options.filter;
        filter.flying.method = settings[s].method;
        filter.flying.max_angle_deg = settings[s].threshold;
        filter.flying.max_range_delta_m = settings[s].threshold;
        classify_returns(line, filter, &verdicts);
        for (std::size_t i = 0; i < verdicts.size(); ++i) {
          const float r = line.ranges_m[i];
          if (r < 1.0f || r > 10.0f || verdicts[i] == Verdict::kNoReturn || verdicts[i] == Verdict::kMinRange) continue;
          const int bin = std::min(kBins - 1, static_cast<int>(r) - 1);
          const bool rejected = verdicts[i] == Verdict::kFlying;
          Counts& c = counts[s][bin];
          if (truth[i] == foothold::scan_labels_t::LABEL_FLYING) {
            (rejected ? c.tp : c.fn)++;
            const bool interior = i > 0 && i + 1 < verdicts.size();
            const float* rr = line.ranges_m.data();
            if (interior && rr[i - 1] > 0 && rr[i + 1] > 0 &&
                std::min(std::abs(r - rr[i - 1]), std::abs(r - rr[i + 1])) >= kOffSurface_m) {
              (rejected ? c.tp_off : c.fn_off)++;
            }
            if (s == 0) ++flying_total;
          } else if (truth[i] == foothold::scan_labels_t::LABEL_SURFACE) {
            (rejected ? c.fp : c.tn)++;
            if (s == 0) ++surface_total;
          }
        }
      }
    }
  }
  if (lines == 0) {
    log::error("no SCAN line with SIM_TRUTH_SCAN_LABELS in the logs");
    return 1;
  }

  std::ostringstream md;
  md << "# lidar-filter: flying-point removal against the simulator's truth\n\n"
     << "Produced by `lidar-filter-bench --measure` over " << logs.size() << " one-shot sweeps of "
     << "multisense-sim (" << lines << " scan lines; " << flying_total << " flying and " << surface_total
     << " surface returns between 1 and 10 m). A return counts as removed when the flying-point test "
     << "rejects it; self-observations and returns outside 1-10 m are left out.\n\n"
     << "## Over 1-10 m\n\n"
     << "| setting | precision | recall (flying removed) | recall, flying >= 10 cm off both neighbours | surface lost |\n"
     << "|---|---|---|---|---|\n";
  char cell[64];
  for (std::size_t s = 0; s < settings.size(); ++s) {
    Counts total;
    for (const Counts& c : counts[s]) total.add(c);
    std::snprintf(cell, sizeof cell, "| %.1f %% | %.1f %% | %.1f %% | %.2f %% |", 100 * total.precision(),
                  100 * total.recall(), 100 * total.recall_off(), 100 * total.surface_loss());
    md << "| " << settings[s].name() << " " << cell << "\n";
  }
  md << "\n## By range: recall / recall of flying returns >= 10 cm off both neighbours / surface lost, %\n\n| setting |";
  for (int b = 0; b < kBins; ++b) md << " " << b + 1 << "-" << b + 2 << " m |";
  md << "\n|---|";
  for (int b = 0; b < kBins; ++b) md << "---|";
  md << "\n";
  for (std::size_t s = 0; s < settings.size(); ++s) {
    md << "| " << settings[s].name() << " |";
    for (int b = 0; b < kBins; ++b) {
      std::snprintf(cell, sizeof cell, " %.0f / %.0f / %.1f |", 100 * counts[s][b].recall(),
                    100 * counts[s][b].recall_off(), 100 * counts[s][b].surface_loss());
      md << cell;
    }
    md << "\n";
  }
  md << "\nFlying returns per bin:";
  for (int b = 0; b < kBins; ++b) md << " " << counts[0][b].tp + counts[0][b].fn;
  md << " (of which >= 10 cm off both neighbours:";
  for (int b = 0; b < kBins; ++b) md << " " << counts[0][b].tp_off + counts[0][b].fn_off;
  md << ")";
  md << "; surface returns per bin:";
  for (int b = 0; b < kBins; ++b) md << " " << counts[0][b].fp + counts[0][b].tn;
  md << ".\n";
  std::cout << md.str();
  if (!output.empty()) {
    std::ofstream out(output);
    if (!out) {
      log::error(output, ": cannot write");
      return 1;
    }
    out << md.str();
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  log::set_program_name("lidar-filter-bench");
  const Args args = Args::parse_or_exit(argc, argv, {"--lines", "--config", "--logs", "--output"},
                                        {"--measure"}, kUsage);
  try {
    const SweepOptions options =
        load_options(Config::load(args.get("--config", config_path("lidar_filter.yaml"))));
    if (args.has("--measure")) {
      const std::vector<std::string> logs = split(args.get("--logs", ""));
      if (logs.empty()) {
        std::cerr << "lidar-filter-bench: --measure needs --logs\n" << kUsage;
        return 2;
      }
      return run_measure(options, logs, args.get("--output", ""));
    }
    return run_speed(options, args.get_int("--lines", 4000));
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
