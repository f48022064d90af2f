// DeputyCore on real processes: start, stop, restart, respawn with back-off, SIGKILL for a
// command that ignores its stop signal, no orphans of commands that fork, output capture.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "foothold/procman/deputy_core.hpp"
#include "foothold/procman/process.hpp"

using namespace foothold::procman;

namespace {

const std::string kHelper = std::string(FOOTHOLD_BINARY_DIR) + "/bin/procman-test-helper";

struct Output {
  std::map<int32_t, std::string> text;
  std::vector<std::pair<double, std::size_t>> chunks;  // (time, size)
};

class DeputyTest : public ::testing::Test {
 protected:
  DeputyTest()
      : core_(DeputyOptions::Defaults(),
              [this](int32_t id, const std::string& text) {
                out_.text[id] += text;
                out_.chunks.emplace_back(monotonic_s(), text.size());
              },
              [this](const DeputyEvent& e) {
                events_.push_back(e);
                event_s_.push_back(monotonic_s());
              }) {}

  static Order make(int32_t id, const std::string& exec, int32_t runid, bool force_quit = false) {
    Order o;
    o.sheriff_id = id;
    o.spec.name = "cmd" + std::to_string(id);
    o.spec.exec_str = exec;
    o.desired_runid = runid;
    o.force_quit = force_quit;
    return o;
  }

  template <class Pred>
  bool run_until(Pred pred, double timeout_s) {
    const double until = monotonic_s() + timeout_s;
    while (monotonic_s() < until) {
      core_.poll(0.005);
      if (pred()) return true;
    }
    return pred();
  }

  const CommandState* state(int32_t id) const { return core_.reconciler().find(id); }
  bool running(int32_t id) const { return state(id) && state(id)->state == RunState::kRunning && state(id)->leader_alive; }
  bool stopped(int32_t id) const { return state(id) && state(id)->state == RunState::kStopped; }

  static bool alive(pid_t pid) {
    auto s = read_process_stat(pid);
    return s && s->state != 'Z';
  }

  // Live processes whose command line contains `marker`.
  static int count_marked(const std::string& marker) {
    int n = 0;
    for (const ProcessStat& s : read_all_process_stats()) {
      if (s.state == 'Z') continue;
      // POSIX read: the process may exit while we read, which must not throw.
      const int fd = open(("/proc/" + std::to_string(s.pid) + "/cmdline").c_str(), O_RDONLY);
      if (fd < 0) continue;
      char buffer[4096];
      const ssize_t size = read(fd, buffer, sizeof buffer);
      close(fd);
      if (size <= 0) continue;
      const std::string cmdline(buffer, static_cast<std::size_t>(size));
      if (cmdline.find(marker) != std::string::npos && s.pid != getpid()) ++n;
    }
    return n;
  }

  // Waits until `pid` has installed its handling of `signal` (field "SigCgt" or "SigIgn" of
  // /proc/PID/status), so that a test does not signal it while it is still starting.
  bool wait_disposition(pid_t pid, const char* field, int signal) {
    return run_until([&] {
      std::ifstream in("/proc/" + std::to_string(pid) + "/status");
      std::string line;
      while (std::getline(in, line)) {
        if (line.rfind(std::string(field) + ":", 0) != 0) continue;
        const unsigned long long mask = std::stoull(line.substr(line.find(':') + 1), nullptr, 16);
        return ((mask >> (signal - 1)) & 1ull) != 0;
      }
      return false;
    }, 2.0);
  }

  // The "PID UTIME" lines the helper's --stamp wrote.
  static std::vector<std::pair<pid_t, long long>> read_stamps(const std::string& file) {
    std::vector<std::pair<pid_t, long long>> out;
    std::ifstream in(file);
    pid_t pid;
    long long utime;
    while (in >> pid >> utime) out.emplace_back(pid, utime);
    return out;
  }

