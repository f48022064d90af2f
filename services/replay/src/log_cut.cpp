#include "foothold/replay/log_cut.hpp"

#include <cmath>
#include <stdexcept>

#include "foothold/common/eventlog.hpp"
#include "foothold/common/time.hpp"

namespace foothold::replay {

CutSummary cut_log(const std::string& input, const std::string& output, const CutOptions& options) {
  if (!(options.from_s >= 0.0) || !(options.to_s >= options.from_s)) {
    throw std::invalid_argument("the window must satisfy 0 <= from <= to");
  }
  for (const auto& [channel, hz] : options.max_rate_hz) {
    if (!std::isfinite(hz) || hz <= 0.0) throw std::invalid_argument("max rate of " + channel + " must be > 0 Hz");
  }
  std::regex pattern;
  try {
    pattern = std::regex(options.channels, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw std::invalid_argument("channel regex '" + options.channels + "': " + e.what());
  }

  LogReader reader(input);
  LogWriter writer(output);
  CutSummary summary;
  std::map<std::string, bool> matches;     // channel -> regex verdict, computed once
  std::map<std::string, int64_t> last_kept;  // rate-limited channel -> utime of its last kept event
  LogEvent event;
  int64_t start = -1;
  bool any = false;
  while (reader.next(&event)) {
    ++summary.read;
    if (start < 0) start = event.timestamp;
    const double t_s = utime_to_s(event.timestamp - start);
    if (t_s < options.from_s) continue;
    if (t_s > options.to_s) break;  // logs are written in time order
    auto verdict = matches.find(event.channel);
    if (verdict == matches.end()) verdict = matches.emplace(event.channel, std::regex_match(event.channel, pattern)).first;
    if (!verdict->second) continue;
    if (auto rate = options.max_rate_hz.find(event.channel); rate != options.max_rate_hz.end()) {
      auto last = last_kept.find(event.channel);
      if (last != last_kept.end() && event.timestamp - last->second < s_to_utime(1.0 / rate->second)) continue;
      last_kept[event.channel] = event.timestamp;
    }
    writer.write_raw(event.channel, event.timestamp, event.data.data(), event.data.size());
    ++summary.kept;
    summary.bytes_kept += event.data.size();
    if (!any) summary.first_kept_s = t_s;
    summary.last_kept_s = t_s;
    any = true;
  }
  return summary;
}

}  // namespace foothold::replay
