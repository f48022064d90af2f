// procman-sheriff [--no-gui] [--script NAME] [--on-script-complete exit|observe] [--observer]
//                 [--lone-ranger] [--script-timeout S] [-u LCM_URL] CONFIG
// Loads a deployment file, tells each deputy what to run (PMD_ORDERS2), shows what they
// report (PMD_INFO2, PMD_PRINTF) and runs scripts. The decisions live in
// foothold::procman::SheriffModel and ScriptRunner; this file is terminal and LCM glue.
#include <bot_procman/discovery_t.hpp>
#include <bot_procman/info2_t.hpp>
#include <bot_procman/orders2_t.hpp>
#include <bot_procman/printf_t.hpp>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "foothold/common/args.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/log.hpp"
#include "foothold/common/time.hpp"
#include "foothold/procman/config.hpp"
#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/lcm_convert.hpp"
#include "foothold/procman/script_engine.hpp"
#include "foothold/procman/sheriff_model.hpp"

namespace foothold::procman {
namespace {

constexpr const char* kUsage =
    "usage: procman-sheriff [options] CONFIG\n"
    "  --no-gui                      no status table: one log line per status change\n"
    "  --script NAME                 run script NAME of CONFIG at start\n"
    "  --on-script-complete exit|observe\n"
    "                                exit: exit 0 when the script completed, 1 (saying why) when it\n"
    "                                failed or timed out; observe: stop sending orders afterwards\n"
    "                                (default: go on as the sheriff)\n"
    "  --script-timeout S            a script failing after S seconds (default 60)\n"
    "  --observer                    only show what the deputies report; send no orders\n"
    "  --lone-ranger                 run a procman-deputy for every host of CONFIG here; they stop\n"
    "                                their commands when the sheriff exits\n"
    "  -u LCM_URL                    LCM provider (default: LCM_DEFAULT_URL)\n"
    "Rows marked * are commands a deputy runs that CONFIG does not name.\n"
    "Interactive commands: start|stop|restart NAME (a command, a group or everything),\n"
    "  output NAME (show its output; an empty line returns), script NAME, quit\n";

struct SheriffMainOptions {
  std::string config_path;
  std::string script;
  std::string on_script_complete;  // "", "exit" or "observe"
  double script_timeout_s = 60.0;
  bool no_gui = false;
  bool observer = false;
  bool lone_ranger = false;
  std::string lcm_url;
  double orders_period_s = 1.0;
  double table_period_s = 1.0;
  std::size_t output_keep_bytes = 16384;  // per command, for `output NAME`
};

std::string human_bytes(int64_t bytes) {
  char text[32];
  if (bytes >= (int64_t{1} << 30)) {
    std::snprintf(text, sizeof text, "%.1fG", bytes / double(int64_t{1} << 30));
  } else if (bytes >= (1 << 20)) {
    std::snprintf(text, sizeof text, "%.1fM", bytes / double(1 << 20));
  } else {
    std::snprintf(text, sizeof text, "%lldK", static_cast<long long>(bytes >> 10));
  }
  return text;
}

class Sheriff {
 public:
  Sheriff(const SheriffMainOptions& options, const Config& config, LcmNode* node)
      : options_(options), config_(config), node_(node), model_(config), observer_(options.observer) {
    char host[256] = {0};
    gethostname(host, sizeof host - 1);
    name_ = std::string("sheriff@") + host + ":" + std::to_string(getpid());
    node_->subscribe<bot_procman::info2_t>(
        "PMD_INFO2", [this](const bot_procman::info2_t& m, const Received&) { InfoReceived(m); });
    node_->subscribe<bot_procman::printf_t>(
        "PMD_PRINTF", [this](const bot_procman::printf_t& m, const Received&) { PrintfReceived(m); });
    if (!options_.script.empty()) {
      script_ = std::make_unique<ScriptRunner>(config_, options_.script, ScriptOptions{options_.script_timeout_s});
    }
  }

  int Run() {
    AskWhoIsThere();
    double next_orders_s = monotonic_s();
    double next_table_s = monotonic_s();
    uint64_t sent_revision = model_.revision();
    while (!LcmNode::signalled() && !quit_) {
      const double now = monotonic_s();
      if (script_ && script_->state() == ScriptRunner::State::kRunning) {
        const ScriptRunner::State s = script_->step(&model_, now);
        if (s != ScriptRunner::State::kRunning) {
          if (auto code = ScriptFinished()) return *code;
        }
      }
      if (!observer_ && (model_.revision() != sent_revision || now >= next_orders_s)) {
        sent_revision = model_.revision();
        SendOrders();
        next_orders_s = now + options_.orders_period_s;
      }
      if (options_.no_gui) {
        LogStatusChanges(now);
      } else if (now >= next_table_s && output_target_.empty()) {
        DrawTable(now);
        next_table_s = now + options_.table_period_s;
      }
      Wait(script_ && script_->state() == ScriptRunner::State::kRunning ? 0.01 : 0.1);
    }
    return 0;
  }

