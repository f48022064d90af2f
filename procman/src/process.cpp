#include "foothold/procman/process.hpp"

#include <fcntl.h>
#include <pthread.h>
#include <pty.h>
#include <signal.h>
#include <sys/prctl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include "foothold/procman/proc_info.hpp"

namespace foothold::procman {

SpawnedProcess spawn_under_pty(const ExecLine& line) {
  // Everything the child needs is prepared before fork: only async-signal-safe calls after.
  std::vector<char*> argv;
  for (const std::string& a : line.argv) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::string> environment;
  for (char** e = environ; *e; ++e) {
    const char* eq = std::strchr(*e, '=');
    const std::string name(*e, eq ? static_cast<std::size_t>(eq - *e) : std::strlen(*e));
    bool overridden = false;
    for (const auto& assignment : line.environment) overridden = overridden || assignment.first == name;
    if (!overridden) environment.emplace_back(*e);
  }
  for (const auto& [name, value] : line.environment) environment.push_back(name + "=" + value);
  std::vector<char*> envp;
  for (std::string& e : environment) envp.push_back(e.data());
  envp.push_back(nullptr);

  // Raw output: no "\r\n" translation and no echo of what the sheriff never types.
  termios settings{};
  cfmakeraw(&settings);
  settings.c_lflag |= ISIG;
  settings.c_cc[VMIN] = 1;
  settings.c_cc[VTIME] = 0;

  // A stop signal may come right after the start, before the child has exec'd: blocked
  // across fork, it stays pending in the child until the default dispositions are back,
  // instead of running the deputy's own handler there and being lost.
  sigset_t all, previous;
  sigfillset(&all);
  pthread_sigmask(SIG_SETMASK, &all, &previous);
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, &settings, nullptr);
  if (pid < 0) {
    const int err = errno;
    pthread_sigmask(SIG_SETMASK, &previous, nullptr);
    throw std::system_error(err, std::generic_category(), "forkpty");
  }
  if (pid == 0) {
    for (int s = 1; s < NSIG; ++s) signal(s, SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, nullptr);
    execvpe(argv[0], argv.data(), envp.data());
    const int err = errno;
    dprintf(STDERR_FILENO, "procman: cannot run '%s': %s\n", argv[0], strerror(err));
    _exit(127);
  }
  pthread_sigmask(SIG_SETMASK, &previous, nullptr);
  fcntl(master, F_SETFL, fcntl(master, F_GETFL) | O_NONBLOCK);
  fcntl(master, F_SETFD, FD_CLOEXEC);
  return {pid, master};
}

std::vector<pid_t> signal_command(pid_t leader, int signal) {
  // The leader directly too: until its setsid() the group does not exist yet.
  kill(leader, signal);
  kill(-leader, signal);
  std::vector<pid_t> found = command_processes(read_all_process_stats(), leader);
  for (pid_t pid : found)
    if (pid != leader) kill(pid, signal);
  return found;
}

int count_command_processes(pid_t leader) {
  return static_cast<int>(command_processes(read_all_process_stats(), leader).size());
}

void become_subreaper() { prctl(PR_SET_CHILD_SUBREAPER, 1, 0, 0, 0); }

}  // namespace foothold::procman
