// Command-line parsing for service mains: "--name value" options and "--flag" switches,
// with a usage text. Unknown options and missing values are errors (exit status 2).
#pragma once

#include <map>
#include <optional>
#include <string>
#include <vector>

namespace foothold {

class Args {
 public:
  /// `options` take a value, `flags` do not. Throws std::invalid_argument with a message
  /// for unknown options, missing values or stray positional arguments.
  Args(int argc, char** argv, const std::vector<std::string>& options,
       const std::vector<std::string>& flags);

  /// Parses, or prints `usage` and the error to stderr and exits 2; "--help" prints usage and
  /// exits 0.
  static Args parse_or_exit(int argc, char** argv, const std::vector<std::string>& options,
                            const std::vector<std::string>& flags, const std::string& usage);

  bool has(const std::string& name) const;
  std::optional<std::string> get(const std::string& name) const;
  std::string get(const std::string& name, const std::string& fallback) const;
  /// Parses the value as a number; throws std::invalid_argument naming the option.
  double get_double(const std::string& name, double fallback) const;
  int get_int(const std::string& name, int fallback) const;
  /// "1,2,3" -> {1, 2, 3}; throws std::invalid_argument unless exactly `count` numbers.
  std::vector<double> get_doubles(const std::string& name, std::size_t count) const;

 private:
  std::map<std::string, std::string> values_;
};

}  // namespace foothold
