#pragma once
// The one number formatter of the modules that build on acoustics (acoustics itself, the mill's scene schema,
// the study's tables and CSV files), beside the other output helper (atomic_file.hpp). kernels/ depends on no
// other module, so the engine's messages keep their own copy (kernels/src/number_text.hpp).
#include <cmath>
#include <cstdio>
#include <string>

namespace millsound::acoustics {

/// v as printf's %.<significant_digits>g: the shorter of fixed and exponent form; 17 digits read back to the
/// same double; inf and nan as "inf", "-inf", "nan".
inline std::string number_text(double v, int significant_digits) {
  char b[64];
  std::snprintf(b, sizeof b, "%.*g", significant_digits, v);
  return b;
}

/// number_text(v, significant_digits), or `missing` where v is not finite (an empty CSV cell, "n/a" in a table).
inline std::string number_text(double v, int significant_digits, const char* missing) {
  return std::isfinite(v) ? number_text(v, significant_digits) : missing;
}

}  // namespace millsound::acoustics
