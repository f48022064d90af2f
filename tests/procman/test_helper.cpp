// procman-test-helper: a small, predictable command for the procman tests.
//   --print TEXT        write TEXT and a newline at start
//   --print-bytes N     write N bytes of 'x' at start (no newline)
//   --ignore-signals    ignore SIGINT, SIGTERM and SIGHUP (a command that must be SIGKILLed)
//   --fork N            fork N children that sleep (and ignore signals with --ignore-signals)
//   --orphan            with --fork: the parent exits at once, leaving its children behind
//   --stamp FILE        append "PID UTIME_US\n" to FILE at start
//   --exit-after S      exit after S seconds (default: run until signalled)
//   --exit-code C       exit status when --exit-after ends it
//   --spawn-on-sigint   ignore SIGINT, but fork a child (that does not ignore it) when one
//                       arrives, and append "CHILD_PID UTIME_US" to the --stamp FILE
//   --marker M          ignored; lets a test find this process by its command line
#include <signal.h>
#include <sys/time.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace {

void ignore_signals() {
  signal(SIGINT, SIG_IGN);
  signal(SIGTERM, SIG_IGN);
  signal(SIGHUP, SIG_IGN);
}

volatile sig_atomic_t g_sigint = 0;

void append_line(const std::string& file, int pid, long long utime) {
  if (file.empty()) return;
  if (FILE* f = std::fopen(file.c_str(), "a")) {
    std::fprintf(f, "%d %lld\n", pid, utime);
    std::fclose(f);
  }
}

long long now_us() {
  timeval tv;
  gettimeofday(&tv, nullptr);
  return static_cast<long long>(tv.tv_sec) * 1000000 + tv.tv_usec;
}

}  // namespace

int main(int argc, char** argv) {
  const long long start_us = now_us();
  bool ignore = false, orphan = false, spawn_on_sigint = false;
  int forks = 0, exit_code = 0;
  double exit_after_s = -1;
  std::string print, stamp;
  long print_bytes = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "procman-test-helper: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--print") print = value();
    else if (a == "--print-bytes") print_bytes = std::atol(value().c_str());
    else if (a == "--ignore-signals") ignore = true;
    else if (a == "--fork") forks = std::atoi(value().c_str());
    else if (a == "--orphan") orphan = true;
    else if (a == "--spawn-on-sigint") spawn_on_sigint = true;
    else if (a == "--stamp") stamp = value();
    else if (a == "--exit-after") exit_after_s = std::atof(value().c_str());
    else if (a == "--exit-code") exit_code = std::atoi(value().c_str());
    else if (a == "--marker") value();
    else {
      std::fprintf(stderr, "procman-test-helper: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!spawn_on_sigint) append_line(stamp, static_cast<int>(getpid()), start_us);
  if (ignore) ignore_signals();
  if (spawn_on_sigint) {
    // SIGINT stays blocked outside sigsuspend, so none is lost between the check and the
    // wait, and a child never runs the parent's handler before it has restored the default.
    sigset_t sigint, unblocked;
    sigemptyset(&sigint);
    sigaddset(&sigint, SIGINT);
    sigprocmask(SIG_BLOCK, &sigint, &unblocked);
    signal(SIGINT, [](int) { g_sigint = 1; });
    for (;;) {
      while (!g_sigint) sigsuspend(&unblocked);
      g_sigint = 0;
      const pid_t child = fork();
      if (child == 0) {
        signal(SIGINT, SIG_DFL);
        sigprocmask(SIG_SETMASK, &unblocked, nullptr);
        for (;;) pause();
      }
      append_line(stamp, static_cast<int>(child), now_us());
    }
  }
  for (int k = 0; k < forks; ++k) {
    if (fork() == 0) {
      for (;;) pause();
    }
  }
  if (orphan) return 0;
  if (!print.empty()) std::printf("%s\n", print.c_str());
  for (long k = 0; k < print_bytes; ++k) std::putchar('x');
  std::fflush(stdout);
  if (exit_after_s >= 0) {
    usleep(static_cast<useconds_t>(exit_after_s * 1e6));
    return exit_code;
  }
  for (;;) pause();
}