 private:
  void AskWhoIsThere() {
    bot_procman::discovery_t msg;
    msg.utime = now_utime();
    msg.host = name_;
    msg.nonce = getpid();
    node_->publish("PMD_DISCOVER", msg);
  }

  std::optional<int> ScriptFinished() {
    const bool ok = script_->state() == ScriptRunner::State::kDone;
    if (ok) {
      log::info("script \"", options_.script, "\" completed");
    } else {
      log::error("script \"", options_.script, "\" failed: ", script_->failure());
    }
    if (options_.on_script_complete == "exit") {
      // A last action without a wait lives only in these orders: sent a few times, as a
      // lost datagram would otherwise lose it.
      for (int i = 0; i < 3 && !observer_; ++i) {
        SendOrders();
        usleep(50000);
      }
      return ok ? 0 : 1;
    }
    if (options_.on_script_complete == "observe") observer_ = true;
    return std::nullopt;
  }

  void Wait(double timeout_s) {
    pollfd fds[2] = {{node_->lcm().getFileno(), POLLIN, 0}, {STDIN_FILENO, POLLIN, 0}};
    const int n = ::poll(fds, stdin_open_ ? 2 : 1, static_cast<int>(timeout_s * 1e3));
    if (n <= 0) return;
    if (fds[0].revents & POLLIN) node_->spin_once(0);
    if (stdin_open_ && (fds[1].revents & (POLLIN | POLLHUP))) ReadStdin();
  }

  void ReadStdin() {
    char buffer[1024];
    const ssize_t n = read(STDIN_FILENO, buffer, sizeof buffer);
    if (n <= 0) {
      stdin_open_ = false;
      return;
    }
    stdin_text_.append(buffer, static_cast<std::size_t>(n));
    std::size_t eol;
    while ((eol = stdin_text_.find('\n')) != std::string::npos) {
      const std::string line = stdin_text_.substr(0, eol);
      stdin_text_.erase(0, eol + 1);
      HandleLine(line);
    }
  }

  void HandleLine(const std::string& line) {
    std::istringstream in(line);
    std::string verb, name;
    in >> verb;
    std::getline(in >> std::ws, name);
    if (verb.empty()) {
      output_target_.clear();
      return;
    }
    try {
      if (verb == "quit" || verb == "exit") {
        quit_ = true;
      } else if (verb == "start" || verb == "stop" || verb == "restart") {
        if (observer_) throw std::invalid_argument("an observer sends no orders");
        const TargetKind kind = name == "everything"          ? TargetKind::kEverything
                                : config_.find_command(name) ? TargetKind::kCommand
                                                             : TargetKind::kGroup;
        if (verb == "start") model_.start(kind, name);
        if (verb == "stop") model_.stop(kind, name);
        if (verb == "restart") model_.restart(kind, name);
        message_ = verb + " " + name;
      } else if (verb == "output") {
        if (!config_.find_command(name)) throw std::invalid_argument("no command \"" + name + "\"");
        output_target_ = name;
        std::printf("\033[H\033[2J--- output of %s (empty line returns) ---\n%s", name.c_str(),
                    output_[name].c_str());
        std::fflush(stdout);
      } else if (verb == "script") {
        if (script_ && script_->state() == ScriptRunner::State::kRunning)
          throw std::invalid_argument("script \"" + options_.script + "\" is still running");
        script_ = std::make_unique<ScriptRunner>(config_, name, ScriptOptions{options_.script_timeout_s});
        options_.script = name;
        observer_ = options_.observer;
        message_ = "script " + name;
      } else {
        throw std::invalid_argument("unknown command '" + verb + "' (start, stop, restart, output, script, quit)");
      }
    } catch (const std::exception& e) {
      message_ = e.what();
      if (options_.no_gui) log::warn(e.what());
    }
  }

  void InfoReceived(const bot_procman::info2_t& msg) { model_.on_report(info_from_lcm(msg), monotonic_s()); }

