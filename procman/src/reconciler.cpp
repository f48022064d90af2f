#include "foothold/procman/reconciler.hpp"

#include <signal.h>

#include <algorithm>
#include <limits>
#include <set>

namespace foothold::procman {

Reconciler::Reconciler(ReconcilerOptions options) : options_(options) {}

const CommandState* Reconciler::find(int32_t sheriff_id) const {
  auto it = commands_.find(sheriff_id);
  return it == commands_.end() ? nullptr : &it->second;
}

void Reconciler::set_orders(const std::vector<Order>& orders) {
  std::set<int32_t> present;
  for (const Order& order : orders) {
    present.insert(order.sheriff_id);
    auto [it, inserted] = commands_.try_emplace(order.sheriff_id);
    CommandState& c = it->second;
    if (inserted) {
      c.sheriff_id = order.sheriff_id;
      c.respawn_backoff_s = options_.respawn_backoff_min_s;
    }
    // A changed exec string takes effect at the next start, as with the original deputy.
    c.spec = order.spec;
    c.desired_runid = order.desired_runid;
    c.force_quit = order.force_quit;
    c.in_orders = true;
    if (c.force_quit) c.respawn_due_s = -1;
  }
  for (auto& [id, c] : commands_) {
    if (!present.count(id)) {
      c.in_orders = false;
      c.respawn_due_s = -1;
    }
  }
}

void Reconciler::on_started(int32_t sheriff_id, pid_t pid, double now_s) {
  auto it = commands_.find(sheriff_id);
  if (it == commands_.end()) return;
  CommandState& c = it->second;
  c.state = RunState::kRunning;
  c.leader = pid;
  c.leader_alive = true;
  c.started_s = now_s;
  c.kill_sent = false;
  c.stop_requested = false;
  c.respawn_due_s = -1;
}

void Reconciler::on_start_failed(int32_t sheriff_id, double now_s) {
  auto it = commands_.find(sheriff_id);
  if (it == commands_.end()) return;
  it->second.exit_status = 127 << 8;
  it->second.started_s = now_s;
  finish_run(&it->second, now_s);
}

void Reconciler::on_leader_exited(int32_t sheriff_id, int wait_status, bool others_alive, double now_s) {
  auto it = commands_.find(sheriff_id);
  if (it == commands_.end()) return;
  CommandState& c = it->second;
  c.exit_status = wait_status;
  c.leader_alive = false;
  if (!others_alive) finish_run(&c, now_s);
}

void Reconciler::on_all_exited(int32_t sheriff_id, double now_s) {
  auto it = commands_.find(sheriff_id);
  if (it == commands_.end() || it->second.state == RunState::kStopped) return;
  finish_run(&it->second, now_s);
}

void Reconciler::finish_run(CommandState* c, double now_s) {
  const bool wants_respawn = c->spec.auto_respawn && !c->stop_requested && !c->force_quit &&
                             c->in_orders && c->actual_runid == c->desired_runid;
  c->state = RunState::kStopped;
  c->leader = 0;
  c->leader_alive = false;
  c->kill_sent = false;
  c->respawn_due_s = -1;
  if (!wants_respawn) return;
  const bool quick_death = now_s - c->started_s < options_.quick_death_s;
  if (!quick_death) c->respawn_backoff_s = options_.respawn_backoff_min_s;
  c->respawn_due_s = now_s + c->respawn_backoff_s;
  if (quick_death) c->respawn_backoff_s = std::min(2 * c->respawn_backoff_s, options_.respawn_backoff_max_s);
}

std::vector<Action> Reconciler::plan(double now_s) {
  std::vector<Action> actions;
  for (auto it = commands_.begin(); it != commands_.end();) {
    CommandState& c = it->second;
    const int32_t id = it->first;
    switch (c.state) {
      case RunState::kStopped:
        if (!c.in_orders) {
          actions.push_back({Action::Kind::kForget, id, 0});
          it = commands_.erase(it);
          continue;
        }
        if (!c.force_quit && c.actual_runid != c.desired_runid) {
          // A new run requested by the sheriff starts with a fresh back-off.
          c.actual_runid = c.desired_runid;
          c.respawn_backoff_s = options_.respawn_backoff_min_s;
          actions.push_back({Action::Kind::kStart, id, 0});
        } else if (c.respawn_due_s >= 0 && now_s >= c.respawn_due_s) {
          c.respawn_due_s = -1;
          ++c.respawns;
          actions.push_back({Action::Kind::kStart, id, 0, true});
        }
        break;
      case RunState::kRunning:
        // The leader exited by itself but left processes behind: they get the same
        // treatment as a stop, so the command ends as one.
        if (!c.in_orders || c.force_quit || c.actual_runid != c.desired_runid || !c.leader_alive) {
          c.state = RunState::kStopping;
          c.stop_requested = c.leader_alive;
          c.stop_deadline_s = now_s + c.spec.stop_time_allowed_s;
          actions.push_back({Action::Kind::kSignal, id, c.spec.stop_signal});
        }
        break;
      case RunState::kStopping:
        if (!c.kill_sent && now_s >= c.stop_deadline_s) {
          c.kill_sent = true;
          actions.push_back({Action::Kind::kSignal, id, SIGKILL});
        }
        break;
    }
    ++it;
  }
  return actions;
}

double Reconciler::next_deadline_s() const {
  double next = std::numeric_limits<double>::infinity();
  for (const auto& [id, c] : commands_) {
    if (c.state == RunState::kStopped && c.respawn_due_s >= 0) next = std::min(next, c.respawn_due_s);
    if (c.state == RunState::kStopping && !c.kill_sent) next = std::min(next, c.stop_deadline_s);
  }
  return next;
}

}  // namespace foothold::procman
