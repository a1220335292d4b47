// The spread of an answer and the "supported" rule (spread.hpp).
#include "millsound/study/spread.hpp"

namespace millsound::study {

Spread spread_of(std::span<const double> values) {
  Spread s;
  double sum = 0.0;
  for (double v : values)
    if (std::isfinite(v)) sum += v, ++s.n;
  if (s.n == 0) return s;
  s.mean = sum / static_cast<double>(s.n);
  if (s.n < 2) return s;
  double ss = 0.0;  // two passes: no cancellation for values with a large common offset
  for (double v : values)
    if (std::isfinite(v)) ss += (v - s.mean) * (v - s.mean);
  s.sd = std::sqrt(ss / static_cast<double>(s.n - 1));
  s.cv = s.mean != 0.0 ? s.sd / std::abs(s.mean) : std::numeric_limits<double>::quiet_NaN();
  return s;
}

const char* to_string(Support s) {
  switch (s) {
    case Support::supported: return "supported";
    case Support::within_spread: return "within the spread";
    case Support::unmeasured: return "spread unmeasured";
  }
  return "?";
}

Difference difference_of(const Spread& a, const Spread& b) {
  Difference d;
  if (a.n == 0 || b.n == 0) return d;
  d.delta = b.mean - a.mean;
  if (a.mean != 0.0) d.relative = d.delta / std::abs(a.mean);
  if (!a.measured() || !b.measured()) return d;
  d.standard_error = std::sqrt(a.sd * a.sd / static_cast<double>(a.n) + b.sd * b.sd / static_cast<double>(b.n));
  d.threshold = kSupportFactor * d.standard_error;
  d.verdict = std::abs(d.delta) > d.threshold ? Support::supported : Support::within_spread;
  return d;
}

}  // namespace millsound::study
