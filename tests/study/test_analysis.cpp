// Analysis: regimes, reading summaries, and the Eq. 6 fit through the study code path (synthetic data with
// known weights), its JSON and predictions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "millsound/study/analysis.hpp"
#include "millsound/study/report.hpp"
#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;

namespace {
study::FlowMeasures measured(double wall_layer, double corotating, double airborne) {
  study::FlowMeasures m;
  m.shell_layer_rotation_ratio = wall_layer, m.corotating_fraction = corotating, m.airborne_fraction = airborne;
  return m;
}
}  // namespace

TEST(Regime, NamedFromTheMeasuredFlowInMellmannsOrder) {
  // the paper sweep's recording-window means (the single-seed sweep of 2026-12-15; drum/study/report/paper_replicates has the replicated one): FL 0.35, 45 rpm slips on the smooth
  // shell (wall layer 0.36, 2 % co-rotating); FL 0.5, 45 rpm cascades (0.65, 44 %); the thresholds decide in
  // the order slip, centrifuge, flight, Froude
  const double fr45 = 0.7187;
  EXPECT_EQ(study::classify_regime(fr45, measured(0.36, 0.02, 0.004)).name, "slipping");
  EXPECT_EQ(study::classify_regime(fr45, measured(0.65, 0.44, 0.003)).name, "cascading");
  EXPECT_EQ(study::classify_regime(1.28, measured(0.61, 0.36, 0.015)).name, "cataracting");
  EXPECT_EQ(study::classify_regime(1.5, measured(0.99, 0.95, 0.0)).name, "centrifuging");
  // slip decides first: a slipping bed with balls in flight is still slipping
  EXPECT_EQ(study::classify_regime(2.0, measured(0.4, 0.02, 0.05)).name, "slipping");
  // at each threshold the named side is the >= side for fractions and the < side for the slip ratio
  EXPECT_EQ(study::classify_regime(fr45, measured(study::kSlipShellLayerRatio, 0.4, 0.0)).name, "cascading");
  EXPECT_EQ(study::classify_regime(fr45, measured(0.7, 0.4, study::kCataractingAirborneFraction)).name, "cataracting");
  EXPECT_EQ(study::classify_regime(fr45, measured(0.7, study::kCentrifugingCorotatingFraction, 0.0)).name, "centrifuging");
  // a carried bed without flight: rolling below Fr_bed = 10^-2.5 on the wall layer's rotation, cascading above
  const auto slow = study::classify_regime(4e-3, measured(0.8, 0.5, 0.0));
  EXPECT_NEAR(slow.froude_bed, 0.64 * 4e-3, 1e-15);
  EXPECT_EQ(slow.name, "rolling");
  EXPECT_EQ(study::classify_regime(1e-2, measured(0.8, 0.5, 0.0)).name, "cascading");
  // the bed's mean rotation is reported, never decides (a cascading bed reads 0.35-0.47)
  auto m = measured(0.65, 0.44, 0.003);
  m.bed_rotation_ratio = 0.2;
  const auto r = study::classify_regime(fr45, m);
  EXPECT_EQ(r.name, "cascading");
  EXPECT_NEAR(r.critical_speed_fraction, std::sqrt(fr45), 1e-12);
  EXPECT_NE(r.reason.find("Fr_bed"), std::string::npos) << r.reason;
  EXPECT_NE(study::classify_regime(fr45, measured(0.36, 0.02, 0.0)).reason.find("0.36"), std::string::npos);
}

TEST(Regime, OlderSummariesFallBackToMellmannsFroudeRanges) {
  // no flight or co-rotation measured: Table 1 ranges on Fr_bed (wall layer ratio when known, else 1)
  const study::FlowMeasures none;
  EXPECT_EQ(study::classify_regime(1e-3, none).name, "rolling");
  EXPECT_EQ(study::classify_regime(1e-2, none).name, "cascading");
  EXPECT_EQ(study::classify_regime(0.5, none).name, "cataracting");
  EXPECT_EQ(study::classify_regime(1.2, none).name, "centrifuging");
  study::FlowMeasures wall_only;
  wall_only.shell_layer_rotation_ratio = 0.8;
  const auto r = study::classify_regime(1.28, wall_only);  // Fr_bed = 0.64 * 1.28 = 0.82
  EXPECT_NEAR(r.froude_bed, 0.64 * 1.28, 1e-12);
  EXPECT_EQ(r.name, "cataracting");
  EXPECT_NE(r.reason.find("Froude ranges only"), std::string::npos);
  wall_only.shell_layer_rotation_ratio = 0.4;
  EXPECT_EQ(study::classify_regime(1.28, wall_only).name, "slipping");
}

TEST(Analysis, PearsonAndPeakCorrelations) {
  EXPECT_NEAR(study::pearson({1, 2, 3, 4}, {2, 4, 6, 8}), 1.0, 1e-15);
  EXPECT_NEAR(study::pearson({1, 2, 3, 4}, {8, 6, 4, 2}), -1.0, 1e-15);
  EXPECT_NEAR(study::pearson({1, 2, 3}, {1, 3, 2}), 0.5, 1e-15);  // cov 0.5 / (1 * 1)
  EXPECT_TRUE(std::isnan(study::pearson({1, 1, 1}, {1, 2, 3})));
  EXPECT_THROW(study::pearson({1, 2}, {1, 2, 3}), std::invalid_argument);
  // conditions whose P1 follows E80 exactly and whose P2 follows the impact rate exactly
  std::vector<study::ConditionResult> conds;
  const std::vector<double> e80 = {1e-4, 2e-4, 1.5e-4, 3e-4}, rate = {5000, 4000, 9000, 7000};
  for (std::size_t k = 0; k < e80.size(); ++k) {
    study::ConditionResult c;
    c.name = "c" + std::to_string(k);
    c.e80_J = e80[k];
    c.run.statistics.impacts_per_s = rate[k];
    c.sensors = {"bottom"};
    c.peaks = {{{5810.0, 2e3 * e80[k]}, {7180.0, 1e-4 * rate[k]}}};
    conds.push_back(c);
  }
  const auto fit = study::fit_eq6(conds, 0, {}, {});
  const auto pc = study::peak_correlations(fit, conds);
  ASSERT_EQ(pc.peaks, (std::vector<std::size_t>{1, 2}));
  EXPECT_NEAR(pc.with_e80[0], 1.0, 1e-12);
  EXPECT_NEAR(pc.with_impact_rate[1], 1.0, 1e-12);
  EXPECT_NEAR(pc.with_impact_rate[0], pc.e80_with_impact_rate, 1e-12);
  EXPECT_NEAR(pc.with_e80[1], pc.e80_with_impact_rate, 1e-12);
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
