// procman-deputy -n NAME [-u LCM_URL] [-v]: runs the commands a sheriff orders on this host
// (protocol in INTERFACES.md). The work is done by foothold::procman::DeputyCore; this file
// only connects it to PMD_ORDERS2, PMD_INFO2, PMD_PRINTF and PMD_DISCOVER.
#include <bot_procman/discovery_t.hpp>
#include <bot_procman/info2_t.hpp>
#include <bot_procman/orders2_t.hpp>
#include <bot_procman/printf_t.hpp>

#include <random>
#include <string>

#include "foothold/common/args.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/time.hpp"
#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/lcm_convert.hpp"

namespace foothold::procman {
namespace {

constexpr const char* kUsage =
    "usage: procman-deputy -n NAME [-u LCM_URL] [-v]\n"
    "  -n NAME     the deputy's name: the sheriff's config calls it host = \"NAME\"\n"
    "  -u LCM_URL  LCM provider (default: LCM_DEFAULT_URL)\n"
    "  -v          log every order, start, exit and signal\n";

struct DeputyMainOptions {
  std::string name;
  std::string lcm_url;
  bool verbose = false;
  double report_period_s = 1.0;
  double discovery_s = 1.5;          // announce, and listen for a namesake, this long
  double discovery_period_s = 0.2;
  double max_order_age_s = 60.0;     // older orders are ignored (a replayed log, a stuck sheriff)
};

class Deputy {
 public:
  Deputy(const DeputyMainOptions& options, LcmNode* node)
      : options_(options),
        node_(node),
        core_(DeputyOptions::Defaults(),
              [this](int32_t id, const std::string& text) { OutputReady(id, text); },
              [this](const DeputyEvent& e) { EventHappened(e); }) {
    std::random_device random;
    nonce_ = (static_cast<int64_t>(random()) << 32) ^ random();
    node_->subscribe<bot_procman::orders2_t>(
        "PMD_ORDERS2", [this](const bot_procman::orders2_t& m, const Received& r) { OrdersReceived(m, r); });
    node_->subscribe<bot_procman::discovery_t>(
        "PMD_DISCOVER", [this](const bot_procman::discovery_t& m, const Received&) { DiscoveryReceived(m); });
    node_->subscribe<bot_procman::info2_t>(
        "PMD_INFO2", [this](const bot_procman::info2_t& m, const Received&) { InfoReceived(m); });
  }

  int Run() {
    const double start_s = monotonic_s();
    double next_announce_s = start_s;
    double next_report_s = start_s + options_.discovery_s;
    while (!LcmNode::signalled() && !conflict_) {
      const double now = monotonic_s();
      discovering_ = now - start_s < options_.discovery_s;
      if (discovering_ && now >= next_announce_s) {
        Announce();
        next_announce_s = now + options_.discovery_period_s;
      }
      if (!discovering_ && now >= next_report_s) {
        changed_ = true;
        next_report_s = now + options_.report_period_s;
      }
      if (changed_ && !discovering_) PublishInfo();
      const double until_s = discovering_ ? next_announce_s : next_report_s;
      bool lcm_ready = false;
      changed_ |= core_.poll(until_s - monotonic_s(), node_->lcm().getFileno(), &lcm_ready);
      if (lcm_ready) node_->spin_once(0);
    }
    if (conflict_) {
      log::error("another deputy named \"", options_.name, "\" answered discovery; exiting to avoid a conflict");
      return 1;
    }
    log::info("stopping every command before exiting");
    core_.stop_all();
    PublishInfo();
    return 0;
  }

 private:
  void Announce() {
    bot_procman::discovery_t msg;
    msg.utime = now_utime();
    msg.host = options_.name;
    msg.nonce = nonce_;
    node_->publish("PMD_DISCOVER", msg);
  }