  Output out_;
  std::vector<DeputyEvent> events_;
  std::vector<double> event_s_;  // when each event happened
  DeputyCore core_;
};

double wall_s() {
  timeval tv;
  gettimeofday(&tv, nullptr);
  return static_cast<double>(tv.tv_sec) + tv.tv_usec * 1e-6;
}

std::string unique_marker(const char* what) { return std::string("pmtest-") + what + "-" + std::to_string(getpid()); }

}  // namespace

TEST_F(DeputyTest, StartRestartStop) {
  core_.set_orders({make(1, "sleep 100", 1)});
  const double ordered_s = monotonic_s();
  ASSERT_TRUE(run_until([&] { return running(1); }, 2.0));
  const double start_latency_ms = (monotonic_s() - ordered_s) * 1e3;
  const pid_t first = state(1)->leader;
  EXPECT_TRUE(alive(first));
  // Its own session and process group (from the child's setsid(), just after the fork).
  EXPECT_TRUE(run_until([&] { return getsid(first) == first; }, 1.0));
  EXPECT_EQ(getpgid(first), first);
  EXPECT_LT(start_latency_ms, 100.0);
  RecordProperty("start_latency_ms", std::to_string(start_latency_ms));

  core_.set_orders({make(1, "sleep 100", 2)});  // restart
  ASSERT_TRUE(run_until([&] { return running(1) && state(1)->leader != first; }, 3.0));
  EXPECT_FALSE(alive(first));
  EXPECT_EQ(state(1)->actual_runid, 2);
  const pid_t second = state(1)->leader;

  core_.set_orders({make(1, "sleep 100", 2, true)});  // stop
  ASSERT_TRUE(run_until([&] { return stopped(1); }, 3.0));
  EXPECT_FALSE(alive(second));
  EXPECT_TRUE(WIFSIGNALED(state(1)->exit_status));
  EXPECT_EQ(WTERMSIG(state(1)->exit_status), SIGINT);
  // A stopped command stays stopped.
  EXPECT_FALSE(run_until([&] { return !stopped(1); }, 0.2));
}

TEST_F(DeputyTest, CapturesOutputWithoutCarriageReturns) {
  core_.set_orders({make(1, "sh -c \"echo hello; echo world >&2; exit 3\"", 1)});
  ASSERT_TRUE(run_until([&] { return state(1)->actual_runid == 1 && stopped(1); }, 3.0));
  EXPECT_EQ(out_.text[1], "hello\nworld\n");
  EXPECT_TRUE(WIFEXITED(state(1)->exit_status));
  EXPECT_EQ(WEXITSTATUS(state(1)->exit_status), 3);
}

TEST_F(DeputyTest, BatchesOutputIn4KiBWithin10ms) {
  core_.set_orders({make(1, kHelper + " --print-bytes 10000", 1)});
  ASSERT_TRUE(run_until([&] { return out_.text[1].size() >= 10000; }, 3.0));
  EXPECT_EQ(out_.text[1], std::string(10000, 'x'));
  for (const auto& [t, size] : out_.chunks) EXPECT_LE(size, 4096u);
  EXPECT_GE(out_.chunks.size(), 3u);

  // A short line is not held back for more data: it arrives within the 10 ms batching time.
  out_.chunks.clear();
  core_.set_orders({make(1, kHelper + " --print-bytes 10000", 1), make(2, kHelper + " --print ping", 1)});
  ASSERT_TRUE(run_until([&] { return running(2); }, 2.0));
  const double started = monotonic_s();
  ASSERT_TRUE(run_until([&] { return out_.text[2] == "ping\n"; }, 2.0));
  EXPECT_LT(monotonic_s() - started, 0.1);
}

TEST_F(DeputyTest, EnvironmentPrefixesAndVariables) {
  setenv("PMTEST_WHERE", "from the deputy", 1);
  core_.set_orders({make(1, "GREETING=hi sh -c \"echo \\$GREETING ${PMTEST_WHERE}\"", 1)});
  ASSERT_TRUE(run_until([&] { return state(1)->actual_runid == 1 && stopped(1); }, 3.0));
  EXPECT_EQ(out_.text[1], "hi from the deputy\n");
}

