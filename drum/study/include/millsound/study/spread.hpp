#pragma once
// The spread of an answer (issue 12 point 3): mean, sample standard deviation and coefficient of variation of
// a quantity over windows of one run or over replicate runs (filling seeds), and the rule that decides whether
// a difference between two such answers is a trend or lies within their spread.
//
// Rule (difference_of): b − a is "supported" when |Δ| > kSupportFactor · sqrt(sd_a²/n_a + sd_b²/n_b), i.e. more
// than two standard errors of the difference of the means (about the 95 % level for normal scatter); "within
// the spread" otherwise. With fewer than two values on either side the spread is not measured and the rule
// says so ("unmeasured") rather than treating a missing sd as zero.
#include <cmath>
#include <cstddef>
#include <limits>
#include <span>

namespace millsound::study {

inline constexpr double kSupportFactor = 2.0;  ///< standard errors of Δ a supported difference must exceed

/// Mean, sample standard deviation (n − 1), CV = sd / |mean| and count of a set of values; sd and cv are NaN
/// when n < 2 (unmeasured, never zero), mean is NaN when n = 0.
struct Spread {
  std::size_t n = 0;
  double mean = std::numeric_limits<double>::quiet_NaN();
  double sd = std::numeric_limits<double>::quiet_NaN();
  double cv = std::numeric_limits<double>::quiet_NaN();
  bool measured() const { return n >= 2; }
};

/// Spread of the finite values (NaN values are left out and not counted).
Spread spread_of(std::span<const double> values);

enum class Support { supported, within_spread, unmeasured };
/// "supported" | "within the spread" | "spread unmeasured"
const char* to_string(Support s);

/// A difference b − a between two answers and what the rule above makes of it.
struct Difference {
  double delta = std::numeric_limits<double>::quiet_NaN();      ///< mean_b − mean_a
  double relative = std::numeric_limits<double>::quiet_NaN();   ///< delta / |mean_a|
  double standard_error = std::numeric_limits<double>::quiet_NaN();  ///< sqrt(sd_a²/n_a + sd_b²/n_b)
  double threshold = std::numeric_limits<double>::quiet_NaN();  ///< kSupportFactor · standard_error
  Support verdict = Support::unmeasured;
};
Difference difference_of(const Spread& a, const Spread& b);

}  // namespace millsound::study
