// A deputy without the network: the Reconciler's decisions carried out on real processes,
// output captured from each command's pty and batched, /proc sampled for reports. The LCM
// main (procman-deputy) feeds it orders and publishes what it reports; tests drive it
// directly.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "foothold/procman/exec_string.hpp"
#include "foothold/procman/proc_info.hpp"
#include "foothold/procman/reconciler.hpp"

namespace foothold::procman {

struct DeputyOptions {
  ReconcilerOptions reconciler;
  double output_flush_s = 0.010;           // output waits at most this long before it is sent
  std::size_t output_flush_bytes = 4096;   // ... or is sent once this much is pending
  double session_poll_s = 0.010;           // how often to look for leftover processes of a stopping command
  VariableLookup variables = environment_lookup();  // for ${VAR} in exec strings
  static DeputyOptions Defaults() { return {}; }
};

/// One command as reported to the sheriff (deputy_cmd2_t).
struct CommandReport {
  int32_t sheriff_id = 0;
  CommandSpec spec;
  pid_t pid = 0;             // 0 when not running
  int32_t actual_runid = 0;
  int32_t exit_code = 0;     // wait() status of the last run
  float cpu_usage = 0;       // fraction of one core since the previous report, whole command
  int64_t mem_vsize_bytes = 0;
  int64_t mem_rss_bytes = 0;
  int respawns = 0;
};

struct HostReport {
  double cpu_load = 0;  // 0..1
  HostMemory memory;
  std::vector<CommandReport> commands;
};

struct DeputyEvent {
  enum class Kind { kStarted, kRespawned, kStartFailed, kExited, kSignalled, kForgotten };
  Kind kind = Kind::kStarted;
  int32_t sheriff_id = 0;
  std::string name;
  pid_t pid = 0;
  int value = 0;         // kExited: wait status; kSignalled: the signal
  std::string detail;    // kStartFailed: why
};

class DeputyCore {
 public:
  using OutputHandler = std::function<void(int32_t sheriff_id, const std::string& text)>;
  using EventHandler = std::function<void(const DeputyEvent&)>;

  /// Installs the SIGCHLD handler and makes this process a child subreaper. One per process.
  DeputyCore(DeputyOptions options, OutputHandler on_output, EventHandler on_event = nullptr);
  /// Kills (SIGKILL) whatever is still running: call stop_all() first for a clean stop.
  ~DeputyCore();
  DeputyCore(const DeputyCore&) = delete;
  DeputyCore& operator=(const DeputyCore&) = delete;

  /// The sheriff's full list of commands for this deputy.
  void set_orders(const std::vector<Order>& orders);

  /// Waits up to `timeout_s` for child exits, output or timers (and for `extra_fd` to become
  /// readable, when >= 0: *extra_ready tells), and acts on them. Returns true when the state
  /// the sheriff sees changed (a start, an exit, a forgotten command).
  bool poll(double timeout_s, int extra_fd = -1, bool* extra_ready = nullptr);

  /// Stops every command (stop signal, SIGKILL after its stop_time_allowed) and waits until
  /// all their processes are gone.
  void stop_all();

  /// Samples /proc: CPU since the previous call, memory, host load.
  HostReport report();

  const Reconciler& reconciler() const { return reconciler_; }
  /// True when no command has a live process.
  bool all_stopped() const;

 private:
  struct Runtime {
    int pty_fd = -1;
    std::string pending;            // output not yet handed to on_output
    double pending_since_s = 0;
    uint64_t last_cpu_ticks = 0;
    double last_sample_s = -1;
    // While stopping: the signal sent last and who got it. A process that appears after it
    // (a shell that forks its command as the stop arrives) gets it too.
    int stop_signal = 0;
    std::set<pid_t> signalled;
  };

  bool reap_children(double now_s);
  void read_output(int32_t id, Runtime* rt, double now_s);
  void flush_output(int32_t id, Runtime* rt);
  void close_pty(int32_t id, Runtime* rt);
  bool check_sessions(double now_s);
  bool execute(const std::vector<Action>& actions, double now_s);
  void emit(DeputyEvent::Kind kind, int32_t id, pid_t pid, int value, const std::string& detail = "");

  DeputyOptions options_;
  OutputHandler on_output_;
  EventHandler on_event_;
  Reconciler reconciler_;
  std::map<int32_t, Runtime> runtime_;
  std::map<pid_t, int32_t> leaders_;  // live leader pid -> command
  CpuLoadMeter cpu_meter_;
};

/// Monotonic seconds (the clock of every *_s time in the deputy).
double monotonic_s();

}  // namespace foothold::procman
