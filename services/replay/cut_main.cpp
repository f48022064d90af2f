// lcmlog-cut: a smaller LCM log from a big one (a window, some channels, heavy channels thinned).
//   lcmlog-cut --input run.lcmlog --output sample.lcmlog [--from S] [--to S]
//              [--channels REGEX] [--max-rate CHANNEL=HZ[,CHANNEL=HZ...]]
// Times are seconds after the input's first event. Exit status 0, 2 on bad arguments or
// an unreadable input.
#include <cstdio>
#include <sstream>

#include "foothold/common/args.hpp"
#include "foothold/replay/log_cut.hpp"

namespace {

const char* kUsage =
    "usage: lcmlog-cut --input run.lcmlog --output sample.lcmlog [--from S] [--to S]\n"
    "                  [--channels REGEX] [--max-rate CHANNEL=HZ[,CHANNEL=HZ...]]\n";

std::map<std::string, double> parse_rates(const std::string& text) {
  std::map<std::string, double> rates;
  std::stringstream items(text);
  std::string item;
  while (std::getline(items, item, ',')) {
    const auto eq = item.find('=');
    if (eq == std::string::npos || eq == 0) throw std::invalid_argument("--max-rate: '" + item + "' is not CHANNEL=HZ");
    std::size_t used = 0;
    double hz = 0;
    try {
      hz = std::stod(item.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != item.size() - eq - 1) throw std::invalid_argument("--max-rate: '" + item + "': HZ is not a number");
    rates[item.substr(0, eq)] = hz;
  }
  return rates;
}

}  // namespace

int main(int argc, char** argv) {
  const auto args = foothold::Args::parse_or_exit(
      argc, argv, {"--input", "--output", "--from", "--to", "--channels", "--max-rate"}, {}, kUsage);
  if (!args.has("--input") || !args.has("--output")) {
    std::fprintf(stderr, "lcmlog-cut: --input and --output are required\n%s", kUsage);
    return 2;
  }
  try {
    foothold::replay::CutOptions options;
    options.from_s = args.get_double("--from", 0.0);
    options.to_s = args.get_double("--to", 1e300);
    options.channels = args.get("--channels", ".*");
    if (args.has("--max-rate")) options.max_rate_hz = parse_rates(*args.get("--max-rate"));
    const auto s = foothold::replay::cut_log(*args.get("--input"), *args.get("--output"), options);
    std::printf("lcmlog-cut: kept %zu of %zu events (%.1f MB), %.2f..%.2f s, in %s\n", s.kept, s.read,
                s.bytes_kept / 1e6, s.first_kept_s, s.last_kept_s, args.get("--output")->c_str());
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "lcmlog-cut: %s\n", e.what());
    return 2;
  }
}
