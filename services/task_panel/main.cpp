// task-panel: the task queue, the current task, prompts and failures, over LCM, in a
// terminal; keys accept / reject prompts and pause / continue / step / reset the queue.
// Works from any machine on the LCM network. Non-interactive uses for scripts:
//   task-panel --answer accept|reject      answer the next prompt, then exit
//   task-panel --command pause|continue|step|reset|start --argument SEQUENCE
//   task-panel --wait-finished [--timeout S]   exit 0 when the sequence finishes, 1 when the
//                                               queue pauses on a failure, 3 on timeout
#include <foothold/operator_prompt_t.hpp>
#include <foothold/operator_response_t.hpp>
#include <foothold/task_command_t.hpp>
#include <foothold/task_status_t.hpp>

#include <poll.h>
#include <termios.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <optional>
#include <string>

#include "foothold/common/args.hpp"
#include "foothold/common/lcm_node.hpp"
#include "foothold/common/time.hpp"

namespace {

const char* kUsage =
    "usage: task-panel                       interactive panel\n"
    "       task-panel --answer accept|reject [--timeout S]\n"
    "       task-panel --command pause|continue|step|reset|start [--argument SEQUENCE]\n"
    "       task-panel --wait-finished [--timeout S]\n"
    "keys: a accept, r reject, p pause, c continue, s step, x reset, q quit\n";

const char* kRed = "\033[31m";
const char* kGreen = "\033[32m";
const char* kBold = "\033[1m";
const char* kReset = "\033[0m";

const char* state_name(int8_t state) {
  switch (state) {
    case foothold::task_status_t::STATE_IDLE: return "IDLE";
    case foothold::task_status_t::STATE_RUNNING: return "RUNNING";
    case foothold::task_status_t::STATE_PAUSED: return "PAUSED";
    case foothold::task_status_t::STATE_FINISHED: return "FINISHED";
  }
  return "?";
}

const char* result_name(int8_t result) {
  switch (result) {
    case foothold::task_record_t::RESULT_SUCCEEDED: return "ok";
    case foothold::task_record_t::RESULT_FAILED: return "FAILED";
    case foothold::task_record_t::RESULT_REJECTED: return "REJECTED";
    case foothold::task_record_t::RESULT_CANCELLED: return "cancelled";
  }
  return "?";
}

class RawTerminal {
 public:
  RawTerminal() {
    if (!isatty(STDIN_FILENO) || tcgetattr(STDIN_FILENO, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    active_ = tcsetattr(STDIN_FILENO, TCSANOW, &raw) == 0;
  }
  ~RawTerminal() {
    if (active_) tcsetattr(STDIN_FILENO, TCSANOW, &saved_);
  }
  bool active() const { return active_; }

 private:
  termios saved_{};
  bool active_ = false;
};

struct Panel {
  std::optional<foothold::task_status_t> status;
  std::optional<foothold::operator_prompt_t> prompt;
  int64_t answered_prompt = 0;
  int64_t status_received_utime = 0;
  std::string last_action;

  void draw(bool color) const {
    std::string out = color ? "\033[H\033[2J" : "\n";
    auto c = [&](const char* code) { return color ? std::string(code) : std::string(); };
    out += c(kBold) + "foothold task panel" + c(kReset) + "\n";
    if (!status) {
      out += "waiting for TASK_STATUS (is task-executor running on this LCM network?)\n";
    } else {
      const double age_s = foothold::utime_to_s(foothold::now_utime() - status_received_utime);
      out += "sequence: " + (status->sequence_name.empty() ? std::string("(none)") : status->sequence_name) +
             "   state: " + c(status->state == foothold::task_status_t::STATE_PAUSED ? kRed : kGreen) +
             state_name(status->state) + c(kReset) + (age_s > 2.0 ? "   (status " + std::to_string(int(age_s)) + " s old)" : "") + "\n";
      if (!status->pause_reason.empty()) out += c(kRed) + "paused: " + status->pause_reason + c(kReset) + "\n";
      out += "\ncurrent: " + (status->has_current ? status->current.name + " [" + status->current.type + "]" : std::string("-")) + "\n";
      out += "queue:\n";
      for (const auto& t : status->queue) out += "  " + std::to_string(t.index) + ". " + t.name + " [" + t.type + "]\n";
      out += "history:\n";
      const std::size_t first = status->history.size() > 12 ? status->history.size() - 12 : 0;
      for (std::size_t i = first; i < status->history.size(); ++i) {
        const auto& r = status->history[i];
        const bool bad = r.result == foothold::task_record_t::RESULT_FAILED || r.result == foothold::task_record_t::RESULT_REJECTED;
        out += std::string("  ") + (bad ? c(kRed) : "") + result_name(r.result) + "  " + r.task.name +
               (r.message.empty() ? "" : ": " + r.message) + (bad ? c(kReset) : "") + "\n";
      }
    }
    if (prompt && prompt->prompt_id != answered_prompt) {
      out += "\n" + c(kBold) + "PROMPT: " + prompt->message + c(kReset) + "   [a] accept  [r] reject\n";
    }
    out += "\nkeys: a accept  r reject  p pause  c continue  s step  x reset  q quit\n";
    if (!last_action.empty()) out += last_action + "\n";
    std::fputs(out.c_str(), stdout);
    std::fflush(stdout);
  }
};

void send_command(foothold::LcmNode& node, int8_t command, const std::string& argument = "") {
  foothold::task_command_t msg;
  msg.utime = foothold::now_utime();
  msg.command = command;
  msg.argument = argument;
  node.publish("TASK_COMMAND", msg);
}

void send_answer(foothold::LcmNode& node, int64_t prompt_id, bool accept) {
  foothold::operator_response_t msg;
  msg.utime = foothold::now_utime();
  msg.prompt_id = prompt_id;
  msg.response = accept ? foothold::operator_response_t::RESPONSE_ACCEPT : foothold::operator_response_t::RESPONSE_REJECT;
  const char* user = std::getenv("USER");
  msg.operator_name = user ? user : "";
  node.publish("OPERATOR_RESPONSE", msg);
}

int run_command(foothold::LcmNode& node, const std::string& name, const std::string& argument) {
  int8_t command;
  if (name == "pause") command = foothold::task_command_t::COMMAND_PAUSE;
  else if (name == "continue") command = foothold::task_command_t::COMMAND_CONTINUE;
  else if (name == "step") command = foothold::task_command_t::COMMAND_STEP;
  else if (name == "reset") command = foothold::task_command_t::COMMAND_RESET;
  else if (name == "start") command = foothold::task_command_t::COMMAND_START;
  else {
    std::fprintf(stderr, "task-panel: unknown command '%s'\n%s", name.c_str(), kUsage);
    return 2;
  }
  send_command(node, command, argument);
  return 0;
}

// Follows the queue until it finishes or stops on a failure; one line per change.
int wait_finished(foothold::LcmNode& node, Panel& panel, double timeout_s) {
  foothold::Stopwatch watch;
  std::string last;
  while (watch.elapsed_s() < timeout_s && node.spin_once(0.1)) {
    if (!panel.status) continue;
    const auto& s = *panel.status;
    const std::string line = std::string(state_name(s.state)) + (s.has_current ? " " + s.current.name : "") +
                             (s.pause_reason.empty() ? "" : ": " + s.pause_reason);
    if (line != last) {
      std::printf("task-panel: %s\n", line.c_str());
      std::fflush(stdout);
      last = line;
    }
    if (s.state == foothold::task_status_t::STATE_FINISHED) return 0;
    if (s.state == foothold::task_status_t::STATE_PAUSED && !s.pause_reason.empty() &&
        s.pause_reason != "paused by the operator" && s.pause_reason != "stepped one task") {
      return 1;
    }
  }
  if (foothold::LcmNode::signalled()) return 4;
  std::printf("task-panel: the sequence did not finish within %.0f s\n", timeout_s);
  return 3;
}

}  // namespace

int main(int argc, char** argv) {
  foothold::log::set_program_name("task-panel");
  const auto args = foothold::Args::parse_or_exit(argc, argv, {"--answer", "--command", "--argument", "--timeout"}, {"--wait-finished"}, kUsage);
  foothold::LcmNode node;
  Panel panel;
  node.subscribe<foothold::task_status_t>("TASK_STATUS", [&](const foothold::task_status_t& msg, const foothold::Received&) {
    panel.status = msg;
    panel.status_received_utime = foothold::now_utime();
  });
  node.subscribe<foothold::operator_prompt_t>("OPERATOR_PROMPT", [&](const foothold::operator_prompt_t& msg, const foothold::Received&) {
    panel.prompt = msg;
  });

  if (auto command = args.get("--command")) return run_command(node, *command, args.get("--argument", ""));

  if (auto answer = args.get("--answer")) {
    if (*answer != "accept" && *answer != "reject") {
      std::fprintf(stderr, "task-panel: --answer takes accept or reject\n");
      return 2;
    }
    const double timeout_s = args.get_double("--timeout", 60.0);
    foothold::Stopwatch watch;
    while (!panel.prompt && watch.elapsed_s() < timeout_s && node.spin_once(0.1)) {
    }
    if (!panel.prompt) {
      std::fprintf(stderr, "task-panel: no prompt within %.0f s\n", timeout_s);
      return 1;
    }
    send_answer(node, panel.prompt->prompt_id, *answer == "accept");
    std::printf("%s \"%s\"\n", answer->c_str(), panel.prompt->message.c_str());
    return 0;
  }

  if (args.has("--wait-finished")) return wait_finished(node, panel, args.get_double("--timeout", 600.0));

  RawTerminal terminal;
  const bool color = terminal.active();
  node.every(0.2, [&] { panel.draw(color); });
  while (node.spin_once(0.05)) {
    pollfd in{STDIN_FILENO, POLLIN, 0};
    if (!terminal.active() || poll(&in, 1, 0) <= 0) continue;
    char key = 0;
    if (read(STDIN_FILENO, &key, 1) != 1) continue;
    const bool prompt_open = panel.prompt && panel.prompt->prompt_id != panel.answered_prompt;
    switch (key) {
      case 'a':
      case 'r':
        if (!prompt_open) {
          panel.last_action = "no prompt to answer";
          break;
        }
        send_answer(node, panel.prompt->prompt_id, key == 'a');
        panel.answered_prompt = panel.prompt->prompt_id;
        panel.last_action = std::string(key == 'a' ? "accepted" : "rejected") + " \"" + panel.prompt->message + "\"";
        break;
      case 'p': send_command(node, foothold::task_command_t::COMMAND_PAUSE); panel.last_action = "sent pause"; break;
      case 'c': send_command(node, foothold::task_command_t::COMMAND_CONTINUE); panel.last_action = "sent continue"; break;
      case 's': send_command(node, foothold::task_command_t::COMMAND_STEP); panel.last_action = "sent step"; break;
      case 'x': send_command(node, foothold::task_command_t::COMMAND_RESET); panel.last_action = "sent reset"; break;
      case 'q': node.stop(); break;
      default: break;
    }
    panel.draw(color);
  }
  return 0;
}
