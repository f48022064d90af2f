// Runs one script of the config against a SheriffModel, one step at a time: actions apply
// at once, waits hold the script until the model's statuses match or the time passes,
// run_script runs another script to its end before continuing. The whole run fails when it
// takes longer than timeout_s, naming the action and the command it was waiting for.
#pragma once

#include <string>
#include <vector>

#include "foothold/procman/config.hpp"
#include "foothold/procman/sheriff_model.hpp"

namespace foothold::procman {

struct ScriptOptions {
  double timeout_s = 60.0;  // for the whole script, nested scripts included
  static ScriptOptions Defaults() { return {}; }
};

class ScriptRunner {
 public:
  enum class State { kRunning, kDone, kFailed };

  /// Throws std::invalid_argument when `config` has no script `name`.
  ScriptRunner(const Config& config, const std::string& name, ScriptOptions options = {});

  /// Advances as far as it can at `now_s` (monotonic seconds; the first call starts the clock).
  State step(SheriffModel* model, double now_s);
  State state() const { return state_; }
  /// Why it failed (kFailed), e.g. `timed out after 60 s at line 12: wait cmd "x" status
  /// "running": "x" on robot is stopped (error)`.
  const std::string& failure() const { return failure_; }
  /// The action it is at, as text ("line 12: wait ms 500").
  std::string current() const;

 private:
  struct Frame {
    const Script* script;
    std::size_t next;
  };
  bool waiting_done(const ScriptAction& a, SheriffModel* model, double now_s, std::string* blocking);

  const Config& config_;
  ScriptOptions options_;
  std::vector<Frame> stack_;
  State state_ = State::kRunning;
  std::string failure_;
  double started_s_ = -1;
  const ScriptAction* waiting_ = nullptr;  // the action whose wait holds the script
  double wait_until_s_ = 0;
};

std::string describe(const ScriptAction& action);

}  // namespace foothold::procman
