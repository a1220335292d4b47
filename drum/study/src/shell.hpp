#pragma once
// The study's one way to run a shipped Python script (the report's and the estimates' figures).
#include <string>

namespace millsound::study::detail {

/// s quoted for /bin/sh: inside single quotes, a ' written as '\''.
inline std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

}  // namespace millsound::study::detail
