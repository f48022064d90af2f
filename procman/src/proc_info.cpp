#include "foothold/procman/proc_info.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <sstream>

namespace foothold::procman {

namespace {

std::optional<std::string> read_text(const std::string& path) {
  std::ifstream in(path);
  if (!in) return std::nullopt;
  std::stringstream buffer;
  buffer << in.rdbuf();
  return buffer.str();
}

long page_size() {
  static const long size = sysconf(_SC_PAGESIZE);
  return size;
}

}  // namespace

std::optional<ProcessStat> parse_process_stat(const std::string& line, long page_size_bytes) {
  // A deputy scans every process several times a second while commands stop: this walks the
  // line once, without building strings per field.
  const std::size_t open = line.find('(');
  const std::size_t close = line.rfind(')');
  if (open == std::string::npos || close == std::string::npos || close < open) return std::nullopt;
  ProcessStat s;
  s.pid = static_cast<pid_t>(std::strtol(line.c_str(), nullptr, 10));
  // Fields after the command name, numbered as in proc(5): 3 is the state.
  const char* p = line.c_str() + close + 1;
  const char* end = line.c_str() + line.size();
  uint64_t field[25] = {0};
  int index = 3;
  while (p < end && index <= 24) {
    while (p < end && *p == ' ') ++p;
    if (p >= end) break;
    if (index == 3) {
      s.state = *p;
    } else {
      field[index] = std::strtoull(p, nullptr, 10);
    }
    while (p < end && *p != ' ' && *p != '\n') ++p;
    ++index;
  }
  if (index <= 24) return std::nullopt;
  s.ppid = static_cast<pid_t>(field[4]);
  s.pgid = static_cast<pid_t>(field[5]);
  s.sid = static_cast<pid_t>(field[6]);
  s.cpu_ticks = field[14] + field[15];
  s.vsize_bytes = field[23];
  s.rss_bytes = field[24] * static_cast<uint64_t>(page_size_bytes);
  return s;
}

std::optional<ProcessStat> read_process_stat(pid_t pid) {
  char path[64];
  std::snprintf(path, sizeof path, "/proc/%d/stat", static_cast<int>(pid));
  const int fd = open(path, O_RDONLY | O_CLOEXEC);
  if (fd < 0) return std::nullopt;
  char buffer[1024];
  const ssize_t n = read(fd, buffer, sizeof buffer - 1);
  close(fd);
  if (n <= 0) return std::nullopt;
  return parse_process_stat(std::string(buffer, static_cast<std::size_t>(n)), page_size());
}

std::vector<ProcessStat> read_all_process_stats() {
  std::vector<ProcessStat> out;
  DIR* dir = opendir("/proc");
  if (!dir) return out;
  while (dirent* entry = readdir(dir)) {
    char* end = nullptr;
    const long pid = std::strtol(entry->d_name, &end, 10);
    if (pid <= 0 || *end != '\0') continue;
    if (auto stat = read_process_stat(static_cast<pid_t>(pid))) out.push_back(*stat);
  }
  closedir(dir);
  return out;
}

std::vector<pid_t> command_processes(const std::vector<ProcessStat>& table, pid_t leader) {
  std::multimap<pid_t, pid_t> children;
  for (const ProcessStat& p : table) children.emplace(p.ppid, p.pid);
  std::map<pid_t, const ProcessStat*> by_pid;
  for (const ProcessStat& p : table) by_pid[p.pid] = &p;

  std::vector<pid_t> out;
  std::vector<pid_t> todo;
  std::map<pid_t, bool> seen;
  for (const ProcessStat& p : table)
    if (p.sid == leader || p.pid == leader) todo.push_back(p.pid);
  while (!todo.empty()) {
    const pid_t pid = todo.back();
    todo.pop_back();
    if (seen[pid]) continue;
    seen[pid] = true;
    auto it = by_pid.find(pid);
    if (it != by_pid.end() && it->second->state != 'Z') out.push_back(pid);
    auto range = children.equal_range(pid);
    for (auto c = range.first; c != range.second; ++c) todo.push_back(c->second);
  }
  return out;
}

std::optional<HostCpuTimes> parse_proc_stat(const std::string& text) {
  std::istringstream in(text);
  std::string label;
  in >> label;
  if (label != "cpu") return std::nullopt;
  // user nice system idle iowait irq softirq steal (guest time is already in user).
  uint64_t v[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int n = 0;
  for (; n < 8 && (in >> v[n]); ++n) {
  }
  if (n < 4) return std::nullopt;
  HostCpuTimes t;
  for (int i = 0; i < n; ++i) t.total += v[i];
  t.busy = t.total - v[3] - (n > 4 ? v[4] : 0);
  return t;
}

std::optional<HostCpuTimes> read_host_cpu_times() {
  auto text = read_text("/proc/stat");
  if (!text) return std::nullopt;
  return parse_proc_stat(*text);
}

std::optional<HostMemory> parse_meminfo(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  std::map<std::string, int64_t> kib;
  while (std::getline(in, line)) {
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    kib[line.substr(0, colon)] = std::strtoll(line.c_str() + colon + 1, nullptr, 10);
  }
  if (!kib.count("MemTotal")) return std::nullopt;
  HostMemory m;
  m.total_bytes = kib["MemTotal"] * 1024;
  m.free_bytes = (kib.count("MemAvailable") ? kib["MemAvailable"] : kib["MemFree"]) * 1024;
  m.swap_total_bytes = kib["SwapTotal"] * 1024;
  m.swap_free_bytes = kib["SwapFree"] * 1024;
  return m;
}

std::optional<HostMemory> read_host_memory() {
  auto text = read_text("/proc/meminfo");
  if (!text) return std::nullopt;
  return parse_meminfo(*text);
}

double CpuLoadMeter::update(const HostCpuTimes& now) {
  double load = 0.0;
  if (last_ && now.total > last_->total) {
    load = (static_cast<double>(now.busy) - static_cast<double>(last_->busy)) /
           static_cast<double>(now.total - last_->total);
  }
  last_ = now;
  return load < 0 ? 0.0 : load > 1 ? 1.0 : load;
}

}  // namespace foothold::procman