  void PrintfReceived(const bot_procman::printf_t& msg) {
    for (const SheriffCommand& c : model_.commands()) {
      if (c.config.host != msg.deputy_name || c.sheriff_id != msg.sheriff_id) continue;
      std::string& kept = output_[c.config.name];
      kept += msg.text;
      if (kept.size() > options_.output_keep_bytes) kept.erase(0, kept.size() - options_.output_keep_bytes);
      if (output_target_ == c.config.name) {
        std::fwrite(msg.text.data(), 1, msg.text.size(), stdout);
        std::fflush(stdout);
      }
    }
  }

  void SendOrders() {
    for (const auto& [deputy, view] : model_.deputies()) {
      auto orders = model_.orders_for(deputy);
      if (!orders) continue;
      node_->publish("PMD_ORDERS2", orders_to_lcm(deputy, name_, *orders, now_utime()));
    }
  }

  void LogStatusChanges(double now_s) {
    for (const SheriffCommand& c : model_.commands()) {
      const CommandStatus s = model_.status(c, now_s);
      auto [it, inserted] = logged_.try_emplace(c.config.name, s);
      if (!inserted && it->second == s) continue;
      if (!inserted || s != CommandStatus::kUnknown) {
        log::info(c.config.host, "/", c.config.name, ": ", to_string(s),
                  c.reported && c.last.pid > 0 ? " (pid " + std::to_string(c.last.pid) + ")" : std::string());
      }
      it->second = s;
    }
  }

  void DrawTable(double now_s) {
    std::string out = "\033[H\033[2J";
    char line[512];
    std::snprintf(line, sizeof line, "%-10s %-24s %-22s %-16s %7s %6s %8s %8s\n", "DEPUTY", "COMMAND", "GROUP",
                  "STATE", "PID", "CPU%", "MEM", "RESTARTS");
    out += line;
    for (const SheriffCommand& c : model_.commands()) {
      const CommandStatus s = model_.status(c, now_s);
      const bool running = c.reported && c.last.pid > 0;
      std::snprintf(line, sizeof line, "%-10s %-24s %-22s %-16s %7s %6.1f %8s %8d\n", c.config.host.c_str(),
                    c.config.name.c_str(), c.config.group.c_str(), to_string(s),
                    running ? std::to_string(c.last.pid).c_str() : "-", running ? 100.0 * c.last.cpu_usage : 0.0,
                    running ? human_bytes(c.last.mem_rss_bytes).c_str() : "-", c.restarts);
      out += line;
    }
    // What deputies run that this config does not name (an observer without a config sees
    // everything this way).
    for (const auto& [name, d] : model_.deputies()) {
      for (const CommandReport& r : d.last.commands) {
        if (config_.find_command(r.spec.name)) continue;
        const bool running = r.pid > 0;
        std::snprintf(line, sizeof line, "%-10s %-24s %-22s %-16s %7s %6.1f %8s %8s\n", name.c_str(),
                      r.spec.name.c_str(), r.spec.group.c_str(), running ? "running*" : "stopped*",
                      running ? std::to_string(r.pid).c_str() : "-", running ? 100.0 * r.cpu_usage : 0.0,
                      running ? human_bytes(r.mem_rss_bytes).c_str() : "-", "-");
        out += line;
      }
    }
    out += "\n";
    for (const auto& [name, d] : model_.deputies()) {
      if (!d.heard) {
        std::snprintf(line, sizeof line, "deputy %-10s not heard from\n", name.c_str());
      } else {
        std::snprintf(line, sizeof line, "deputy %-10s %s  load %3.0f%%  free %s of %s\n", name.c_str(),
                      model_.deputy_alive(name, now_s) ? "ok  " : "LOST", 100.0 * d.last.cpu_load,
                      human_bytes(d.last.memory.free_bytes).c_str(), human_bytes(d.last.memory.total_bytes).c_str());
      }
      out += line;
    }
    if (script_) out += "script " + options_.script + ": " + script_->current() + "\n";
    out += (observer_ ? "[observer] " : "") + message_ + "\n> ";
    std::fwrite(out.data(), 1, out.size(), stdout);
    std::fflush(stdout);
  }

