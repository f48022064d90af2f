#include "foothold/procman/sheriff_model.hpp"

#include <algorithm>
#include <stdexcept>

namespace foothold::procman {

const char* to_string(CommandStatus status) {
  switch (status) {
    case CommandStatus::kUnknown: return "unknown";
    case CommandStatus::kStarting: return "starting";
    case CommandStatus::kRunning: return "running";
    case CommandStatus::kRestarting: return "restarting";
    case CommandStatus::kStopping: return "stopping";
    case CommandStatus::kStopped: return "stopped";
    case CommandStatus::kStoppedError: return "stopped (error)";
  }
  return "?";
}

bool status_matches(CommandStatus status, WaitStatus wanted) {
  switch (wanted) {
    case WaitStatus::kRunning: return status == CommandStatus::kRunning;
    case WaitStatus::kStopped: return status == CommandStatus::kStopped || status == CommandStatus::kStoppedError;
    case WaitStatus::kNone: return true;
  }
  return false;
}

SheriffModel::SheriffModel(const Config& config, SheriffOptions options) : options_(options) {
  for (const CommandConfig& c : config.commands) {
    SheriffCommand s;
    s.config = c;
    commands_.push_back(std::move(s));
    DeputyView& d = deputies_[c.host];
    d.name = c.host;
  }
}

namespace {

bool selected(const SheriffCommand& c, TargetKind kind, const std::string& name) {
  return kind == TargetKind::kEverything || (kind == TargetKind::kCommand && c.config.name == name) ||
         (kind == TargetKind::kGroup && group_contains(name, c.config.group));
}

[[noreturn]] void no_such(TargetKind kind, const std::string& name) {
  throw std::invalid_argument(std::string(kind == TargetKind::kCommand ? "no command \"" : "no group \"") + name +
                              "\"");
}

}  // namespace

std::vector<const SheriffCommand*> SheriffModel::select(TargetKind kind, const std::string& name) const {
  std::vector<const SheriffCommand*> out;
  for (const SheriffCommand& c : commands_)
    if (selected(c, kind, name)) out.push_back(&c);
  if (out.empty() && kind != TargetKind::kEverything) no_such(kind, name);
  return out;
}

std::vector<SheriffCommand*> SheriffModel::select_mutable(TargetKind kind, const std::string& name) {
  std::vector<SheriffCommand*> out;
  for (SheriffCommand& c : commands_)
    if (selected(c, kind, name)) out.push_back(&c);
  if (out.empty() && kind != TargetKind::kEverything) no_such(kind, name);
  return out;
}

void SheriffModel::apply(SheriffCommand* c, SheriffCommand::Pending op) {
  if (!deputies_[c->config.host].heard) {
    // Nothing known yet of what runs there: remember the intent for adoption.
    c->pending = op;
    ++revision_;
    return;
  }
  const bool running = c->reported && c->last.pid > 0;
  switch (op) {
    case SheriffCommand::Pending::kStart:
      // Starting what already runs must not restart it.
      if (running && !c->force_quit && c->desired_runid == c->last.actual_runid) return;
      if (!running || c->force_quit) ++c->desired_runid;
      c->force_quit = false;
      break;
    case SheriffCommand::Pending::kRestart:
      ++c->desired_runid;
      c->force_quit = false;
      break;
    case SheriffCommand::Pending::kStop:
      if (c->force_quit) return;
      c->force_quit = true;
      break;
    case SheriffCommand::Pending::kNone:
      return;
  }
  ++revision_;
}

void SheriffModel::start(TargetKind kind, const std::string& name) {
  for (SheriffCommand* c : select_mutable(kind, name)) apply(c, SheriffCommand::Pending::kStart);
}
void SheriffModel::stop(TargetKind kind, const std::string& name) {
  for (SheriffCommand* c : select_mutable(kind, name)) apply(c, SheriffCommand::Pending::kStop);
}
void SheriffModel::restart(TargetKind kind, const std::string& name) {
  for (SheriffCommand* c : select_mutable(kind, name)) apply(c, SheriffCommand::Pending::kRestart);
}

void SheriffModel::adopt(DeputyView* deputy, const HostReport& report) {
  int32_t next_id = 1;
  for (const CommandReport& r : report.commands) next_id = std::max(next_id, r.sheriff_id + 1);
  for (SheriffCommand& c : commands_) {
    if (c.config.host != deputy->name) continue;
    const CommandReport* mine = nullptr;
    for (const CommandReport& r : report.commands)
      if (r.spec.name == c.config.name) mine = &r;
    if (mine) {
      c.sheriff_id = mine->sheriff_id;
      c.desired_runid = mine->actual_runid;
      c.force_quit = false;
      c.reported = true;
      c.last = *mine;
    } else {
      c.sheriff_id = next_id++;
      c.desired_runid = 0;
      c.force_quit = false;
    }
  }
  deputy->heard = true;
  for (SheriffCommand& c : commands_) {
    if (c.config.host != deputy->name || c.pending == SheriffCommand::Pending::kNone) continue;
    const SheriffCommand::Pending op = c.pending;
    c.pending = SheriffCommand::Pending::kNone;
    apply(&c, op);
  }
  ++revision_;
}

void SheriffModel::on_report(const DeputyReport& report, double now_s) {
  auto it = deputies_.find(report.host);
  if (it == deputies_.end()) {
    // A deputy the config does not mention: shown, never ordered.
    DeputyView view;
    view.name = report.host;
    it = deputies_.emplace(report.host, view).first;
  }
  DeputyView& deputy = it->second;
  if (!deputy.heard) adopt(&deputy, report.host_report);
  deputy.last_report_s = now_s;
  deputy.last = report.host_report;
  for (SheriffCommand& c : commands_) {
    if (c.config.host != deputy.name) continue;
    const CommandReport* mine = nullptr;
    for (const CommandReport& r : report.host_report.commands)
      if (r.sheriff_id == c.sheriff_id) mine = &r;
    if (!mine) {
      c.reported = false;
      continue;
    }
    if (mine->pid > 0 && c.reported && c.last.pid > 0 && mine->pid != c.last.pid) ++c.restarts;
    if (mine->pid > 0 && c.reported && c.last.pid == 0 && c.last.actual_runid == mine->actual_runid) ++c.restarts;
    c.reported = true;
    c.last = *mine;
  }
}

std::optional<std::vector<Order>> SheriffModel::orders_for(const std::string& deputy) const {
  auto it = deputies_.find(deputy);
  if (it == deputies_.end() || !it->second.heard) return std::nullopt;
  std::vector<Order> out;
  for (const SheriffCommand& c : commands_) {
    if (c.config.host != deputy) continue;
    Order o;
    o.sheriff_id = c.sheriff_id;
    o.spec.exec_str = c.config.exec;
    o.spec.name = c.config.name;
    o.spec.group = c.config.group;
    o.spec.auto_respawn = c.config.auto_respawn;
    o.spec.stop_signal = c.config.stop_signal;
    o.spec.stop_time_allowed_s = c.config.stop_time_allowed_s;
    o.desired_runid = c.desired_runid;
    o.force_quit = c.force_quit;
    out.push_back(std::move(o));
  }
  return out;
}

bool SheriffModel::deputy_alive(const std::string& name, double now_s) const {
  auto it = deputies_.find(name);
  return it != deputies_.end() && it->second.heard && now_s - it->second.last_report_s <= options_.deputy_lost_after_s;
}

CommandStatus SheriffModel::status(const SheriffCommand& c, double now_s) const {
  if (!deputy_alive(c.config.host, now_s)) return CommandStatus::kUnknown;
  if (!c.reported) {
    // The deputy has not acknowledged this command yet.
    return c.desired_runid > 0 && !c.force_quit ? CommandStatus::kStarting : CommandStatus::kStopped;
  }
  const bool running = c.last.pid > 0;
  const bool stopped_ok = c.last.exit_code == 0;
  // A command the sheriff stopped is not in error for dying of the stop signal.
  if (c.force_quit) return running ? CommandStatus::kStopping : CommandStatus::kStopped;
  if (c.last.actual_runid != c.desired_runid) return running ? CommandStatus::kRestarting : CommandStatus::kStarting;
  if (running) return CommandStatus::kRunning;
  return stopped_ok ? CommandStatus::kStopped : CommandStatus::kStoppedError;
}

bool SheriffModel::all_match(TargetKind kind, const std::string& name, WaitStatus wanted, double now_s,
                             std::string* blocking) const {
  for (const SheriffCommand* c : select(kind, name)) {
    const CommandStatus s = status(*c, now_s);
    if (!status_matches(s, wanted)) {
      if (blocking) *blocking = "\"" + c->config.name + "\" on " + c->config.host + " is " + to_string(s);
      return false;
    }
  }
  return true;
}

}  // namespace foothold::procman
