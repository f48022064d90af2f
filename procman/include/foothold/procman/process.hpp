// Running one command: a new session under a pseudo-terminal (so that programs line-buffer
// their output as they would in a terminal, and so that the whole command — every process
// it forks — can be found again by its session id), and signalling all of it.
#pragma once

#include <sys/types.h>

#include <vector>

#include "foothold/procman/exec_string.hpp"

namespace foothold::procman {

struct SpawnedProcess {
  pid_t pid = 0;      // session leader and process group id of the command
  int pty_fd = -1;    // master side, non-blocking, close-on-exec; the command's stdin/out/err
};

/// Forks `line.argv` in a new session on a fresh pty, with `line.environment` added to the
/// deputy's environment and default signal dispositions. When exec fails the child prints
/// why on the pty and exits 127. Throws std::system_error when the pty or fork fails.
SpawnedProcess spawn_under_pty(const ExecLine& line);

/// Sends `signal` to `leader`, its process group and every process of the command (see
/// command_processes). Returns the processes it found and signalled.
std::vector<pid_t> signal_command(pid_t leader, int signal);

/// Live (non-zombie) processes of the command whose session leader is `leader`.
int count_command_processes(pid_t leader);

/// Makes this process the reaper of orphaned descendants (PR_SET_CHILD_SUBREAPER), so
/// that a command's grandchildren whose parent exits stay visible and reapable here.
void become_subreaper();

}  // namespace foothold::procman
