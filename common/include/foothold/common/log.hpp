// One logger for every foothold process: one line per event on stderr,
//   2026-12-13T02:51:28.123Z W lidar-filter: SCAN: dropped message: ranges[12] is NaN
// The level comes from FOOTHOLD_LOG (debug, info, warn, error; default info).
#pragma once

#include <functional>
#include <sstream>
#include <string>

namespace foothold::log {

enum class Level { kDebug = 0, kInfo = 1, kWarn = 2, kError = 3 };

/// Sets the name printed on every line (usually the executable's name).
void set_program_name(const std::string& name);
const std::string& program_name();

/// Lines below this level are discarded. Initialised from FOOTHOLD_LOG.
void set_level(Level level);
Level level();
/// Parses "debug" / "info" / "warn" / "error"; returns false for anything else.
bool parse_level(const std::string& text, Level* level);

/// Replaces the stderr sink (tests capture lines with this); an empty function restores it.
using Sink = std::function<void(Level, const std::string& line)>;
void set_sink(Sink sink);

/// Writes one line. Embedded newlines are replaced so that one event stays one line.
void write(Level level, const std::string& message);

namespace detail {
template <class... Parts>
std::string concat(const Parts&... parts) {
  std::ostringstream out;
  (out << ... << parts);
  return out.str();
}
}  // namespace detail

template <class... Parts>
void debug(const Parts&... parts) {
  if (level() <= Level::kDebug) write(Level::kDebug, detail::concat(parts...));
}
template <class... Parts>
void info(const Parts&... parts) {
  if (level() <= Level::kInfo) write(Level::kInfo, detail::concat(parts...));
}
template <class... Parts>
void warn(const Parts&... parts) {
  if (level() <= Level::kWarn) write(Level::kWarn, detail::concat(parts...));
}
template <class... Parts>
void error(const Parts&... parts) {
  write(Level::kError, detail::concat(parts...));
}

}  // namespace foothold::log