TEST_F(DeputyTest, CommandsThatCannotStartSayWhy) {
  core_.set_orders({make(1, "${PMTEST_NEVER_SET}/prog", 1), make(2, "/nonexistent/prog --x", 1)});
  ASSERT_TRUE(run_until([&] { return stopped(1) && state(2)->actual_runid == 1 && stopped(2) &&
                                     out_.text[2].find("cannot run") != std::string::npos; }, 3.0));
  EXPECT_NE(out_.text[1].find("${PMTEST_NEVER_SET} is not set"), std::string::npos) << out_.text[1];
  EXPECT_EQ(state(1)->exit_status, 127 << 8);
  EXPECT_NE(out_.text[2].find("cannot run '/nonexistent/prog'"), std::string::npos) << out_.text[2];
  EXPECT_EQ(WEXITSTATUS(state(2)->exit_status), 127);
}

TEST_F(DeputyTest, RespawnsWithDoublingBackoff) {
  Order o = make(1, kHelper + " --exit-after 0 --exit-code 1", 1);
  o.spec.auto_respawn = true;
  core_.set_orders({o});
  run_until([] { return false; }, 1.4);
  core_.set_orders({make(1, o.spec.exec_str, 1, true)});
  ASSERT_TRUE(run_until([&] { return stopped(1); }, 2.0));

  // The deputy's delay from each exit to the respawn: 10, 20, 40, ... ms. 10+20+...+640 ms
  // = 1.27 s, so up to eight runs fit in 1.4 s, fewer when process start-up is slow.
  std::vector<double> delays_s;
  double exited_s = -1;
  for (std::size_t i = 0; i < events_.size(); ++i) {
    if (events_[i].kind == DeputyEvent::Kind::kExited) exited_s = event_s_[i];
    if (events_[i].kind == DeputyEvent::Kind::kRespawned && exited_s >= 0) delays_s.push_back(event_s_[i] - exited_s);
  }
  ASSERT_GE(delays_s.size(), 4u);
  ASSERT_LE(delays_s.size(), 8u);
  double expected = 0.010;
  for (std::size_t i = 0; i < delays_s.size(); ++i) {
    // The test sees each exit a few ms after it happens (it polls), so a delay may look
    // slightly shorter than the back-off.
    EXPECT_GE(delays_s[i], expected - 0.005) << "respawn " << i;
    EXPECT_LT(delays_s[i], expected + 0.040) << "respawn " << i;
    expected = std::min(2 * expected, 1.0);
  }
  EXPECT_EQ(state(1)->respawns, static_cast<int>(delays_s.size()));
}

TEST_F(DeputyTest, RespawnLatencyAfterAKill) {
  Order o = make(1, kHelper, 1);
  o.spec.auto_respawn = true;
  core_.set_orders({o});
  ASSERT_TRUE(run_until([&] { return running(1); }, 2.0));
  run_until([] { return false; }, 1.1);  // a run longer than a second: back-off is 10 ms
  const pid_t first = state(1)->leader;
  events_.clear();
  event_s_.clear();
  const double killed_s = monotonic_s();
  kill(first, SIGKILL);
  ASSERT_TRUE(run_until([&] { return running(1) && state(1)->leader != first; }, 2.0));
  double respawned_s = -1;
  for (std::size_t i = 0; i < events_.size(); ++i)
    if (events_[i].kind == DeputyEvent::Kind::kRespawned) respawned_s = event_s_[i];
  ASSERT_GT(respawned_s, 0);
  // From the kill to the new process forked: SIGCHLD, reaping, a /proc scan for leftovers,
  // the 10 ms back-off and the fork.
  const double latency_ms = (respawned_s - killed_s) * 1e3;
  EXPECT_GE(latency_ms, 10.0);
  EXPECT_LT(latency_ms, 100.0);
  RecordProperty("respawn_latency_ms", std::to_string(latency_ms));
  std::printf("respawn latency, SIGKILL to the new process forked: %.1f ms (10 ms back-off included)\n",
              latency_ms);
}

