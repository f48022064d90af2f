// Readers for /proc: per-process CPU time, memory and session membership, host CPU load and
// memory. The parse_* functions take the file's text so tests can feed them fixed contents.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace foothold::procman {

/// The fields of /proc/PID/stat a deputy uses.
struct ProcessStat {
  pid_t pid = 0;
  pid_t ppid = 0;
  pid_t pgid = 0;
  pid_t sid = 0;
  char state = '?';              // R, S, D, Z, T, ...
  uint64_t cpu_ticks = 0;        // utime + stime, in clock ticks (sysconf(_SC_CLK_TCK))
  uint64_t vsize_bytes = 0;
  uint64_t rss_bytes = 0;
};

/// Parses one /proc/PID/stat line (the command name may hold spaces and parentheses).
std::optional<ProcessStat> parse_process_stat(const std::string& line, long page_size_bytes);
std::optional<ProcessStat> read_process_stat(pid_t pid);
/// Every process visible in /proc, zombies included (state 'Z').
std::vector<ProcessStat> read_all_process_stats();

/// The processes that belong to the command whose session leader is `leader`: its session
/// members plus every descendant of `leader` (a child may have left the session), zombies
/// excluded. `leader` itself is included while alive.
std::vector<pid_t> command_processes(const std::vector<ProcessStat>& table, pid_t leader);

/// Aggregate CPU times from the first line of /proc/stat, in ticks.
struct HostCpuTimes {
  uint64_t busy = 0;
  uint64_t total = 0;
};
std::optional<HostCpuTimes> parse_proc_stat(const std::string& text);
std::optional<HostCpuTimes> read_host_cpu_times();

/// /proc/meminfo; free is MemAvailable (what a new process can get), MemFree on old kernels.
struct HostMemory {
  int64_t total_bytes = 0;
  int64_t free_bytes = 0;
  int64_t swap_total_bytes = 0;
  int64_t swap_free_bytes = 0;
};
std::optional<HostMemory> parse_meminfo(const std::string& text);
std::optional<HostMemory> read_host_memory();

/// Host CPU load between successive calls, 0..1 (0 on the first call).
class CpuLoadMeter {
 public:
  double update(const HostCpuTimes& now);

 private:
  std::optional<HostCpuTimes> last_;
};

}  // namespace foothold::procman
