// Cutting an LCM log down to what someone else needs: a time window, a set of channels, and
// heavy channels thinned to a lower rate (a sample log to ship, a bug report to attach).
#pragma once

#include <cstddef>
#include <map>
#include <regex>
#include <string>

namespace foothold::replay {

struct CutOptions {
  double from_s = 0.0;                  // window start, seconds after the log's first event
  double to_s = 1e300;                  // window end, same clock; events at to_s are kept
  std::string channels = ".*";          // ECMAScript regex the whole channel name must match
  std::map<std::string, double> max_rate_hz;  // channel -> at most this many events per second
};

struct CutSummary {
  std::size_t read = 0, kept = 0;
  std::size_t bytes_kept = 0;           // payload bytes written
  double first_kept_s = 0, last_kept_s = 0;  // on the input log's clock (seconds after its start)
};

/// Copies the events of `input` that lie in the window, match the channel regex and, for a
/// rate-limited channel, come at least 1/max_rate_hz after the last kept event of that
/// channel, into a new log at `output`, timestamps unchanged. Throws std::runtime_error
/// naming the file when a log cannot be read or written, std::invalid_argument for a bad
/// regex, window or rate.
CutSummary cut_log(const std::string& input, const std::string& output, const CutOptions& options);

}  // namespace foothold::replay
