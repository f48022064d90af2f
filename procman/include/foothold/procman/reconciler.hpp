// The deputy's decisions, as a pure state machine: given the sheriff's orders, what it knows
// of each command's processes and the time, which commands to start, signal or forget.
// It performs no system calls; the DeputyCore executes its actions and reports back.
//
// Protocol rules (INTERFACES.md): run a command when it is stopped, actual_runid !=
// desired_runid and not force_quit; stop it when running and (force_quit or the run ids
// differ); stop and forget commands missing from the orders. Stop = stop_signal, then
// SIGKILL after stop_time_allowed. An auto_respawn command that exits by itself is started
// again after a back-off that starts at respawn_backoff_min_s and doubles, up to
// respawn_backoff_max_s, while runs keep ending within quick_death_s.
#pragma once

#include <sys/types.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace foothold::procman {

/// What a command is (command2_t).
struct CommandSpec {
  std::string exec_str;
  std::string name;
  std::string group;
  bool auto_respawn = false;
  int stop_signal = 2;               // SIGINT
  double stop_time_allowed_s = 7.0;  // before SIGKILL
};

/// One command of the sheriff's orders (sheriff_cmd2_t).
struct Order {
  int32_t sheriff_id = 0;
  CommandSpec spec;
  int32_t desired_runid = 0;
  bool force_quit = false;
};

struct ReconcilerOptions {
  double respawn_backoff_min_s = 0.010;
  double respawn_backoff_max_s = 1.0;
  double quick_death_s = 1.0;  // a run shorter than this doubles the back-off
  static ReconcilerOptions Defaults() { return {}; }
};

enum class RunState {
  kStopped,   // no process of this command is alive
  kRunning,   // started, not asked to stop
  kStopping,  // signalled; waiting for every process of the command to end
};

struct CommandState {
  int32_t sheriff_id = 0;
  CommandSpec spec;
  int32_t desired_runid = 0;
  bool force_quit = false;
  bool in_orders = true;     // false: stop, then forget

  int32_t actual_runid = 0;
  RunState state = RunState::kStopped;
  pid_t leader = 0;          // session leader while not kStopped
  bool leader_alive = false; // leader not yet reaped (others of the session may outlive it)
  int exit_status = 0;       // wait() status of the last run's leader
  double started_s = 0;
  double stop_deadline_s = 0;
  bool kill_sent = false;
  bool stop_requested = false;   // this run is ending because the deputy stopped it
  double respawn_backoff_s = 0;
  double respawn_due_s = -1;     // < 0: no respawn scheduled
  int respawns = 0;
};

struct Action {
  enum class Kind { kStart, kSignal, kForget };
  Kind kind = Kind::kStart;
  int32_t sheriff_id = 0;
  int signal = 0;        // kSignal
  bool respawn = false;  // kStart: an auto-respawn, not a run the sheriff asked for
};

class Reconciler {
 public:
  explicit Reconciler(ReconcilerOptions options = {});

  /// Replaces the desired state with the sheriff's full list of commands.
  void set_orders(const std::vector<Order>& orders);

  /// The DeputyCore started the command (after a kStart) as session leader `pid`.
  void on_started(int32_t sheriff_id, pid_t pid, double now_s);
  /// The DeputyCore could not start it (after a kStart); treated as a run that exited 127.
  void on_start_failed(int32_t sheriff_id, double now_s);
  /// The leader was reaped. `others_alive`: processes of its session remain.
  void on_leader_exited(int32_t sheriff_id, int wait_status, bool others_alive, double now_s);
  /// The last process of the command's session is gone (after on_leader_exited).
  void on_all_exited(int32_t sheriff_id, double now_s);

  /// What to do now. kStart actions must be answered with on_started/on_start_failed.
  std::vector<Action> plan(double now_s);
  /// When plan() next has something time-driven to do (respawn, SIGKILL); +inf if never.
  double next_deadline_s() const;

  const std::map<int32_t, CommandState>& commands() const { return commands_; }
  const CommandState* find(int32_t sheriff_id) const;

 private:
  void finish_run(CommandState* c, double now_s);

  ReconcilerOptions options_;
  std::map<int32_t, CommandState> commands_;
};

}  // namespace foothold::procman
