#pragma once
// The engine's number formatter for its messages (private to kernels/src). The same rule as the modules above
// it use (millsound/acoustics/number_text.hpp): kernels/ depends on no other module, so it cannot include that one.
#include <cstdio>
#include <string>

namespace millsound::kernels {

/// v as printf's %.<significant_digits>g (what std::ostream prints at that precision).
inline std::string number_text(double v, int significant_digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", significant_digits, v);
  return b;
}

}  // namespace millsound::kernels
