// The one LCM wrapper every service uses: typed subscribe/publish, a run loop with timers,
// SIGINT/SIGTERM -> clean exit, and input validation at the boundary.
//
// A handler validates what it receives with the helpers of validate.hpp; when a check
// throws InvalidInput (or the bytes do not decode as the subscribed type), the node logs
//   W lidar-filter: SCAN: dropped message: ranges[12] is NaN
// drops that message, counts it, and keeps running.
#pragma once

#include <lcm/lcm-cpp.hpp>

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "foothold/common/lcm_decode.hpp"
#include "foothold/common/log.hpp"

namespace foothold {

/// What came with a message besides its payload.
struct Received {
  std::string channel;
  int64_t recv_utime = 0;   // when LCM received it, microseconds
  std::size_t bytes = 0;    // encoded size
};

struct SubscribeOptions {
  /// Messages larger than this are dropped before decoding.
  std::size_t max_bytes = 64u << 20;
  /// Keep only the newest message when the handler falls behind (LCM queue capacity 1).
  bool latest_only = false;
};

class LcmNode {
 public:
  /// `url` empty: LCM_DEFAULT_URL (tests set it to ttl=0 inside a network namespace).
  /// Throws std::runtime_error when LCM cannot start.
  explicit LcmNode(const std::string& url = "");
  ~LcmNode();
  LcmNode(const LcmNode&) = delete;
  LcmNode& operator=(const LcmNode&) = delete;

  template <class Msg>
  using Handler = std::function<void(const Msg& msg, const Received& info)>;

  /// Subscribes to `channel` (an exact name, or an LCM regex) with a typed handler.
  template <class Msg>
  void subscribe(const std::string& channel, Handler<Msg> handler, SubscribeOptions options = {});

  /// Encodes and publishes; returns false (and logs) when LCM fails to send.
  template <class Msg>
  bool publish(const std::string& channel, const Msg& msg);
  bool publish_raw(const std::string& channel, const void* data, std::size_t size);

  /// Calls `fn` every `period_s` seconds from the run loop (first call one period from now).
  void every(double period_s, std::function<void()> fn);
  /// Calls `fn` once, `delay_s` seconds from now, from the run loop.
  void after(double delay_s, std::function<void()> fn);

  /// Handles messages and timers until stop() or SIGINT/SIGTERM. Returns 0.
  int run();
  /// Waits up to timeout_s for a message or a due timer, handles every message already
  /// queued (at most kMaxMessagesPerSpin), then the due timers. Returns false once stop()
  /// was called or a signal arrived.
  bool spin_once(double timeout_s);
  /// Draining the queue before the timers keeps state a timer uses fresh: one message per
  /// spin let multisense-sim's 200 Hz POSE_BODY back up behind its rendering timer, so
  /// frames were rendered from poses up to 0.8 s old. The cap keeps a flood from starving
  /// the timers.
  static constexpr int kMaxMessagesPerSpin = 1000;
  /// Makes run() return; safe from handlers and timers.
  void stop() { stop_requested_ = true; }
  bool stopping() const;

  /// Messages dropped so far (decode failures, failed validation, oversize).
  uint64_t dropped() const { return dropped_; }
  lcm::LCM& lcm() { return *lcm_; }

  /// Installs SIGINT/SIGTERM handlers that make every node's run() return. Called by the
  /// constructor; exposed for programs that wait without a node.
  static void install_signal_handlers();
  /// True once SIGINT or SIGTERM arrived.
  static bool signalled();

 private:
  struct Timer {
    double period_s;  // <= 0: one-shot
    double due_s;     // steady-clock seconds
    std::function<void()> fn;
  };
  struct Subscription;
  using RawHandler = std::function<void(const lcm::ReceiveBuffer&, const Received&)>;
  void subscribe_raw(const std::string& channel, const SubscribeOptions& options,
                     RawHandler on_message);
  static void dispatch(const lcm::ReceiveBuffer* rbuf, const std::string& channel,
                       Subscription* subscription);
  void drop(const std::string& channel, const std::string& reason);
  void run_due_timers();

  std::unique_ptr<lcm::LCM> lcm_;
  std::vector<Timer> timers_;
  std::vector<std::unique_ptr<Subscription>> subscriptions_;
  bool stop_requested_ = false;
  uint64_t dropped_ = 0;
};

template <class Msg>
void LcmNode::subscribe(const std::string& channel, Handler<Msg> handler,
                        SubscribeOptions options) {
  subscribe_raw(channel, options,
                [handler = std::move(handler)](const lcm::ReceiveBuffer& rbuf, const Received& info) {
                  Msg msg;
                  decode_message(rbuf.data, rbuf.data_size, &msg);
                  handler(msg, info);
                });
}

template <class Msg>
bool LcmNode::publish(const std::string& channel, const Msg& msg) {
  std::vector<uint8_t> buffer(static_cast<std::size_t>(msg.getEncodedSize()));
  if (msg.encode(buffer.data(), 0, static_cast<int>(buffer.size())) < 0) {
    log::error(channel, ": cannot encode ", Msg::getTypeName(), " (inconsistent array sizes)");
    return false;
  }
  return publish_raw(channel, buffer.data(), buffer.size());
}

}  // namespace foothold
