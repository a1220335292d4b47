// The Chung & Ooi suite as a library call: its verdict and bookkeeping (every test 1-7 checked, test 8 listed as
// not covered, known differences reported with their note, not gated), and that it can fail.
#include <gtest/gtest.h>

#include <algorithm>

#include "millsound/validation/chung_ooi.hpp"

TEST(Validation, ChungOoiSuitePassesAndCoversTests1To7) {
  // the suite's own verdict (gated checks) and its bookkeeping: every test 1-7 has checks, test 8 is listed
  // as not covered, the known differences are reported (tests 5 and 6) but do not fail it
  const auto report = millsound::validation::run_chung_ooi();
  EXPECT_TRUE(report.passed()) << millsound::validation::validation_markdown(report);
  for (int t = 1; t <= 7; ++t)
    EXPECT_TRUE(std::any_of(report.checks.begin(), report.checks.end(), [&](const auto& c) { return c.test == t && c.gated; })) << t;
  ASSERT_EQ(report.not_covered.size(), 1u);
  EXPECT_EQ(report.not_covered[0].test, 8);
  EXPECT_GT(report.differences(), 0u);
  for (const auto& c : report.checks) EXPECT_TRUE(c.gated || !c.note.empty()) << c.quantity;
  // coarse contacts: the Hertz checks leave their 1e-4 tolerance (Verlet at 10 steps/contact is ~1 % off)
  const auto coarse = millsound::validation::run_chung_ooi({.steps_per_contact = 10.0});
  EXPECT_FALSE(coarse.passed());
}
