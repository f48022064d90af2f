// Running real executables from tests: spawn, signal, wait with a timeout.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace foothold::testing {

/// A child process, killed (SIGKILL) when the object goes away if still running.
class ChildProcess {
 public:
  ChildProcess() = default;
  /// `stderr_path` non-empty: the child's stderr (its log lines) goes to that file.
  explicit ChildProcess(std::vector<std::string> argv, const std::string& stderr_path = "") {
    std::vector<char*> raw;
    for (auto& a : argv) raw.push_back(a.data());
    raw.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    if (!stderr_path.empty()) {
      posix_spawn_file_actions_addopen(&actions, 2, stderr_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    }
    if (posix_spawnp(&pid_, raw[0], &actions, nullptr, raw.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }
  ChildProcess(ChildProcess&& other) noexcept : pid_(other.pid_) { other.pid_ = -1; }
  ChildProcess& operator=(ChildProcess&& other) noexcept {
    std::swap(pid_, other.pid_);
    return *this;
  }
  ~ChildProcess() {
    if (running()) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }

  bool started() const { return pid_ > 0; }
  pid_t pid() const { return pid_; }
  bool running() {
    if (pid_ <= 0 || exited_) return false;
    int status = 0;
    if (waitpid(pid_, &status, WNOHANG) == pid_) {
      exited_ = true;
      status_ = status;
      return false;
    }
    return true;
  }
  void signal(int sig) {
    if (running()) kill(pid_, sig);
  }
  /// Waits up to timeout_s; returns the exit code, 128 + signal, or -1 on timeout.
  int wait(double timeout_s = 10.0) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeout_s);
    while (running()) {
      if (std::chrono::steady_clock::now() > deadline) return -1;
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    if (!exited_) return -1;
    return WIFEXITED(status_) ? WEXITSTATUS(status_) : 128 + WTERMSIG(status_);
  }

 private:
  pid_t pid_ = -1;
  bool exited_ = false;
  int status_ = 0;
};

/// A service under test: its log lines go to `log_path`; SIGTERM (a clean exit) when the
/// object goes away.
class LoggedService {
 public:
  LoggedService(std::vector<std::string> argv, std::string log_path)
      : log_path_(std::move(log_path)), process_(std::move(argv), log_path_) {}
  ~LoggedService() {
    process_.signal(SIGTERM);
    process_.wait(10.0);
  }
  bool running() { return process_.running(); }
  /// Everything the service has logged so far.
  std::string log() const {
    std::ifstream in(log_path_);
    std::stringstream text;
    text << in.rdbuf();
    return text.str();
  }

 private:
  std::string log_path_;
  ChildProcess process_;
};

/// Path of a foothold executable in the build tree.
inline std::string foothold_bin(const std::string& name) {
  const char* dir = std::getenv("FOOTHOLD_BIN");
  return std::string(dir ? dir : "build/bin") + "/" + name;
}

}  // namespace foothold::testing
