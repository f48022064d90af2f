#include "foothold/common/log.hpp"

#include <sys/time.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <mutex>

namespace foothold::log {
namespace {

Level level_from_environment() {
  Level level = Level::kInfo;
  if (const char* text = std::getenv("FOOTHOLD_LOG")) parse_level(text, &level);
  return level;
}

struct State {
  std::mutex mutex;
  std::string program = "foothold";
  Sink sink;
};

State& state() {
  static State s;
  return s;
}

std::atomic<int>& level_storage() {
  static std::atomic<int> value(static_cast<int>(level_from_environment()));
  return value;
}

char level_letter(Level level) {
  switch (level) {
    case Level::kDebug: return 'D';
    case Level::kInfo: return 'I';
    case Level::kWarn: return 'W';
    case Level::kError: return 'E';
  }
  return '?';
}

}  // namespace

void set_program_name(const std::string& name) {
  std::lock_guard<std::mutex> lock(state().mutex);
  state().program = name;
}

const std::string& program_name() { return state().program; }

void set_level(Level level) { level_storage() = static_cast<int>(level); }
Level level() { return static_cast<Level>(level_storage().load(std::memory_order_relaxed)); }

bool parse_level(const std::string& text, Level* level) {
  if (text == "debug") *level = Level::kDebug;
  else if (text == "info") *level = Level::kInfo;
  else if (text == "warn" || text == "warning") *level = Level::kWarn;
  else if (text == "error") *level = Level::kError;
  else return false;
  return true;
}

void set_sink(Sink sink) {
  std::lock_guard<std::mutex> lock(state().mutex);
  state().sink = std::move(sink);
}

void write(Level level, const std::string& message) {
  timeval now{};
  gettimeofday(&now, nullptr);
  std::tm utc{};
  gmtime_r(&now.tv_sec, &utc);
  char stamp[64];
  std::snprintf(stamp, sizeof stamp, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", utc.tm_year + 1900,
                utc.tm_mon + 1, utc.tm_mday, utc.tm_hour, utc.tm_min, utc.tm_sec,
                static_cast<int>(now.tv_usec / 1000));

  std::string flat = message;
  for (char& c : flat) {
    if (c == '\n' || c == '\r') c = ' ';
  }

  std::lock_guard<std::mutex> lock(state().mutex);
  std::string line = std::string(stamp) + ' ' + level_letter(level) + ' ' + state().program + ": " + flat;
  if (state().sink) {
    state().sink(level, line);
    return;
  }
  line += '\n';
  std::fwrite(line.data(), 1, line.size(), stderr);
  std::fflush(stderr);
}

}  // namespace foothold::log
