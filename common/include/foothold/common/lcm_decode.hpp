// Decoding LCM bytes into a typed message, with reasons a person can act on. Shared by
// LcmNode (live messages) and the event-log reader (one-shot modes).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "foothold/common/validate.hpp"

namespace foothold {

/// The 8-byte big-endian fingerprint at the start of an encoded message (0 if too short).
uint64_t read_fingerprint(const void* data, std::size_t size);

namespace lcm_decode_detail {
[[noreturn]] void throw_foreign(uint64_t got, uint64_t expected, const char* type_name);
[[noreturn]] void throw_truncated(std::size_t size, const char* type_name);
}  // namespace lcm_decode_detail

/// Decodes `data` as Msg. Throws InvalidInput: "foreign message: fingerprint ... is not
/// bot_core.pose_t" or "truncated or malformed bot_core.pose_t (17 bytes)".
template <class Msg>
void decode_message(const void* data, std::size_t size, Msg* msg) {
  const uint64_t fingerprint = read_fingerprint(data, size);
  const uint64_t expected = static_cast<uint64_t>(Msg::getHash());
  if (size >= 8 && fingerprint != expected) {
    lcm_decode_detail::throw_foreign(fingerprint, expected, Msg::getTypeName());
  }
  const int used = msg->decode(data, 0, static_cast<int>(size));
  if (used < 0 || static_cast<std::size_t>(used) != size) {
    lcm_decode_detail::throw_truncated(size, Msg::getTypeName());
  }
}

}  // namespace foothold
