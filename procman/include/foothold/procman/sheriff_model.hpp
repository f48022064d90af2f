// The sheriff's view of the deployment: for every configured command, what the sheriff wants
// (desired_runid, force_quit) and what its deputy last reported. It turns start/stop/restart
// into run-id arithmetic and produces each deputy's full orders; it does no I/O.
//
// A sheriff that starts while commands already run (an earlier sheriff left, or several
// sheriffs take turns) adopts them: it sends a deputy no orders before it has heard from it,
// and on that first report takes each known command's sheriff_id and run id, so that
// nothing restarts. start/stop/restart given before that are applied on adoption.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "foothold/procman/config.hpp"
#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/reconciler.hpp"

namespace foothold::procman {

enum class CommandStatus {
  kUnknown,     // its deputy has not reported (or was lost)
  kStarting,    // asked to run, not running yet
  kRunning,
  kRestarting,  // running, a new run asked for
  kStopping,    // running, asked to stop
  kStopped,     // not running, last exit 0 (or never ran)
  kStoppedError // not running, last run exited non-zero or by a signal
};
const char* to_string(CommandStatus status);
/// Whether `status` satisfies a script wait for `wanted`.
bool status_matches(CommandStatus status, WaitStatus wanted);

/// One deputy's report (info2_t), as the sheriff uses it.
struct DeputyReport {
  std::string host;
  HostReport host_report;
};

struct SheriffOptions {
  double deputy_lost_after_s = 5.0;  // no report for this long: statuses become unknown
  static SheriffOptions Defaults() { return {}; }
};

struct SheriffCommand {
  CommandConfig config;
  int32_t sheriff_id = 0;        // assigned on adoption
  int32_t desired_runid = 0;
  bool force_quit = false;
  bool reported = false;         // the deputy's last report includes it
  CommandReport last;            // valid when reported
  int restarts = 0;              // new pids seen after the first
  enum class Pending { kNone, kStart, kStop, kRestart } pending = Pending::kNone;
};

struct DeputyView {
  std::string name;
  bool heard = false;
  double last_report_s = 0;
  HostReport last;
};

class SheriffModel {
 public:
  SheriffModel(const Config& config, SheriffOptions options = {});

  /// Apply to the commands selected by (kind, name); unknown names throw std::invalid_argument.
  void start(TargetKind kind, const std::string& name);
  void stop(TargetKind kind, const std::string& name);
  void restart(TargetKind kind, const std::string& name);

  /// A deputy's report, received at `now_s` (monotonic).
  void on_report(const DeputyReport& report, double now_s);

  /// The full command list for `deputy`; empty optional until it has been heard from.
  std::optional<std::vector<Order>> orders_for(const std::string& deputy) const;

  CommandStatus status(const SheriffCommand& command, double now_s) const;
  /// True when every selected command's status matches `wanted`; `blocking` names one that does not.
  bool all_match(TargetKind kind, const std::string& name, WaitStatus wanted, double now_s,
                 std::string* blocking = nullptr) const;

  std::vector<const SheriffCommand*> select(TargetKind kind, const std::string& name) const;
  const std::vector<SheriffCommand>& commands() const { return commands_; }
  const std::map<std::string, DeputyView>& deputies() const { return deputies_; }
  bool deputy_alive(const std::string& name, double now_s) const;
  /// Increments whenever what the sheriff wants changes: the glue sends orders at once then.
  uint64_t revision() const { return revision_; }

 private:
  std::vector<SheriffCommand*> select_mutable(TargetKind kind, const std::string& name);
  void apply(SheriffCommand* c, SheriffCommand::Pending op);
  void adopt(DeputyView* deputy, const HostReport& report);

  SheriffOptions options_;
  std::vector<SheriffCommand> commands_;
  std::map<std::string, DeputyView> deputies_;
  uint64_t revision_ = 0;
};

}  // namespace foothold::procman