  SheriffMainOptions options_;
  const Config& config_;
  LcmNode* node_;
  SheriffModel model_;
  std::unique_ptr<ScriptRunner> script_;
  std::string name_;
  bool observer_;
  bool quit_ = false;
  bool stdin_open_ = true;
  std::string stdin_text_;
  std::string message_;
  std::string output_target_;
  std::map<std::string, std::string> output_;
  std::map<std::string, CommandStatus> logged_;
};

// --lone-ranger: one procman-deputy per host of the config, next to this executable.
class LoneRanger {
 public:
  LoneRanger(const std::vector<std::string>& hosts, const std::string& lcm_url) {
    char self[4096] = {0};
    const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    std::string dir = n > 0 ? std::string(self, static_cast<std::size_t>(n)) : std::string();
    dir = dir.substr(0, dir.rfind('/') + 1);
    const std::string deputy = dir + "procman-deputy";
    for (const std::string& host : hosts) {
      const pid_t pid = fork();
      if (pid == 0) {
        std::vector<const char*> argv = {deputy.c_str(), "-n", host.c_str()};
        if (!lcm_url.empty()) {
          argv.push_back("-u");
          argv.push_back(lcm_url.c_str());
        }
        if (log::level() == log::Level::kDebug) argv.push_back("-v");
        argv.push_back(nullptr);
        execv(deputy.c_str(), const_cast<char* const*>(argv.data()));
        std::fprintf(stderr, "procman-sheriff: cannot run %s\n", deputy.c_str());
        _exit(127);
      }
      if (pid > 0) children_.push_back(pid);
    }
  }
  ~LoneRanger() {
    for (pid_t pid : children_) kill(pid, SIGTERM);
    for (pid_t pid : children_) waitpid(pid, nullptr, 0);
  }

 private:
  std::vector<pid_t> children_;
};

}  // namespace
}  // namespace foothold::procman

int main(int argc, char** argv) {
  using namespace foothold;
  using namespace foothold::procman;
  log::set_program_name("procman-sheriff");
  // Args takes options only: the CONFIG positional is taken out first.
  const std::vector<std::string> with_value = {"--script", "--on-script-complete", "--script-timeout", "-u"};
  const std::vector<std::string> flags = {"--no-gui", "--observer", "--lone-ranger"};
  std::vector<char*> rest = {argv[0]};
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool takes_value = std::find(with_value.begin(), with_value.end(), a) != with_value.end();
    if (takes_value && i + 1 < argc) {
      rest.push_back(argv[i]);
      rest.push_back(argv[++i]);
    } else if (a.rfind("-", 0) == 0) {
      rest.push_back(argv[i]);
    } else {
      positional.push_back(a);
    }
  }
  const Args args = Args::parse_or_exit(static_cast<int>(rest.size()), rest.data(), with_value, flags, kUsage);
  SheriffMainOptions options;
  options.script = args.get("--script", "");
  options.on_script_complete = args.get("--on-script-complete", "");
  options.no_gui = args.has("--no-gui");
  options.observer = args.has("--observer");
  options.lone_ranger = args.has("--lone-ranger");
  options.lcm_url = args.get("-u", "");
  try {
    options.script_timeout_s = args.get_double("--script-timeout", options.script_timeout_s);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "procman-sheriff: %s\n", e.what());
    return 2;
  }
  if (positional.size() > 1 || (positional.empty() && !options.observer)) {
    std::fprintf(stderr, "procman-sheriff: expected one CONFIG file\n%s", kUsage);
    return 2;
  }
  if (!options.on_script_complete.empty() && options.on_script_complete != "exit" &&
      options.on_script_complete != "observe") {
    std::fprintf(stderr, "procman-sheriff: --on-script-complete must be exit or observe\n");
    return 2;
  }
  if (options.observer && !options.script.empty()) {
    std::fprintf(stderr, "procman-sheriff: an observer cannot run a script\n");
    return 2;
  }
  Config config;
  if (!positional.empty()) {
    options.config_path = positional[0];
    try {
      config = load_config(options.config_path);
    } catch (const ConfigError& e) {
      std::fprintf(stderr, "procman-sheriff: %s\n", e.what());
      return 2;
    }
  }
  if (!options.script.empty() && !config.find_script(options.script)) {
    std::fprintf(stderr, "procman-sheriff: %s has no script \"%s\"\n", options.config_path.c_str(),
                 options.script.c_str());
    return 2;
  }
  try {
    LcmNode node(options.lcm_url);
    std::unique_ptr<LoneRanger> deputies;
    if (options.lone_ranger) deputies = std::make_unique<LoneRanger>(config.hosts(), options.lcm_url);
    Sheriff sheriff(options, config, &node);
    return sheriff.Run();
  } catch (const std::exception& e) {
    log::error(e.what());
    return 1;
  }
}
