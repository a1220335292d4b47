// Analysis: regimes, reading summaries, and the Eq. 6 fit through the study code path (synthetic data with
// known weights), its JSON and predictions.
#include <gtest/gtest.h>

#include <random>

#include "millsound/drum/study.hpp"
#include "millsound/drum/study_report.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;

TEST(Regime, MellmannFroudeRangesOnTheBedsRotation) {
  // shell Froude numbers straddling each boundary, bed fully carried (r = 1)
  EXPECT_EQ(study::classify_regime(1e-3, 1.0).name, "rolling");
  EXPECT_EQ(study::classify_regime(1e-2, 1.0).name, "cascading");
  EXPECT_EQ(study::classify_regime(0.5, 1.0).name, "cataracting");
  EXPECT_EQ(study::classify_regime(1.2, 1.0).name, "centrifuging");
  // a bed turning at 40% of the shell speed slips, whatever the Froude number
  EXPECT_EQ(study::classify_regime(1.2, 0.4).name, "slipping");
  // Fr_bed = r^2 Fr: the paper's 60 rpm in D = 635 mm (Fr = 1.28) with r = 0.8 cataracts instead of centrifuging
  const auto r = study::classify_regime(1.28, 0.8);
  EXPECT_NEAR(r.froude_bed, 0.64 * 1.28, 1e-12);
  EXPECT_EQ(r.name, "cataracting");
  EXPECT_NEAR(r.critical_speed_fraction, std::sqrt(1.28), 1e-12);
  // without a measured bed rotation the shell's Froude number decides
  EXPECT_EQ(study::classify_regime(0.05, std::nullopt).name, "cascading");
}

TEST(Analysis, SummaryWithoutE80IsRejectedNamingTheKey) {
  try {
    study::condition_from_summary({{"rpm", 45.0}}, "x", "x", "x/summary.json");
    FAIL() << "expected an error";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("x/summary.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("'fill_level'"), std::string::npos);
  }
}

TEST(Eq6, RecoversKnownWeightsFromSyntheticConditions) {
  // 20 synthetic conditions (the paper's grid) with random peaks and E80 = sum w_i P_i exactly
  ScratchDir d("eq6");
  const std::vector<double> w = {2e-4, 0.0, 5e-4, 1e-4, 3e-4, 7e-5};  // J/Pa; one zero weight
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(0.5, 5.0);
  std::vector<std::vector<double>> p_all;
  for (double fl : {0.35, 0.5})
    for (int rpm = 30; rpm <= 75; rpm += 5) {
      std::vector<double> p(6);
      double e80 = 0.0;
      for (int i = 0; i < 6; ++i) e80 += w[i] * (p[i] = u(rng));
      char name[32];
      std::snprintf(name, sizeof name, "FL%g_N%drpm", fl, rpm);
      write_synthetic_condition(d.path() / name, fl, rpm, e80, p);
      p_all.push_back(p);
    }
  const auto conds = study::load_conditions(d.path());
  ASSERT_EQ(conds.size(), 20u);
  for (bool nonneg : {false, true}) {
    acoustics::FitOptions o;
    o.nonnegative = nonneg;
    const auto fit = study::fit_eq6(conds, 0, {}, o);
    ASSERT_EQ(fit.result.weights_j_per_pa.size(), 6u);
    // exact data: the weights come back to rounding (condition number of a random 20x6 design is O(10))
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(fit.result.weights_j_per_pa[i], w[i], 1e-12) << "w" << i + 1 << " nnls=" << nonneg;
    ASSERT_TRUE(fit.result.r2.has_value());
    EXPECT_NEAR(*fit.result.r2, 1.0, 1e-12);
    ASSERT_TRUE(fit.result.loo_rmse_j.has_value());
    EXPECT_LT(*fit.result.loo_rmse_j, 1e-12);
    EXPECT_EQ(fit.sensor_name, "bottom");
    EXPECT_NEAR(fit.peak_frequencies_hz[2], 11600.0, 1e-9);
    // JSON round trip and prediction of a new condition
    const auto back = study::eq6_from_json(study::eq6_to_json(fit));
    study::ConditionResult fresh = conds[3];
    fresh.peaks[0] = {{5810, 1.0}, {7180, 2.0}, {11600, 3.0}, {13500, 4.0}, {15900, 5.0}, {21300, 6.0}};
    double want = 0.0;
    for (int i = 0; i < 6; ++i) want += w[i] * (i + 1.0);
    EXPECT_NEAR(study::predict_e80(back, fresh), want, 1e-12);
  }
}

TEST(Eq6, NoisyDataGivesHonestLeaveOneOutAndASubsetOfPeaks) {
  ScratchDir d("eq6n");
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(0.5, 5.0);
  std::normal_distribution<double> noise(0.0, 1e-4);
  for (int k = 0; k < 12; ++k) {
    std::vector<double> p(6);
    for (auto& x : p) x = u(rng);
    const double e80 = 4e-4 * p[0] + 2e-4 * p[2] + noise(rng);
    std::string name = "c";
    name += std::to_string(10 + k);  // appended, not "c" + ...: g++ 12 reports a false -Wrestrict on operator+
    write_synthetic_condition(d.path() / name, 0.5, 30.0 + k, e80, p);
  }
  const auto conds = study::load_conditions(d.path());
  const auto fit = study::fit_eq6(conds, 0, {1, 3}, {});
  ASSERT_EQ(fit.peaks, (std::vector<std::size_t>{1, 3}));
  // noise sigma = 1e-4 J on 12 points: a weight's standard error is about sigma / sqrt(sum P^2) ~ 1e-5 (2e-5 with
  // the two peaks correlated), so 1.2e-4 is more than 5 standard errors: fails only if the fit is wrong
  EXPECT_NEAR(fit.result.weights_j_per_pa[0], 4e-4, 1.2e-4);
  EXPECT_NEAR(fit.result.weights_j_per_pa[1], 2e-4, 1.2e-4);
  ASSERT_TRUE(fit.result.loo_rmse_j.has_value());
  EXPECT_GT(*fit.result.loo_rmse_j, fit.result.rmse_j);  // predicting an unseen condition is harder than fitting it
  EXPECT_THROW(study::fit_eq6(conds, 0, {7}, {}), std::runtime_error);   // P7 does not exist
  EXPECT_THROW(study::fit_eq6(conds, 1, {}, {}), std::runtime_error);    // sensor 1 does not exist
}

TEST(Analysis, PngSizeReadsTheHeader) {
  ScratchDir d("png");
  // 8-byte signature, IHDR length 13, "IHDR", width 960, height 720 (big-endian)
  const unsigned char png[24] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n', 0, 0, 0, 13, 'I', 'H', 'D', 'R',
                                 0, 0, 0x03, 0xC0, 0, 0, 0x02, 0xD0};
  std::ofstream(d.path() / "a.png", std::ios::binary).write(reinterpret_cast<const char*>(png), sizeof png);
  const auto s = study::png_size(d.path() / "a.png");
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->width, 960u);
  EXPECT_EQ(s->height, 720u);
  write(d.path() / "b.png", "not a png at all, but long enough");
  EXPECT_FALSE(study::png_size(d.path() / "b.png").has_value());
  EXPECT_FALSE(study::png_size(d.path() / "missing.png").has_value());
}
