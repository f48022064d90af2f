#include "foothold/procman/deputy_core.hpp"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <system_error>

#include "foothold/procman/process.hpp"

namespace foothold::procman {

double monotonic_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

namespace {

// SIGCHLD wakes poll() through this pipe, so a child's exit is acted on at once.
int g_sigchld_pipe[2] = {-1, -1};

void on_sigchld(int) {
  const int saved = errno;
  const char byte = 1;
  [[maybe_unused]] ssize_t n = write(g_sigchld_pipe[1], &byte, 1);
  errno = saved;
}

void install_sigchld_handler() {
  if (g_sigchld_pipe[0] >= 0) return;
  if (pipe2(g_sigchld_pipe, O_NONBLOCK | O_CLOEXEC) != 0)
    throw std::system_error(errno, std::generic_category(), "pipe2");
  struct sigaction action {};
  action.sa_handler = on_sigchld;
  sigemptyset(&action.sa_mask);
  action.sa_flags = SA_NOCLDSTOP | SA_RESTART;
  sigaction(SIGCHLD, &action, nullptr);
}

long clock_ticks_per_s() {
  static const long ticks = sysconf(_SC_CLK_TCK);
  return ticks;
}

}  // namespace

DeputyCore::DeputyCore(DeputyOptions options, OutputHandler on_output, EventHandler on_event)
    : options_(std::move(options)),
      on_output_(std::move(on_output)),
      on_event_(std::move(on_event)),
      reconciler_(options_.reconciler) {
  install_sigchld_handler();
  become_subreaper();
}

DeputyCore::~DeputyCore() {
  for (const auto& [id, c] : reconciler_.commands())
    if (c.state != RunState::kStopped) signal_command(c.leader, SIGKILL);
  for (auto& [id, rt] : runtime_)
    if (rt.pty_fd >= 0) close(rt.pty_fd);
  // Reap what was killed so that no zombie outlives the deputy's owner (tests).
  for (const auto& [pid, id] : leaders_) waitpid(pid, nullptr, 0);
}

void DeputyCore::emit(DeputyEvent::Kind kind, int32_t id, pid_t pid, int value, const std::string& detail) {
  if (!on_event_) return;
  DeputyEvent e;
  e.kind = kind;
  e.sheriff_id = id;
  if (const CommandState* c = reconciler_.find(id)) e.name = c->spec.name;
  e.pid = pid;
  e.value = value;
  e.detail = detail;
  on_event_(e);
}

void DeputyCore::set_orders(const std::vector<Order>& orders) { reconciler_.set_orders(orders); }

bool DeputyCore::all_stopped() const {
  for (const auto& [id, c] : reconciler_.commands())
    if (c.state != RunState::kStopped) return false;
  return true;
}

bool DeputyCore::poll(double timeout_s, int extra_fd, bool* extra_ready) {
  if (extra_ready) *extra_ready = false;
  double now = monotonic_s();
  // Act first: orders given since the last call must not wait for the timeout.
  bool changed = execute(reconciler_.plan(now), now);

  double wake_s = now + std::max(0.0, timeout_s);
  wake_s = std::min(wake_s, reconciler_.next_deadline_s());
  for (const auto& [id, rt] : runtime_)
    if (!rt.pending.empty()) wake_s = std::min(wake_s, rt.pending_since_s + options_.output_flush_s);
  for (const auto& [id, c] : reconciler_.commands())
    if (c.state != RunState::kStopped && !c.leader_alive) wake_s = std::min(wake_s, now + options_.session_poll_s);
  for (const auto& [id, c] : reconciler_.commands())
    if (c.state == RunState::kStopping) wake_s = std::min(wake_s, now + options_.session_poll_s);

  std::vector<pollfd> fds;
  std::vector<int32_t> fd_owner;
  fds.push_back({g_sigchld_pipe[0], POLLIN, 0});
  fd_owner.push_back(-1);
  if (extra_fd >= 0) {
    fds.push_back({extra_fd, POLLIN, 0});
    fd_owner.push_back(-1);
  }
  for (const auto& [id, rt] : runtime_) {
    if (rt.pty_fd < 0) continue;
    fds.push_back({rt.pty_fd, POLLIN, 0});
    fd_owner.push_back(id);
  }
  const int timeout_ms = static_cast<int>(std::ceil(std::max(0.0, wake_s - now) * 1e3));
  const int n = ::poll(fds.data(), fds.size(), timeout_ms);
  now = monotonic_s();
  if (n > 0) {
    if (fds[0].revents & POLLIN) {
      char drain[64];
      while (read(g_sigchld_pipe[0], drain, sizeof drain) > 0) {
      }
    }
    if (extra_fd >= 0 && extra_ready) *extra_ready = (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0;
    for (std::size_t i = 0; i < fds.size(); ++i) {
      if (fd_owner[i] < 0 || !fds[i].revents) continue;
      auto it = runtime_.find(fd_owner[i]);
      if (it != runtime_.end()) read_output(it->first, &it->second, now);
    }
  }
  // Reaped on every call, not only after SIGCHLD: it is cheap and no exit can be missed.
  changed |= reap_children(now);
  changed |= check_sessions(now);
  changed |= execute(reconciler_.plan(now), now);
  for (auto& [id, rt] : runtime_)
    if (!rt.pending.empty() && now - rt.pending_since_s >= options_.output_flush_s) flush_output(id, &rt);
  return changed;
}

bool DeputyCore::reap_children(double now_s) {
  bool changed = false;
  for (;;) {
    int status = 0;
    const pid_t pid = waitpid(-1, &status, WNOHANG);
    if (pid <= 0) break;
    auto it = leaders_.find(pid);
    if (it == leaders_.end()) continue;  // an orphaned grandchild we reap as subreaper
    const int32_t id = it->second;
    leaders_.erase(it);
    emit(DeputyEvent::Kind::kExited, id, pid, status);
    const bool others = count_command_processes(pid) > 0;
    reconciler_.on_leader_exited(id, status, others, now_s);
    if (!others) {
      auto rt = runtime_.find(id);
      if (rt != runtime_.end()) {
        read_output(id, &rt->second, now_s);
        flush_output(id, &rt->second);
      }
    }
    changed = true;
  }
  return changed;
}

bool DeputyCore::check_sessions(double now_s) {
  bool any = false;
  for (const auto& [id, c] : reconciler_.commands())
    any = any || (c.state != RunState::kStopped && (!c.leader_alive || c.state == RunState::kStopping));
  if (!any) return false;
  const std::vector<ProcessStat> table = read_all_process_stats();
  bool changed = false;
  std::vector<int32_t> done;
  for (const auto& [id, c] : reconciler_.commands()) {
    if (c.state == RunState::kStopped || (c.leader_alive && c.state != RunState::kStopping)) continue;
    const std::vector<pid_t> members = command_processes(table, c.leader);
    if (!c.leader_alive && members.empty()) {
      done.push_back(id);
      continue;
    }
    Runtime& rt = runtime_[id];
    if (c.state != RunState::kStopping || rt.stop_signal == 0) continue;
    for (pid_t pid : members) {
      if (rt.signalled.insert(pid).second) kill(pid, rt.stop_signal);
    }
  }
  for (int32_t id : done) {
    reconciler_.on_all_exited(id, now_s);
    auto rt = runtime_.find(id);
    if (rt != runtime_.end()) {
      read_output(id, &rt->second, now_s);
      flush_output(id, &rt->second);
      rt->second.stop_signal = 0;
      rt->second.signalled.clear();
    }
    changed = true;
  }
  return changed;
}

void DeputyCore::read_output(int32_t id, Runtime* rt, double now_s) {
  if (rt->pty_fd < 0) return;
  char buffer[4096];
  for (;;) {
    const ssize_t n = read(rt->pty_fd, buffer, sizeof buffer);
    if (n > 0) {
      if (rt->pending.empty()) rt->pending_since_s = now_s;
      rt->pending.append(buffer, static_cast<std::size_t>(n));
      // Full batches leave at once, each at most output_flush_bytes long.
      while (rt->pending.size() >= options_.output_flush_bytes) {
        if (on_output_) on_output_(id, rt->pending.substr(0, options_.output_flush_bytes));
        rt->pending.erase(0, options_.output_flush_bytes);
        rt->pending_since_s = now_s;
      }
      continue;
    }
    if (n < 0 && (errno == EAGAIN || errno == EINTR)) return;
    // EIO: every process holding the terminal has closed it.
    close_pty(id, rt);
    return;
  }
}

void DeputyCore::flush_output(int32_t id, Runtime* rt) {
  if (rt->pending.empty()) return;
  std::string text;
  text.swap(rt->pending);
  if (on_output_) on_output_(id, text);
}

void DeputyCore::close_pty(int32_t id, Runtime* rt) {
  if (rt->pty_fd < 0) return;
  flush_output(id, rt);
  close(rt->pty_fd);
  rt->pty_fd = -1;
}

bool DeputyCore::execute(const std::vector<Action>& actions, double now_s) {
  bool changed = false;
  for (const Action& a : actions) {
    const CommandState* c = reconciler_.find(a.sheriff_id);
    switch (a.kind) {
      case Action::Kind::kStart: {
        Runtime& rt = runtime_[a.sheriff_id];
        read_output(a.sheriff_id, &rt, now_s);
        close_pty(a.sheriff_id, &rt);
        try {
          const ExecLine line = parse_exec_string(c->spec.exec_str, options_.variables);
          const SpawnedProcess p = spawn_under_pty(line);
          rt.pty_fd = p.pty_fd;
          rt.last_sample_s = -1;
          rt.stop_signal = 0;
          rt.signalled.clear();
          leaders_[p.pid] = a.sheriff_id;
          reconciler_.on_started(a.sheriff_id, p.pid, now_s);
          emit(a.respawn ? DeputyEvent::Kind::kRespawned : DeputyEvent::Kind::kStarted, a.sheriff_id, p.pid, 0);
        } catch (const std::exception& e) {
          if (on_output_) on_output_(a.sheriff_id, std::string("procman: cannot start: ") + e.what() + "\n");
          emit(DeputyEvent::Kind::kStartFailed, a.sheriff_id, 0, 0, e.what());
          reconciler_.on_start_failed(a.sheriff_id, now_s);
        }
        changed = true;
        break;
      }
      case Action::Kind::kSignal: {
        Runtime& rt = runtime_[a.sheriff_id];
        rt.stop_signal = a.signal;
        rt.signalled.clear();
        for (pid_t pid : signal_command(c->leader, a.signal)) rt.signalled.insert(pid);
        rt.signalled.insert(c->leader);
        emit(DeputyEvent::Kind::kSignalled, a.sheriff_id, c->leader, a.signal);
        break;
      }
      case Action::Kind::kForget: {
        auto rt = runtime_.find(a.sheriff_id);
        if (rt != runtime_.end()) {
          close_pty(a.sheriff_id, &rt->second);
          runtime_.erase(rt);
        }
        emit(DeputyEvent::Kind::kForgotten, a.sheriff_id, 0, 0);
        changed = true;
        break;
      }
    }
  }
  return changed;
}

void DeputyCore::stop_all() {
  std::vector<Order> orders;
  for (const auto& [id, c] : reconciler_.commands()) {
    Order o;
    o.sheriff_id = id;
    o.spec = c.spec;
    o.desired_runid = c.actual_runid;
    o.force_quit = true;
    orders.push_back(o);
  }
  reconciler_.set_orders(orders);
  while (!all_stopped()) poll(0.05);
}

HostReport DeputyCore::report() {
  HostReport out;
  const double now = monotonic_s();
  if (auto cpu = read_host_cpu_times()) out.cpu_load = cpu_meter_.update(*cpu);
  if (auto mem = read_host_memory()) out.memory = *mem;
  const std::vector<ProcessStat> table = read_all_process_stats();
  std::map<pid_t, const ProcessStat*> by_pid;
  for (const ProcessStat& p : table) by_pid[p.pid] = &p;
  for (const auto& [id, c] : reconciler_.commands()) {
    CommandReport r;
    r.sheriff_id = id;
    r.spec = c.spec;
    r.pid = c.leader_alive ? c.leader : 0;
    r.actual_runid = c.actual_runid;
    r.exit_code = c.exit_status;
    r.respawns = c.respawns;
    Runtime& rt = runtime_[id];
    if (c.state != RunState::kStopped) {
      uint64_t ticks = 0;
      for (pid_t pid : command_processes(table, c.leader)) {
        const ProcessStat* p = by_pid[pid];
        ticks += p->cpu_ticks;
        r.mem_vsize_bytes += static_cast<int64_t>(p->vsize_bytes);
        r.mem_rss_bytes += static_cast<int64_t>(p->rss_bytes);
      }
      if (rt.last_sample_s > 0 && now > rt.last_sample_s && ticks >= rt.last_cpu_ticks) {
        r.cpu_usage = static_cast<float>(static_cast<double>(ticks - rt.last_cpu_ticks) /
                                         static_cast<double>(clock_ticks_per_s()) / (now - rt.last_sample_s));
      }
      rt.last_cpu_ticks = ticks;
      rt.last_sample_s = now;
    }
    out.commands.push_back(std::move(r));
  }
  return out;
}

}  // namespace foothold::procman
