// Template part of config.hpp; include config.hpp instead.
#pragma once

#include <typeinfo>

namespace foothold {
namespace config_detail {
template <class T>
const char* type_name() {
  if constexpr (std::is_same_v<T, bool>) return "true or false";
  if constexpr (std::is_integral_v<T>) return "an integer";
  if constexpr (std::is_floating_point_v<T>) return "a number";
  if constexpr (std::is_same_v<T, std::string>) return "a string";
  return "a list";
}
std::string describe(const YAML::Node& node);
}  // namespace config_detail

template <class T>
T Config::get(const std::string& key) const {
  YAML::Node value = lookup(key);
  if (!value.IsDefined() || value.IsNull()) fail(key, "missing");
  try {
    if constexpr (std::is_same_v<T, std::string>) {
      if (!value.IsScalar()) throw YAML::BadConversion(value.Mark());
    }
    return value.as<T>();
  } catch (const YAML::Exception&) {
    fail(key, std::string("expected ") + config_detail::type_name<T>() + ", got " +
                  config_detail::describe(value));
  }
}

template <class T>
T Config::get(const std::string& key, const T& fallback) const {
  if (!has(key)) return fallback;
  return get<T>(key);
}

}  // namespace foothold