TEST_F(DeputyTest, EscalatesToSigkillForACommandIgnoringItsStopSignal) {
  Order o = make(1, kHelper + " --ignore-signals", 1);
  o.spec.stop_time_allowed_s = 0.5;
  core_.set_orders({o});
  ASSERT_TRUE(run_until([&] { return running(1); }, 2.0));
  const pid_t pid = state(1)->leader;
  ASSERT_TRUE(wait_disposition(pid, "SigIgn", SIGINT));
  o.force_quit = true;
  core_.set_orders({o});
  const double t0 = monotonic_s();
  ASSERT_TRUE(run_until([&] { return stopped(1); }, 3.0));
  const double took = monotonic_s() - t0;
  EXPECT_GE(took, 0.5);
  EXPECT_LT(took, 0.7);
  EXPECT_FALSE(alive(pid));
  EXPECT_TRUE(WIFSIGNALED(state(1)->exit_status));
  EXPECT_EQ(WTERMSIG(state(1)->exit_status), SIGKILL);
}

TEST_F(DeputyTest, NoOrphansOfACommandThatForks) {
  const std::string marker = unique_marker("fork");
  // Children that ignore SIGINT, and a shell whose background jobs ignore it too.
  Order a = make(1, kHelper + " --fork 3 --ignore-signals --marker " + marker, 1);
  Order b = make(2, "", 1);
  a.spec.stop_time_allowed_s = 0.3;
  b.spec.stop_time_allowed_s = 0.3;
  b.spec.exec_str = "sh -c \"" + kHelper + " --marker " + marker + " & " + kHelper + " --marker " + marker +
                    " --fork 1 & wait\"";
  core_.set_orders({a, b});
  // 1 + 3 helpers, and sh with 2 background helpers of which one forked: 4 + 4 processes.
  ASSERT_TRUE(run_until([&] { return count_marked(marker) == 8; }, 3.0)) << count_marked(marker);
  a.force_quit = b.force_quit = true;
  core_.set_orders({a, b});
  ASSERT_TRUE(run_until([&] { return stopped(1) && stopped(2); }, 3.0));
  EXPECT_EQ(count_marked(marker), 0);
}

TEST_F(DeputyTest, LeftoversOfACommandWhoseLeaderExitedAreStopped) {
  const std::string marker = unique_marker("orphan");
  Order o = make(1, kHelper + " --fork 2 --orphan --ignore-signals --marker " + marker, 1);
  o.spec.stop_time_allowed_s = 0.3;
  core_.set_orders({o});
  ASSERT_TRUE(run_until([&] { return state(1)->actual_runid == 1 && !state(1)->leader_alive; }, 3.0));
  // The leader is gone; its children are not, until the deputy ends them as one command.
  ASSERT_TRUE(run_until([&] { return stopped(1); }, 2.0));
  EXPECT_EQ(count_marked(marker), 0);
  EXPECT_TRUE(WIFEXITED(state(1)->exit_status));
}

TEST_F(DeputyTest, ForgetsCommandsMissingFromOrders) {
  core_.set_orders({make(1, "sleep 100", 1), make(2, "sleep 100", 1)});
  ASSERT_TRUE(run_until([&] { return running(1) && running(2); }, 2.0));
  const pid_t gone = state(2)->leader;
  core_.set_orders({make(1, "sleep 100", 1)});
  ASSERT_TRUE(run_until([&] { return state(2) == nullptr; }, 3.0));
  EXPECT_FALSE(alive(gone));
  EXPECT_TRUE(running(1));
}

