// The Chung & Ooi suite as a library call: its verdict and bookkeeping (every test 1-8 checked, test 8's case B
// listed as not covered, known differences reported with their note, not gated), and that it can fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <string>

#include "millsound/validation/chung_ooi.hpp"

TEST(Validation, ChungOoiSuitePassesAndCoversTests1To8) {
  // the suite's own verdict (gated checks) and its bookkeeping: every test 1-8 has gated checks, test 8's case B
  // is listed as not covered, the known differences are reported (tests 5, 6 and 8) but do not fail it
  const auto report = millsound::validation::run_chung_ooi();
  EXPECT_TRUE(report.passed()) << millsound::validation::validation_markdown(report);
  for (int t = 1; t <= 8; ++t)
    EXPECT_TRUE(std::any_of(report.checks.begin(), report.checks.end(), [&](const auto& c) { return c.test == t && c.gated; })) << t;
  ASSERT_EQ(report.not_covered.size(), 1u);
  EXPECT_EQ(report.not_covered[0].test, 8);
  EXPECT_NE(report.not_covered[0].reason.find("case B"), std::string::npos);
  EXPECT_GT(report.differences(), 0u);
  for (const auto& c : report.checks) EXPECT_TRUE(c.gated || !c.note.empty()) << c.quantity;
  // test 8's pair law: both materials and sizes, 17 spins x 2 materials x (peak force, duration, max overlap)
  const auto pair_law = std::count_if(report.checks.begin(), report.checks.end(), [](const auto& c) {
    return c.test == 8 && c.gated && (c.quantity == "peak_force_N" || c.quantity == "contact_duration_s" || c.quantity == "max_overlap_m");
  });
  EXPECT_EQ(pair_law, 2 * 17 * 3);
  // the Mindlin-Deresiewicz law (reference integrator): gated in tests 5, 6 and 8 where the published contact slides
  // throughout (within the figures' tolerances: passed() above), reported in the stick regime with its note
  const auto md = [](const auto& c) { return c.quantity.find("Mindlin-Deresiewicz") != std::string::npos; };
  for (int t : {5, 6, 8}) {
    EXPECT_TRUE(std::any_of(report.checks.begin(), report.checks.end(), [&](const auto& c) { return c.test == t && md(c) && c.gated; })) << t;
    EXPECT_TRUE(std::any_of(report.checks.begin(), report.checks.end(), [&](const auto& c) {
      return c.test == t && md(c) && !c.gated && c.note.find("Mindlin-Deresiewicz") != std::string::npos;
    })) << t;
  }
  // test 5's gross-slip points below 3.5 (1 + e) = 7 are gated for the law (x = 4.997, 6.0 on both figures)
  EXPECT_GE(std::count_if(report.checks.begin(), report.checks.end(),
                          [&](const auto& c) { return c.test == 5 && md(c) && c.gated && c.x < 7.0; }),
            4);
  // the stick-regime measurement: the engine's spring keeps the contact point's direction (+0.957), k_t x 0.347
  // (k_t / k_n = 2/7) reverses it (-1.006), Mindlin-Deresiewicz at Mindlin's k_t lowers it (+0.417)
  const auto row = [&](const std::string& integrator, const std::string& law, double scale) {
    const auto it = std::find_if(report.stick_regime.begin(), report.stick_regime.end(), [&](const auto& r) {
      return r.test == 5 && r.integrator == integrator && r.law == law && std::abs(r.stiffness_scale - scale) < 0.01 &&
             r.steps_per_contact == 400.0;
    });
    EXPECT_NE(it, report.stick_regime.end()) << integrator << " " << law << " " << scale;
    return it == report.stick_regime.end() ? 0.0 : it->rebound_ratio;
  };
  EXPECT_GT(row("engine", "no-slip Mindlin spring", 1.0), 0.9);
  EXPECT_NEAR(row("reference", "no-slip Mindlin spring", 1.0), row("engine", "no-slip Mindlin spring", 1.0), 1e-3);
  EXPECT_LT(row("reference", "no-slip Mindlin spring", 0.347), -0.9);
  EXPECT_GT(row("reference", "Mindlin-Deresiewicz", 1.0), 0.3);
  EXPECT_LT(row("reference", "Mindlin-Deresiewicz", 1.0), 0.55);
  // coarse contacts: the Hertz checks leave their 1e-4 tolerance (Verlet at 10 steps/contact is ~1 % off)
  const auto coarse = millsound::validation::run_chung_ooi({.steps_per_contact = 10.0});
  EXPECT_FALSE(coarse.passed());
}

TEST(Validation, Test8FailsWithOneMaterialForBothSpheres) {
  // the engine before per-particle materials: sphere 2 as soft and light as sphere 1 (E* halves), so every
  // test 8 pair-law check leaves its tolerance, and the verdict fails; nothing else changes
  const auto report = millsound::validation::run_chung_ooi({.one_material_pairs = true});
  EXPECT_FALSE(report.passed());
  for (const auto& c : report.checks) {
    if (c.pass()) continue;
    EXPECT_EQ(c.test, 8) << c.quantity;
    EXPECT_TRUE(c.quantity == "peak_force_N" || c.quantity == "contact_duration_s" || c.quantity == "max_overlap_m") << c.quantity;
  }
  EXPECT_EQ(report.failed(), 2u * 17u * 3u);
}
