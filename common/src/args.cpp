#include "foothold/common/args.hpp"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <sstream>
#include <stdexcept>

namespace foothold {
namespace {

bool contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

double parse_number(const std::string& text, const std::string& option) {
  try {
    std::size_t used = 0;
    const double value = std::stod(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw std::invalid_argument(option + ": expected a number, got '" + text + "'");
}

}  // namespace

Args::Args(int argc, char** argv, const std::vector<std::string>& options,
           const std::vector<std::string>& flags) {
  for (int i = 1; i < argc; ++i) {
    std::string arg = argv[i];
    std::string value;
    bool inline_value = false;
    if (const auto eq = arg.find('='); arg.rfind("--", 0) == 0 && eq != std::string::npos) {
      value = arg.substr(eq + 1);
      arg = arg.substr(0, eq);
      inline_value = true;
    }
    if (contains(flags, arg)) {
      if (inline_value) throw std::invalid_argument(arg + " takes no value");
      values_[arg] = "";
    } else if (contains(options, arg)) {
      if (!inline_value) {
        if (i + 1 >= argc) throw std::invalid_argument(arg + " needs a value");
        value = argv[++i];
      }
      values_[arg] = value;
    } else if (arg.rfind("-", 0) == 0) {
      throw std::invalid_argument("unknown option " + arg);
    } else {
      throw std::invalid_argument("unexpected argument '" + arg + "'");
    }
  }
}

Args Args::parse_or_exit(int argc, char** argv, const std::vector<std::string>& options,
                         const std::vector<std::string>& flags, const std::string& usage) {
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--help" || arg == "-h") {
      std::fputs(usage.c_str(), stdout);
      std::exit(0);
    }
  }
  try {
    return Args(argc, argv, options, flags);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "%s: %s\n%s", argc > 0 ? argv[0] : "foothold", e.what(), usage.c_str());
    std::exit(2);
  }
}

bool Args::has(const std::string& name) const { return values_.count(name) > 0; }

std::optional<std::string> Args::get(const std::string& name) const {
  auto it = values_.find(name);
  if (it == values_.end()) return std::nullopt;
  return it->second;
}

std::string Args::get(const std::string& name, const std::string& fallback) const {
  return get(name).value_or(fallback);
}

double Args::get_double(const std::string& name, double fallback) const {
  auto value = get(name);
  return value ? parse_number(*value, name) : fallback;
}

int Args::get_int(const std::string& name, int fallback) const {
  auto value = get(name);
  if (!value) return fallback;
  const double number = parse_number(*value, name);
  if (number != static_cast<double>(static_cast<int>(number))) {
    throw std::invalid_argument(name + ": expected an integer, got '" + *value + "'");
  }
  return static_cast<int>(number);
}

std::vector<double> Args::get_doubles(const std::string& name, std::size_t count) const {
  auto value = get(name);
  if (!value) throw std::invalid_argument(name + " is required");
  std::vector<double> numbers;
  std::stringstream in(*value);
  std::string part;
  while (std::getline(in, part, ',')) numbers.push_back(parse_number(part, name));
  if (numbers.size() != count) {
    throw std::invalid_argument(name + ": expected " + std::to_string(count) +
                                " comma-separated numbers, got '" + *value + "'");
  }
  return numbers;
}

}  // namespace foothold