TEST_F(DeputyTest, ReportsCpuAndMemoryOfTheWholeCommand) {
  core_.set_orders({make(1, "sh -c \"while :; do :; done\"", 1), make(2, "sleep 100", 1)});
  ASSERT_TRUE(run_until([&] { return running(1) && running(2); }, 2.0));
  core_.report();
  run_until([] { return false; }, 0.5);
  const HostReport r = core_.report();
  ASSERT_EQ(r.commands.size(), 2u);
  // The busy loop gets what the (shared) machine leaves it; the sleeper gets nothing.
  EXPECT_GT(r.commands[0].cpu_usage, 0.05f);
  EXPECT_LT(r.commands[1].cpu_usage, 0.02f);
  EXPECT_GT(r.commands[0].cpu_usage, 5 * r.commands[1].cpu_usage);
  EXPECT_GT(r.commands[0].mem_rss_bytes, 0);
  EXPECT_GT(r.commands[0].mem_vsize_bytes, r.commands[0].mem_rss_bytes);
  EXPECT_EQ(r.commands[0].pid, state(1)->leader);
  EXPECT_GT(r.memory.total_bytes, 0);
  EXPECT_GE(r.cpu_load, 0.0);
  EXPECT_LE(r.cpu_load, 1.0);
}

TEST_F(DeputyTest, StopAllEndsEverything) {
  Order stubborn = make(2, kHelper + " --ignore-signals", 1);
  stubborn.spec.stop_time_allowed_s = 0.3;
  core_.set_orders({make(1, "sleep 100", 1), stubborn});
  ASSERT_TRUE(run_until([&] { return running(1) && running(2); }, 2.0));
  const pid_t a = state(1)->leader, b = state(2)->leader;
  ASSERT_TRUE(wait_disposition(b, "SigIgn", SIGINT));
  const double t0 = monotonic_s();
  core_.stop_all();
  EXPECT_GE(monotonic_s() - t0, 0.3);  // it had to wait for the SIGKILL
  EXPECT_TRUE(core_.all_stopped());
  EXPECT_FALSE(alive(a));
  EXPECT_FALSE(alive(b));
}

TEST_F(DeputyTest, AStopRightAfterTheStartIsNotLost) {
  // The stop signal reaches the child before it has exec'd, even before its setsid().
  for (int i = 0; i < 20; ++i) {
    const std::string exec = i % 2 ? "sleep 100" : kHelper;
    core_.set_orders({make(1, exec, i + 1)});
    core_.poll(0);
    ASSERT_TRUE(state(1)->state == RunState::kRunning);
    usleep(static_cast<useconds_t>(i / 2 * 1000));  // 0 to 9 ms into its start-up
    core_.set_orders({make(1, exec, i + 1, true)});
    const double t0 = monotonic_s();
    ASSERT_TRUE(run_until([&] { return stopped(1); }, 3.0)) << "run " << i;
    EXPECT_LT(monotonic_s() - t0, 1.0) << "run " << i << " needed the SIGKILL";
  }
}

TEST_F(DeputyTest, AProcessBornAfterTheStopSignalGetsItToo) {
  // A shell starting its command as the stop arrives: here a leader that answers SIGINT by
  // forking a child. The child is signalled as soon as the deputy sees it, not at SIGKILL time.
  const std::string stamps = testing::TempDir() + "/late-child-" + std::to_string(getpid());
  std::remove(stamps.c_str());
  Order o = make(1, kHelper + " --spawn-on-sigint --stamp " + stamps, 1);
  o.spec.stop_time_allowed_s = 1.0;
  core_.set_orders({o});
  ASSERT_TRUE(run_until([&] { return running(1); }, 2.0));
  ASSERT_TRUE(wait_disposition(state(1)->leader, "SigCgt", SIGINT));
  o.force_quit = true;
  core_.set_orders({o});
  ASSERT_TRUE(run_until([&] { return !read_stamps(stamps).empty(); }, 1.0));
  const pid_t child = read_stamps(stamps)[0].first;
  ASSERT_TRUE(run_until([&] { return !alive(child); }, 0.3));
  EXPECT_EQ(state(1)->state, RunState::kStopping);  // the leader still waits for its SIGKILL
  ASSERT_TRUE(run_until([&] { return stopped(1); }, 2.0));
  std::remove(stamps.c_str());
}
