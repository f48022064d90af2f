#include "foothold/common/lcm_node.hpp"

#include <fcntl.h>
#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstring>
#include <stdexcept>

#include "foothold/common/validate.hpp"

namespace foothold {
namespace {

std::atomic<bool> g_signalled{false};
int g_signal_pipe[2] = {-1, -1};

void on_signal(int) {
  g_signalled = true;
  if (g_signal_pipe[1] >= 0) {
    const char byte = 1;
    [[maybe_unused]] ssize_t n = ::write(g_signal_pipe[1], &byte, 1);
  }
}

double steady_now_s() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

struct LcmNode::Subscription {
  LcmNode* node;
  SubscribeOptions options;
  RawHandler handler;
};

void LcmNode::install_signal_handlers() {
  static bool installed = false;
  if (installed) return;
  installed = true;
  if (::pipe(g_signal_pipe) == 0) {
    for (int fd : g_signal_pipe) ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) | O_NONBLOCK);
  }
  struct sigaction action {};
  action.sa_handler = on_signal;
  sigemptyset(&action.sa_mask);
  action.sa_flags = 0;  // no SA_RESTART: a blocking wait must return on a signal
  sigaction(SIGINT, &action, nullptr);
  sigaction(SIGTERM, &action, nullptr);
}

bool LcmNode::signalled() { return g_signalled; }

LcmNode::LcmNode(const std::string& url) {
  install_signal_handlers();
  lcm_ = std::make_unique<lcm::LCM>(url);
  if (!lcm_->good()) {
    throw std::runtime_error("cannot start LCM on '" +
                             (url.empty() ? std::string("LCM_DEFAULT_URL") : url) +
                             "' (is there a multicast route? see scripts/netns-run)");
  }
}

LcmNode::~LcmNode() = default;

bool LcmNode::stopping() const { return stop_requested_ || g_signalled; }

void LcmNode::subscribe_raw(const std::string& channel, const SubscribeOptions& options,
                            RawHandler on_message) {
  subscriptions_.push_back(std::make_unique<Subscription>(Subscription{this, options, std::move(on_message)}));
  lcm::Subscription* sub = lcm_->subscribeFunction(channel, &LcmNode::dispatch, subscriptions_.back().get());
  if (sub && options.latest_only) sub->setQueueCapacity(1);
}

void LcmNode::dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                       Subscription* subscription) {
  LcmNode* node = subscription->node;
  const Received info{channel, rbuf->recv_utime, static_cast<std::size_t>(rbuf->data_size)};
  if (info.bytes > subscription->options.max_bytes) {
    node->drop(channel, "oversize message: " + std::to_string(info.bytes) + " bytes (limit " +
                            std::to_string(subscription->options.max_bytes) + ")");
    return;
  }
  try {
    subscription->handler(*rbuf, info);
  } catch (const InvalidInput& e) {
    node->drop(channel, e.what());
  } catch (const std::exception& e) {
    // A handler bug must not take the service down with it; say so loudly.
    ++node->dropped_;
    log::error(channel, ": handler failed, message dropped: ", e.what());
  }
}

void LcmNode::drop(const std::string& channel, const std::string& reason) {
  ++dropped_;
  log::warn(channel, ": dropped message: ", reason);
}

bool LcmNode::publish_raw(const std::string& channel, const void* data, std::size_t size) {
  if (lcm_->publish(channel, data, static_cast<unsigned int>(size)) != 0) {
    log::error(channel, ": LCM publish of ", size, " bytes failed");
    return false;
  }
  return true;
}

void LcmNode::every(double period_s, std::function<void()> fn) {
  if (!(period_s > 0.0)) throw std::invalid_argument("LcmNode::every: period must be positive");
  timers_.push_back(Timer{period_s, steady_now_s() + period_s, std::move(fn)});
}

void LcmNode::after(double delay_s, std::function<void()> fn) {
  timers_.push_back(Timer{0.0, steady_now_s() + std::max(0.0, delay_s), std::move(fn)});
}

void LcmNode::run_due_timers() {
  const double now = steady_now_s();
  // Callbacks may add timers, so iterate by index over the timers present now.
  const std::size_t count = timers_.size();
  std::vector<std::function<void()>> due;
  for (std::size_t i = 0; i < count; ++i) {
    Timer& timer = timers_[i];
    if (timer.due_s > now) continue;
    due.push_back(timer.fn);
    if (timer.period_s > 0.0) {
      // Keep the phase; skip missed periods instead of firing a burst after a stall.
      timer.due_s += timer.period_s * std::max(1.0, std::ceil((now - timer.due_s) / timer.period_s));
    } else {
      timer.due_s = -1.0;  // one-shot: removed below
    }
  }
  timers_.erase(std::remove_if(timers_.begin(), timers_.end(), [](const Timer& t) { return t.due_s < 0.0; }),
                timers_.end());
  for (auto& fn : due) {
    if (stopping()) return;
    fn();
  }
}

bool LcmNode::spin_once(double timeout_s) {
  if (stopping()) return false;
  double wait_s = timeout_s;
  const double now = steady_now_s();
  for (const Timer& timer : timers_) wait_s = std::min(wait_s, timer.due_s - now);
  wait_s = std::max(0.0, wait_s);

  pollfd fds[2] = {{lcm_->getFileno(), POLLIN, 0}, {g_signal_pipe[0], POLLIN, 0}};
  const int n = ::poll(fds, g_signal_pipe[0] >= 0 ? 2 : 1, static_cast<int>(std::ceil(wait_s * 1e3)));
  if (n > 0 && (fds[0].revents & POLLIN)) {
    if (lcm_->handle() != 0) log::error("LCM handle() failed");
    for (int handled = 1; handled < kMaxMessagesPerSpin && !stopping(); ++handled) {
      const int status = lcm_->handleTimeout(0);
      if (status < 0) log::error("LCM handleTimeout() failed");
      if (status <= 0) break;
    }
  }
  if (n > 0 && g_signal_pipe[0] >= 0 && (fds[1].revents & POLLIN)) {
    char drain[16];
    while (::read(g_signal_pipe[0], drain, sizeof drain) > 0) {
    }
  }
  run_due_timers();
  return !stopping();
}

int LcmNode::run() {
  while (spin_once(1.0)) {
  }
  if (g_signalled) log::info("signal received, exiting");
  return 0;
}

}  // namespace foothold
