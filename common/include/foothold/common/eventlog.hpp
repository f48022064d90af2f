// LCM event logs (.lcmlog, the lcm-logger format) for one-shot modes: read events, decode
// them with the same checks as live messages, write new logs.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "foothold/common/lcm_decode.hpp"

namespace lcm {
class LogFile;
}

namespace foothold {

struct LogEvent {
  int64_t timestamp = 0;  // when the logger received it, microseconds
  std::string channel;
  std::vector<uint8_t> data;

  template <class Msg>
  Msg decode() const {
    Msg msg;
    decode_message(data.data(), data.size(), &msg);
    return msg;
  }
};

class LogReader {
 public:
  /// Throws std::runtime_error "PATH: cannot open LCM log" when it cannot be read.
  explicit LogReader(const std::string& path);
  ~LogReader();
  /// The next event, false at the end of the log.
  bool next(LogEvent* event);
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::unique_ptr<lcm::LogFile> file_;
};

class LogWriter {
 public:
  /// Throws std::runtime_error "PATH: cannot create LCM log".
  explicit LogWriter(const std::string& path);
  ~LogWriter();
  void write_raw(const std::string& channel, int64_t timestamp, const void* data, std::size_t size);
  template <class Msg>
  void write(const std::string& channel, int64_t timestamp, const Msg& msg) {
    std::vector<uint8_t> buffer(static_cast<std::size_t>(msg.getEncodedSize()));
    msg.encode(buffer.data(), 0, static_cast<int>(buffer.size()));
    write_raw(channel, timestamp, buffer.data(), buffer.size());
  }

 private:
  std::string path_;
  std::unique_ptr<lcm::LogFile> file_;
};

}  // namespace foothold
