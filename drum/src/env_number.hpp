#pragma once
// A number the tests force through the environment (README "Limits": MILLSOUND_MEMORY_BYTES, MILLSOUND_FREE_BYTES).
#include <cstdlib>
#include <optional>

namespace millsound::drum {

/// $name read as one number (strtod took the whole text), or nullopt when it is unset or no number.
inline std::optional<double> env_number(const char* name) {
  const char* text = std::getenv(name);
  if (!text) return std::nullopt;
  char* end = nullptr;
  const double v = std::strtod(text, &end);
  if (end == text || *end != '\0') return std::nullopt;
  return v;
}

}  // namespace millsound::drum
