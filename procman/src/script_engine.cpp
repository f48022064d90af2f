#include "foothold/procman/script_engine.hpp"

#include <cstdio>
#include <stdexcept>

namespace foothold::procman {

namespace {

std::string target_text(const ScriptAction& a) {
  switch (a.target) {
    case TargetKind::kEverything: return "everything";
    case TargetKind::kCommand: return "cmd \"" + a.name + "\"";
    case TargetKind::kGroup: return "group \"" + a.name + "\"";
  }
  return "";
}

}  // namespace

std::string describe(const ScriptAction& a) {
  std::string out = "line " + std::to_string(a.line) + ": ";
  switch (a.kind) {
    case ScriptAction::Kind::kStart:
    case ScriptAction::Kind::kStop:
    case ScriptAction::Kind::kRestart:
      out += a.kind == ScriptAction::Kind::kStart ? "start " : a.kind == ScriptAction::Kind::kStop ? "stop " : "restart ";
      out += target_text(a);
      if (a.wait != WaitStatus::kNone) out += std::string(" wait \"") + to_string(a.wait) + "\"";
      return out;
    case ScriptAction::Kind::kWaitMs: return out + "wait ms " + std::to_string(a.wait_ms);
    case ScriptAction::Kind::kWaitStatus:
      return out + "wait " + target_text(a) + " status \"" + to_string(a.wait) + "\"";
    case ScriptAction::Kind::kRunScript: return out + "run_script \"" + a.name + "\"";
  }
  return out;
}

ScriptRunner::ScriptRunner(const Config& config, const std::string& name, ScriptOptions options)
    : config_(config), options_(options) {
  const Script* script = config.find_script(name);
  if (!script) throw std::invalid_argument("no script \"" + name + "\"");
  stack_.push_back({script, 0});
}

std::string ScriptRunner::current() const {
  if (waiting_) return describe(*waiting_);
  if (stack_.empty()) return "done";
  const Frame& f = stack_.back();
  if (f.next < f.script->actions.size()) return describe(f.script->actions[f.next]);
  return "end of script \"" + f.script->name + "\"";
}

bool ScriptRunner::waiting_done(const ScriptAction& a, SheriffModel* model, double now_s, std::string* blocking) {
  if (a.kind == ScriptAction::Kind::kWaitMs) return now_s >= wait_until_s_;
  return model->all_match(a.target, a.name, a.wait, now_s, blocking);
}

ScriptRunner::State ScriptRunner::step(SheriffModel* model, double now_s) {
  if (state_ != State::kRunning) return state_;
  if (started_s_ < 0) started_s_ = now_s;
  for (;;) {
    if (waiting_) {
      std::string blocking;
      if (!waiting_done(*waiting_, model, now_s, &blocking)) {
        if (now_s - started_s_ > options_.timeout_s) {
          char seconds[32];
          std::snprintf(seconds, sizeof seconds, "%g", options_.timeout_s);
          failure_ = std::string("timed out after ") + seconds + " s at " + describe(*waiting_);
          if (!blocking.empty()) failure_ += ": " + blocking;
          state_ = State::kFailed;
        }
        return state_;
      }
      waiting_ = nullptr;
    }
    if (stack_.empty()) {
      state_ = State::kDone;
      return state_;
    }
    Frame& frame = stack_.back();
    if (frame.next >= frame.script->actions.size()) {
      stack_.pop_back();
      continue;
    }
    const ScriptAction& a = frame.script->actions[frame.next++];
    switch (a.kind) {
      case ScriptAction::Kind::kStart: model->start(a.target, a.name); break;
      case ScriptAction::Kind::kStop: model->stop(a.target, a.name); break;
      case ScriptAction::Kind::kRestart: model->restart(a.target, a.name); break;
      case ScriptAction::Kind::kWaitMs:
        wait_until_s_ = now_s + a.wait_ms * 1e-3;
        waiting_ = &a;
        continue;
      case ScriptAction::Kind::kWaitStatus: waiting_ = &a; continue;
      case ScriptAction::Kind::kRunScript: stack_.push_back({config_.find_script(a.name), 0}); continue;
    }
    if (a.wait != WaitStatus::kNone) waiting_ = &a;
  }
}

}  // namespace foothold::procman
