#include "foothold/common/lcm_decode.hpp"

#include <cstdio>

namespace foothold {

uint64_t read_fingerprint(const void* data, std::size_t size) {
  if (size < 8) return 0;
  const auto* bytes = static_cast<const uint8_t*>(data);
  uint64_t fingerprint = 0;
  for (int i = 0; i < 8; ++i) fingerprint = (fingerprint << 8) | bytes[i];
  return fingerprint;
}

namespace lcm_decode_detail {

void throw_foreign(uint64_t got, uint64_t expected, const char* type_name) {
  char text[160];
  std::snprintf(text, sizeof text, "foreign message: fingerprint %016llx is not %s (%016llx)",
                static_cast<unsigned long long>(got), type_name,
                static_cast<unsigned long long>(expected));
  throw InvalidInput(text);
}

void throw_truncated(std::size_t size, const char* type_name) {
  throw InvalidInput(std::string("truncated or malformed ") + type_name + " (" +
                     std::to_string(size) + " bytes)");
}

}  // namespace lcm_decode_detail
}  // namespace foothold
