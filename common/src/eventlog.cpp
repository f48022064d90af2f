#include "foothold/common/eventlog.hpp"

#include <lcm/lcm-cpp.hpp>

#include <stdexcept>

namespace foothold {

LogReader::LogReader(const std::string& path) : path_(path) {
  file_ = std::make_unique<lcm::LogFile>(path, "r");
  if (!file_->good()) throw std::runtime_error(path + ": cannot open LCM log");
}

LogReader::~LogReader() = default;

bool LogReader::next(LogEvent* event) {
  const lcm::LogEvent* raw = file_->readNextEvent();
  if (!raw) return false;
  event->timestamp = raw->timestamp;
  event->channel = raw->channel;
  const auto* bytes = static_cast<const uint8_t*>(raw->data);
  event->data.assign(bytes, bytes + raw->datalen);
  return true;
}

LogWriter::LogWriter(const std::string& path) : path_(path) {
  file_ = std::make_unique<lcm::LogFile>(path, "w");
  if (!file_->good()) throw std::runtime_error(path + ": cannot create LCM log");
}

LogWriter::~LogWriter() = default;

void LogWriter::write_raw(const std::string& channel, int64_t timestamp, const void* data,
                          std::size_t size) {
  lcm::LogEvent event;
  event.eventnum = 0;
  event.timestamp = timestamp;
  event.channel = channel;
  event.datalen = static_cast<int32_t>(size);
  event.data = const_cast<void*>(data);
  if (file_->writeEvent(&event) != 0) throw std::runtime_error(path_ + ": write failed");
}

}  // namespace foothold
