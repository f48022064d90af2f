#include "foothold/common/config.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace foothold {
namespace config_detail {

std::string describe(const YAML::Node& node) {
  if (node.IsScalar()) return "\"" + node.Scalar() + "\"";
  if (node.IsSequence()) return "a list";
  if (node.IsMap()) return "a map";
  return "nothing";
}

}  // namespace config_detail

namespace {

std::vector<std::string> split_key(const std::string& key) {
  std::vector<std::string> parts;
  std::stringstream in(key);
  std::string part;
  while (std::getline(in, part, '.')) parts.push_back(part);
  return parts;
}

std::string mark_text(const YAML::Mark& mark) {
  if (mark.is_null()) return "";
  return ":" + std::to_string(mark.line + 1) + ":" + std::to_string(mark.column + 1);
}

}  // namespace

Config Config::load(const std::string& path) {
  std::ifstream file(path);
  if (!file) throw ConfigError(path + ": cannot read config file");
  std::stringstream text;
  text << file.rdbuf();
  return parse(text.str(), path);
}

Config Config::parse(const std::string& yaml, const std::string& source_name) {
  try {
    YAML::Node root = YAML::Load(yaml);
    if (root.IsNull()) root = YAML::Node(YAML::NodeType::Map);
    if (!root.IsMap()) {
      throw ConfigError(source_name + mark_text(root.Mark()) + ": expected a map of keys at the top");
    }
    return Config(root, source_name, "");
  } catch (const YAML::ParserException& e) {
    throw ConfigError(source_name + mark_text(e.mark) + ": YAML syntax error: " + e.msg);
  }
}

std::string Config::full_key(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

YAML::Node Config::lookup(const std::string& key) const {
  // reset() rebinds; operator= would overwrite the node it refers to.
  YAML::Node current = node_;
  for (const std::string& part : split_key(key)) {
    if (!current.IsMap()) return YAML::Node(YAML::NodeType::Undefined);
    const YAML::Node& as_const = current;
    YAML::Node next = as_const[part];
    if (!next.IsDefined()) return YAML::Node(YAML::NodeType::Undefined);
    current.reset(next);
  }
  return current;
}

bool Config::has(const std::string& key) const {
  YAML::Node value = lookup(key);
  return value.IsDefined() && !value.IsNull();
}

std::string Config::where(const std::string& key) const {
  // Point at the deepest part of the key that exists, so a misspelt leaf still shows its map.
  YAML::Mark mark = node_.Mark();
  YAML::Node current = node_;
  for (const std::string& part : split_key(key)) {
    if (!current.IsMap()) break;
    const YAML::Node& as_const = current;
    YAML::Node next = as_const[part];
    if (!next.IsDefined()) break;
    mark = next.Mark();
    current.reset(next);
  }
  return source_ + mark_text(mark) + ": key '" + full_key(key) + "'";
}

void Config::fail(const std::string& key, const std::string& problem) const {
  throw ConfigError(where(key) + ": " + problem);
}

std::vector<double> Config::get_vector(const std::string& key, std::size_t expected_size) const {
  YAML::Node value = lookup(key);
  if (!value.IsDefined() || value.IsNull()) fail(key, "missing");
  if (!value.IsSequence() || value.size() != expected_size) {
    fail(key, "expected a list of " + std::to_string(expected_size) + " numbers, got " +
                  (value.IsSequence() ? "a list of " + std::to_string(value.size())
                                      : config_detail::describe(value)));
  }
  std::vector<double> out;
  out.reserve(expected_size);
  for (std::size_t i = 0; i < value.size(); ++i) {
    try {
      out.push_back(value[i].as<double>());
    } catch (const YAML::Exception&) {
      fail(key, "element " + std::to_string(i) + " is not a number: " +
                    config_detail::describe(value[i]));
    }
  }
  return out;
}

Config Config::child(const std::string& key) const {
  YAML::Node value = lookup(key);
  if (!value.IsDefined() || value.IsNull()) fail(key, "missing");
  return Config(value, source_, full_key(key));
}

std::vector<Config> Config::list(const std::string& key) const {
  std::vector<Config> out;
  YAML::Node value = lookup(key);
  if (!value.IsDefined() || value.IsNull()) return out;
  if (!value.IsSequence()) fail(key, "expected a list, got " + config_detail::describe(value));
  for (std::size_t i = 0; i < value.size(); ++i) {
    out.push_back(Config(value[i], source_, full_key(key) + "[" + std::to_string(i) + "]"));
  }
  return out;
}

std::string config_path(const std::string& name) {
  if (const char* dir = std::getenv("FOOTHOLD_CONFIG")) {
    if (*dir) return std::string(dir) + "/" + name;
  }
  return std::string(FOOTHOLD_DEFAULT_CONFIG_DIR) + "/" + name;
}

}  // namespace foothold
