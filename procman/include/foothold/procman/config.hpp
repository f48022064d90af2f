// The sheriff's deployment file (bot-procman-sheriff .pmd grammar, see INTERFACES.md):
// commands with their host, nested groups, and scripts. Parsing checks everything a
// sheriff would otherwise discover at run time (unknown names in scripts, run_script
// cycles, bad signal numbers) and reports it with the line and column.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace foothold::procman {

/// One `cmd` block.
struct CommandConfig {
  std::string name;                 // unique in the whole file
  std::string exec;                 // exec string, expanded on the deputy
  std::string host;                 // the deputy that runs it
  std::string group;                // slash-separated group path, "" at top level
  bool auto_respawn = false;
  int stop_signal = 2;              // SIGINT
  double stop_time_allowed_s = 7.0; // before SIGKILL
  int line = 0;                     // where the block starts
};

enum class TargetKind { kCommand, kGroup, kEverything };
enum class WaitStatus { kNone, kRunning, kStopped };

struct ScriptAction {
  enum class Kind { kStart, kStop, kRestart, kWaitMs, kWaitStatus, kRunScript };
  Kind kind = Kind::kStart;
  TargetKind target = TargetKind::kEverything;
  std::string name;                      // command, group or script name
  WaitStatus wait = WaitStatus::kNone;   // start/stop/restart: optional; kWaitStatus: the status
  int wait_ms = 0;                       // kWaitMs
  int line = 0;
  int column = 0;
};

struct Script {
  std::string name;
  std::vector<ScriptAction> actions;
  int line = 0;
};

struct Config {
  std::vector<CommandConfig> commands;  // in file order
  std::vector<Script> scripts;

  const CommandConfig* find_command(const std::string& name) const;
  const Script* find_script(const std::string& name) const;
  /// True when some command is in group `path` or one of its subgroups.
  bool has_group(const std::string& path) const;
  /// Hosts in order of first appearance.
  std::vector<std::string> hosts() const;
};

/// True when a command of group `command_group` belongs to group `path` (itself or nested).
bool group_contains(const std::string& path, const std::string& command_group);

class ConfigError : public std::runtime_error {
 public:
  ConfigError(const std::string& source, int line, int column, const std::string& message);
  int line() const { return line_; }
  int column() const { return column_; }
  const std::string& message() const { return message_; }

 private:
  int line_;
  int column_;
  std::string message_;
};

/// Parses a whole file's text. Throws ConfigError("source:line:column: message") at the first
/// problem; lines and columns start at 1.
Config parse_config(const std::string& text, const std::string& source = "<config>");
/// Reads and parses `path`; an unreadable file is a ConfigError at line 0.
Config load_config(const std::string& path);

const char* to_string(WaitStatus status);

}  // namespace foothold::procman