  void OrdersReceived(const bot_procman::orders2_t& msg, const Received&) {
    if (msg.host != options_.name || discovering_) return;
    const double age_s = utime_to_s(now_utime() - msg.utime);
    if (age_s > options_.max_order_age_s) {
      log::warn("PMD_ORDERS2: ignored orders from \"", msg.sheriff_name, "\" sent ", age_s, " s ago");
      return;
    }
    if (options_.verbose) log::debug("orders from \"", msg.sheriff_name, "\": ", msg.ncmds, " commands");
    last_orders_utime_ = msg.utime;
    core_.set_orders(orders_from_lcm(msg));
    // Acting at once, not at the next poll timeout, is what keeps order-to-start latency low.
    changed_ |= core_.poll(0);
  }

  void DiscoveryReceived(const bot_procman::discovery_t& msg) {
    if (discovering_) {
      if (msg.host == options_.name && msg.nonce != nonce_) conflict_ = true;
      return;
    }
    // Someone (a new sheriff, a new deputy) wants to know who is there.
    changed_ = true;
  }

  void InfoReceived(const bot_procman::info2_t& msg) {
    if (discovering_ && msg.host == options_.name) conflict_ = true;
  }

  void PublishInfo() {
    changed_ = false;
    node_->publish("PMD_INFO2", info_to_lcm(options_.name, core_.report(), now_utime()));
  }

  void OutputReady(int32_t sheriff_id, const std::string& text) {
    bot_procman::printf_t msg;
    msg.utime = now_utime();
    msg.deputy_name = options_.name;
    msg.sheriff_id = sheriff_id;
    // LCM strings end at a NUL byte; output is text, so NULs are dropped rather than cut it short.
    msg.text.reserve(text.size());
    for (char c : text)
      if (c != '\0') msg.text += c;
    node_->publish("PMD_PRINTF", msg);
  }

  void EventHappened(const DeputyEvent& e) {
    switch (e.kind) {
      case DeputyEvent::Kind::kStarted:
        log::info("started \"", e.name, "\" pid ", e.pid, ", ",
                  (now_utime() - last_orders_utime_) / 1000.0, " ms after the sheriff sent the order");
        break;
      case DeputyEvent::Kind::kRespawned: log::info("respawned \"", e.name, "\" pid ", e.pid); break;
      case DeputyEvent::Kind::kStartFailed: log::warn("cannot start \"", e.name, "\": ", e.detail); break;
      case DeputyEvent::Kind::kExited: log::info("\"", e.name, "\" pid ", e.pid, " exited, status ", e.value); break;
      case DeputyEvent::Kind::kSignalled:
        if (options_.verbose) log::debug("sent signal ", e.value, " to \"", e.name, "\" pid ", e.pid);
        break;
      case DeputyEvent::Kind::kForgotten:
        if (options_.verbose) log::debug("forgot \"", e.name, "\"");
        break;
    }
  }

  DeputyMainOptions options_;
  LcmNode* node_;
  DeputyCore core_;
  int64_t nonce_ = 0;
  int64_t last_orders_utime_ = 0;
  bool discovering_ = true;
  bool conflict_ = false;
  bool changed_ = false;
};

}  // namespace
}  // namespace foothold::procman

int main(int argc, char** argv) {
  using namespace foothold;
  const Args args = Args::parse_or_exit(argc, argv, {"-n", "-u"}, {"-v"}, procman::kUsage);
  procman::DeputyMainOptions options;
  options.name = args.get("-n", "");
  options.lcm_url = args.get("-u", "");
  options.verbose = args.has("-v");
  if (options.name.empty()) {
    std::fprintf(stderr, "procman-deputy: -n NAME is required\n%s", procman::kUsage);
    return 2;
  }
  log::set_program_name("procman-deputy " + options.name);
  if (options.verbose) log::set_level(log::Level::kDebug);
  try {
    LcmNode node(options.lcm_url);
    procman::Deputy deputy(options, &node);
    return deputy.Run();
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
