// YAML configuration with typed access. Keys are dotted paths ("filter.max_range_m").
// Every error names the file, the key and, where known, the line:
//   config/lidar_filter.yaml:12:3: key 'filter.angle_deg': expected a number, got "ten"
#pragma once

#include <yaml-cpp/yaml.h>

#include <stdexcept>
#include <string>
#include <vector>

namespace foothold {

class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(what) {}
};

class Config {
 public:
  Config() = default;
  /// Parses a YAML file; throws ConfigError naming the file on a read or syntax error.
  static Config load(const std::string& path);
  /// Parses YAML text; `source_name` stands in for the file name in messages.
  static Config parse(const std::string& yaml, const std::string& source_name);

  /// The value at `key`; throws ConfigError if it is missing or of the wrong type.
  template <class T>
  T get(const std::string& key) const;
  /// The value at `key`, or `fallback` when the key is absent; a present key of the wrong
  /// type still throws.
  template <class T>
  T get(const std::string& key, const T& fallback) const;
  /// A fixed-size numeric list, e.g. get_vector("start", 3).
  std::vector<double> get_vector(const std::string& key, std::size_t expected_size) const;

  bool has(const std::string& key) const;
  /// The sub-tree at `key` (a map or list); throws if missing.
  Config child(const std::string& key) const;
  /// The elements of the list at `key` (empty when absent); throws if it is not a list.
  std::vector<Config> list(const std::string& key) const;

  const YAML::Node& node() const { return node_; }
  const std::string& source() const { return source_; }
  /// "file:line:col: key 'a.b'" for messages about this config's keys.
  std::string where(const std::string& key) const;
  /// Throws ConfigError with where(key) in front of `problem`.
  [[noreturn]] void fail(const std::string& key, const std::string& problem) const;

 private:
  Config(YAML::Node node, std::string source, std::string prefix)
      : node_(std::move(node)), source_(std::move(source)), prefix_(std::move(prefix)) {}
  YAML::Node lookup(const std::string& key) const;  // invalid node when missing
  std::string full_key(const std::string& key) const;

  YAML::Node node_;
  std::string source_;
  std::string prefix_;  // dotted path of this sub-tree in its file
};

/// Path of a file in the config folder: $FOOTHOLD_CONFIG/<name> if that variable is set,
/// else the source tree's config/<name>.
std::string config_path(const std::string& name);

}  // namespace foothold

#include "foothold/common/config_impl.hpp"
