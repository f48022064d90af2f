// Turning a command's exec string into what execve needs, the way a deputy does it:
//   "FOOTHOLD_LOG=debug ${FOOTHOLD_BIN}/lidar-filter --config '${literal}' \"a b\""
// Words split on blanks; '...' is literal; "..." keeps blanks and allows \" \\ \$ and ${VAR};
// a backslash outside quotes escapes the next character. Leading NAME=VALUE words are
// environment assignments for the command. ${VAR} expands to an earlier assignment of the
// same string, else the deputy's environment; an unset variable is an error, because an
// empty expansion would run the wrong program ("/lidar-filter") with a baffling message.
// Expansions never split words.
#pragma once

#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace foothold::procman {

struct ExecLine {
  std::vector<std::pair<std::string, std::string>> environment;  // in order of appearance
  std::vector<std::string> argv;                                  // argv[0] is the program
};

/// Looks a variable up; nullopt when it is not set.
using VariableLookup = std::function<std::optional<std::string>(const std::string& name)>;

/// The process environment (getenv).
VariableLookup environment_lookup();

/// Parses `exec_str`. Throws std::invalid_argument naming the problem (unterminated quote,
/// unset variable, no program).
ExecLine parse_exec_string(const std::string& exec_str, const VariableLookup& lookup);

}  // namespace foothold::procman
