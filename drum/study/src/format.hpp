#pragma once
// Number formatting shared by the study's text outputs (CSV cells, report.md, messages).
#include <cmath>
#include <cstdio>
#include <string>

namespace millsound::study::detail {

/// `v` printed with a printf spec such as "%.17g" (CSV: round-trips a double) or "%.4g" (tables); `missing`
/// when v is not finite (an empty CSV cell, "n/a" in a table).
inline std::string format_number(double v, const char* spec, const char* missing) {
  if (!std::isfinite(v)) return missing;
  char b[40];
  std::snprintf(b, sizeof b, spec, v);
  return b;
}

}  // namespace millsound::study::detail
