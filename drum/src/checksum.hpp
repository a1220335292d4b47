#pragma once
// FNV-1a 64-bit hash of a file's bytes: detects a damaged checkpoint or bed file (not a cryptographic guarantee).
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace millsound::drum {

inline std::string fnv1a64_hex(std::string_view data) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : data) h = (h ^ c) * 0x100000001b3ull;
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace millsound::drum
