// Signal features against synthetic signals with known answers (a sinusoid's band energy, impacts at known times:
// their count and Campbell's rate), the held-out splits (a condition's seeds never on both sides), the estimator
// names and the fitted estimator's JSON.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <set>

#include "millsound/acoustics/synthesis.hpp"
#include "millsound/study/estimators.hpp"
#include "millsound/study/features.hpp"
#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;
using millsound::testutil::error_of;

namespace {

study::SignalSettings table1_settings() {
  study::SignalSettings st;
  st.sample_rate_hz = 1e5;
  for (const acoustics::Mode& m : acoustics::table1_modes()) st.mode_frequencies_hz.push_back(m.f_hz);
  return st;  // the paper's spectrum: rectangular window, one segment, P_i within f_i +- 500 Hz
}

/// Table 1's ring-down of unit impacts at the given sample indices (on the grid: each starts with its full jump).
std::vector<double> impacts_signal(const std::vector<std::size_t>& at, const std::vector<double>& amplitude, std::size_t samples) {
  acoustics::SourceTerms src;
  src.sensor_names = {"s"};
  for (std::size_t k = 0; k < at.size(); ++k) src.t_s.push_back(static_cast<double>(at[k]) / 1e5), src.amplitude.push_back(amplitude[k]);
  src.impacts_used = src.impacts_in_list = at.size();
  acoustics::SampleGrid grid;
  grid.sample_rate_hz = 1e5;
  grid.samples = samples;
  const std::vector<acoustics::Mode> modes = acoustics::table1_modes();
  const acoustics::Signal s = acoustics::synthesise_modal(src, modes, grid);
  return std::vector<double>(s.channel(0), s.channel(0) + samples);
}

/// n impacts in [10 ms, 500 ms] at random times at least 2 ms apart, then 0.5 s of silence: a 1 s window whose
/// ring-downs have died away at both ends (no jump where the FFT wraps the window round).
std::vector<std::size_t> impact_times(std::size_t n, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<std::size_t> u(1000, 50000);
  std::vector<std::size_t> at;
  while (at.size() < n) {
    const std::size_t t = u(rng);
    if (std::all_of(at.begin(), at.end(), [&](std::size_t o) { return (t > o ? t - o : o - t) >= 200; })) at.push_back(t);
  }
  std::sort(at.begin(), at.end());
  return at;
}

}  // namespace

// A sinusoid of amplitude A on a bin at mode 3's frequency: Parseval puts A^2/2 in mode 3's band and in the whole
// band, nothing in the other bands or above the modes; its peak P3 reads A (rect window, on a bin).
TEST(Features, BandMeanSquareOfASinusoidIsHalfItsAmplitudeSquared) {
  const study::SignalSettings st = table1_settings();
  const study::FeatureSettings fs = study::feature_settings(st, acoustics::table1_modes());
  const std::size_t n = 20000;  // df = 5 Hz: 11600 Hz is bin 2320
  const double a = 1.7;
  std::vector<double> x(n);
  for (std::size_t k = 0; k < n; ++k) x[k] = a * std::sin(2.0 * std::numbers::pi * 11600.0 * static_cast<double>(k) / 1e5);
  const study::SignalFeatures f = study::signal_features(x.data(), n, st, fs);
  ASSERT_EQ(f.band_ms_pa2.size(), 6u);
  EXPECT_NEAR(f.band_ms_pa2[2], a * a / 2.0, 1e-12);  // rounding of 2e4 products only
  EXPECT_NEAR(f.broadband_ms_pa2, a * a / 2.0, 1e-12);
  for (std::size_t m : {0u, 1u, 3u, 4u, 5u}) EXPECT_LT(f.band_ms_pa2[m], 1e-20) << "mode " << m + 1 << ": an on-bin sinusoid leaks nothing";
  EXPECT_LT(f.transient_ms_pa2, 1e-20);
  EXPECT_EQ(f.burst_rate_per_s, 0.0);
  EXPECT_NEAR(f.peaks_pa[2], a, 1e-12);
  EXPECT_NEAR(f.crest_factor, std::sqrt(2.0), 1e-3);  // sampled maximum within (2 pi 11600 / 1e5)^2 / 8 of A
  EXPECT_NEAR(f.envelope_kurtosis, 1.0, 1e-9);        // a constant envelope
}

// 50 equal impacts at known times in a 1 s window: each starts with a jump (Table 1's phases) whose transient above
// the modes is one burst, so the count is exactly 50; Campbell's rate of isolated equal pulses is
// lambda / (1 - 3 lambda tau_h) (the sample kurtosis lacks the 3 c2^2 of overlapping pulses), 50.07 /s for
// tau_h ~ 5e-5 s: within 3 % of the true 50 /s (the pulse's tau_h is computed on a 0.5 s record, the window is 1 s).
TEST(Features, BurstsAndShotNoiseRateCountKnownImpacts) {
  const study::SignalSettings st = table1_settings();
  const study::FeatureSettings fs = study::feature_settings(st, acoustics::table1_modes());
  EXPECT_NEAR(fs.transient_cut_hz, 21300.0 + 1000.0, 1e-9);
  EXPECT_GT(fs.transient_pulse_s, 1e-5);
  EXPECT_LT(fs.transient_pulse_s, 1e-3);
  const std::vector<std::size_t> at = impact_times(50, 1);
  const std::vector<double> x = impacts_signal(at, std::vector<double>(at.size(), 1.0), 100000);
  const study::SignalFeatures f = study::signal_features(x.data(), x.size(), st, fs);
  EXPECT_EQ(f.burst_rate_per_s, 50.0);
  EXPECT_NEAR(f.shot_rate_per_s, 50.0, 0.03 * 50.0);
  // twice as many impacts: twice the rate, by both
  const std::vector<std::size_t> at2 = impact_times(100, 2);
  const std::vector<double> x2 = impacts_signal(at2, std::vector<double>(at2.size(), 1.0), 100000);
  const study::SignalFeatures f2 = study::signal_features(x2.data(), x2.size(), st, fs);
  EXPECT_EQ(f2.burst_rate_per_s, 100.0);
  EXPECT_NEAR(f2.shot_rate_per_s, 100.0, 0.03 * 100.0);
  // the rate proxies do not depend on the level, the mean squares go with its square
  std::vector<double> loud = x;
  for (double& v : loud) v *= 3.0;
  const study::SignalFeatures fl = study::signal_features(loud.data(), loud.size(), st, fs);
  EXPECT_EQ(fl.burst_rate_per_s, f.burst_rate_per_s);
  EXPECT_NEAR(fl.shot_rate_per_s, f.shot_rate_per_s, 1e-9 * f.shot_rate_per_s);
  EXPECT_NEAR(fl.transient_ms_pa2, 9.0 * f.transient_ms_pa2, 1e-9 * fl.transient_ms_pa2);
}

// Unequal impacts: Campbell's rate counts the impacts the sensor effectively hears, N_eff = (sum a^2)^2 / sum a^4 per
// second: half at amplitude 1 and half at 2 give N_eff = (2.5 N)^2 / (8.5 N) = 0.735 N.
TEST(Features, ShotNoiseRateIsTheEffectiveNumberOfImpacts) {
  const study::SignalSettings st = table1_settings();
  const study::FeatureSettings fs = study::feature_settings(st, acoustics::table1_modes());
  const std::vector<std::size_t> at = impact_times(80, 3);
  std::vector<double> a(at.size());
  for (std::size_t k = 0; k < a.size(); ++k) a[k] = k % 2 ? 2.0 : 1.0;
  const std::vector<double> x = impacts_signal(at, a, 100000);
  const study::SignalFeatures f = study::signal_features(x.data(), x.size(), st, fs);
  EXPECT_NEAR(f.shot_rate_per_s, 80.0 * 2.5 * 2.5 / 8.5, 0.03 * 80.0 * 2.5 * 2.5 / 8.5);
  EXPECT_EQ(study::shot_noise_rate(2.9, 1e-4), 0.0) << "no excess kurtosis: no rate";
  EXPECT_EQ(study::count_bursts({0.0, 2.0, 0.0, 2.0, 0.0, 0.0, 0.0, 2.0}, 1.0, 2), 2u) << "a rise within the dead time is the same burst";
  std::vector<double> bad(100, 0.0);
  bad[7] = std::nan("");
  EXPECT_NE(error_of([&] { study::signal_features(bad.data(), bad.size(), st, fs); }).find("sample 7"), std::string::npos);
}

// The held-out splits of the paper's grid, and of a sweep with replicates: every split trains and tests whole
// conditions, so no seed of a tested condition is in its training set, and leaving one condition out leaves all
// its seeds out (the prediction equals a fit to the other conditions' rows only).
TEST(Estimators, SplitsKeepEveryConditionsSeedsOnOneSide) {
  std::vector<study::ReplicateGroup> paper;
  for (double fl : {0.35, 0.5})
    for (int rpm = 30; rpm <= 75; rpm += 5) {
      study::ReplicateGroup g;
      g.fill_level_requested = fl;
      g.rpm = rpm;
      paper.push_back(g);
    }
  const std::vector<study::Split> splits = study::held_out_splits(paper);
  std::vector<std::string> names;
  for (const auto& s : splits) names.push_back(s.name);
  EXPECT_EQ(names, (std::vector<std::string>{"speeds 30-50 -> 55-75 rpm", "speeds 55-75 -> 30-50 rpm", "speeds 30,40,50,60,70 -> 35,45,55,65,75 rpm",
                                             "speeds 35,45,55,65,75 -> 30,40,50,60,70 rpm", "FL 0.35 -> FL 0.5", "FL 0.5 -> FL 0.35"}));
  for (std::size_t g = 0; g < paper.size(); ++g) {
    EXPECT_EQ(splits[0].train_group[g], paper[g].rpm <= 50.0);
    EXPECT_EQ(splits[4].train_group[g], paper[g].fill_level_requested == 0.35);
  }

  const study::Sweep sweep = study::load_sweep(sweeps_dir() / "tiny_replicates.toml");
  ScratchDir d("estimator_splits");
  study::run_sweep(sweep, sweep_opts(d.path(), [](const study::RunRequest& r) {
                     const double fl = r.scene->drum.fill_level, rpm = r.scene->drum.rpm, seed = static_cast<double>(r.scene->seed);
                     const std::vector<double> p = {rpm / 10.0 * (1.0 + 0.05 * seed), 1.0 + fl, 0.02 * rpm * rpm * fl / seed, 4.0, 5.0, 6.0};
                     write_synthetic_condition(r.out_dir, fl, rpm, 1e-4 * (1.0 + fl) * (1.0 + 0.001 * rpm * seed), p, drum::scene_to_json(*r.scene));
                     return read_json(r.out_dir / "summary.json");
                   }));
  const auto conds = study::load_conditions(d.path());
  ASSERT_EQ(conds.size(), 8u);
  const study::EstimatorComparison c = study::compare_estimators(conds, 0, {1, 3}, {});
  ASSERT_EQ(c.groups.size(), 4u);
  EXPECT_EQ(c.seeds, 2u);
  ASSERT_FALSE(c.splits.empty());
  for (const study::Split& s : c.splits) {
    std::set<std::string> train, test;
    for (std::size_t r = 0; r < c.rows.size(); ++r) (s.train_group[c.group_of_row[r]] ? train : test).insert(c.groups[c.group_of_row[r]].name);
    for (const std::string& n : test) EXPECT_EQ(train.count(n), 0u) << s.name << ": " << n << " on both sides";
  }
  const study::EstimatorScore* eq6 = study::find_score(c, "eq6", study::Target::e80);
  ASSERT_NE(eq6, nullptr);
  ASSERT_TRUE(eq6->error.empty()) << eq6->error;
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    std::vector<std::size_t> others;
    for (std::size_t o = 0; o < c.rows.size(); ++o)
      if (c.group_of_row[o] != c.group_of_row[r]) others.push_back(o);
    ASSERT_EQ(others.size(), 6u) << "both seeds of " << c.rows[r] << " are left out";
    Eigen::MatrixXd x(6, 2);
    Eigen::VectorXd y(6);
    for (std::size_t i = 0; i < 6; ++i) {
      x(static_cast<Eigen::Index>(i), 0) = conds[others[i]].peaks[0][0].amplitude_pa;
      x(static_cast<Eigen::Index>(i), 1) = conds[others[i]].peaks[0][2].amplitude_pa;
      y(static_cast<Eigen::Index>(i)) = conds[others[i]].e80_J;
    }
    const auto fit = acoustics::fit_e80(x, y);
    EXPECT_NEAR(eq6->loo[r], fit.weights_j_per_pa[0] * conds[r].peaks[0][0].amplitude_pa + fit.weights_j_per_pa[1] * conds[r].peaks[0][2].amplitude_pa,
                1e-12 * conds[r].e80_J);
  }
  // the seeds' spread of the LOO error is measured (two replicate sets), the signal-only estimators say why they are absent
  EXPECT_EQ(eq6->loo_rmse_over_seeds.n, 2u);
  const study::EstimatorScore* bands = study::find_score(c, "bands", study::Target::e80);
  ASSERT_NE(bands, nullptr);
  EXPECT_NE(bands->error.find("unknown"), std::string::npos) << bands->error;
  // the estimator of the fit file, through its JSON
  const study::FittedEstimator fe = study::fitted_estimator(c, "eq6_nnls", 0, "bottom", {});
  const study::FittedEstimator back = study::estimator_from_json(nlohmann::json::parse(study::estimator_to_json(fe).dump()));
  EXPECT_EQ(back.choice, "eq6_nnls");
  EXPECT_EQ(back.label(), "eq6_nnls");
  ASSERT_EQ(back.targets.size(), 3u);
  for (const auto& t : back.targets) EXPECT_EQ(t.name, "eq6_nnls") << "--estimator NAME: that estimator on every target";
  study::SignalFeatures f;
  for (const auto& p : conds[0].peaks[0]) f.peaks_pa.push_back(p.amplitude_pa);
  const auto a = study::apply_estimator(fe, f), b = study::apply_estimator(back, f);
  for (std::size_t t = 0; t < 3; ++t) EXPECT_EQ(a[t].value, b[t].value);
  for (std::size_t t = 0; t < 3; ++t)
    EXPECT_EQ(a[t].value, study::find_score(c, "eq6_nnls", study::kTargets[t])->fitted[0]) << "the fit file predicts what the report fitted";

  // the older single-estimator block (what estimator_to_json wrote before per-target estimators: one "name",
  // "features" and ranges for every target) still loads, and predicts exactly the same numbers
  nlohmann::json old_targets = nlohmann::json::array();
  for (const auto& t : fe.targets)
    old_targets.push_back({{"target", study::to_string(t.target)}, {"mean", t.mean_value}, {"loo_rmse", t.loo_rmse},
                           {"held_out_nrmse", t.held_out_nrmse}, {"fit", acoustics::regression_to_json(*t.fit)}});
  const nlohmann::json old_block = {
      {"name", "eq6_nnls"},
      {"sensor", 0},
      {"sensor_name", "bottom"},
      {"peaks", fe.peaks},
      {"features", fe.targets[0].features},
      {"feature_min", fe.targets[0].feature_min},
      {"feature_max", fe.targets[0].feature_max},
      {"settings", {{"transient_cut_hz", 0.0}, {"transient_taper_hz", 0.0}, {"transient_pulse_s", 0.0}, {"burst_threshold_rms", 4.0},
                    {"burst_dead_time_s", 0.0}}},
      {"targets", old_targets}};
  const study::FittedEstimator old = study::estimator_from_json(nlohmann::json::parse(old_block.dump()));
  ASSERT_EQ(old.targets.size(), 3u);
  for (const auto& t : old.targets) {
    EXPECT_EQ(t.name, "eq6_nnls");
    EXPECT_EQ(t.features, fe.targets[0].features) << "each target gets the block's features";
    EXPECT_EQ(t.feature_min, fe.targets[0].feature_min);
  }
  const auto o = study::apply_estimator(old, f);
  ASSERT_EQ(o.size(), 3u);
  for (std::size_t t = 0; t < 3; ++t) {
    EXPECT_EQ(o[t].value, a[t].value) << "an old fit file predicts what it predicted before";
    EXPECT_EQ(o[t].estimator, "eq6_nnls");
  }
  // a fit file without an "estimator" block: the paper's Eq. 6 of the file, E80 only, as predict_e80
  const study::Eq6Fit eq6fit = study::fit_eq6(conds, 0, {1, 3}, {});
  const nlohmann::json no_block = study::eq6_to_json(eq6fit);
  ASSERT_FALSE(no_block.contains("estimator"));
  const study::FittedEstimator plain = study::estimator_of_fit_file(no_block, study::eq6_from_json(no_block));
  ASSERT_EQ(plain.targets.size(), 1u);
  EXPECT_EQ(plain.targets[0].name, "eq6");
  const auto p = study::apply_estimator(plain, f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].target, study::Target::e80);
  EXPECT_EQ(p[0].value, study::predict_e80(study::eq6_from_json(no_block), conds[0]));
}

namespace {

// A score of (estimator, target) with a given mean held-out nRMSE; `weights` make a fit (none: no regression).
study::EstimatorScore score(const char* name, study::Target t, double held_out, std::vector<std::string> features = {},
                            std::vector<double> weights = {}, double intercept = 0.0) {
  study::EstimatorScore s;
  s.spec = study::estimator_spec(name);
  s.target = t;
  s.features = std::move(features);
  s.held_out_nrmse = held_out;
  s.mean_value = 10.0 + static_cast<double>(static_cast<int>(t));
  s.loo_rmse = 0.5 + static_cast<double>(static_cast<int>(t));
  s.feature_min.assign(s.features.size(), 0.0);
  s.feature_max.assign(s.features.size(), 100.0);
  if (!weights.empty()) {
    acoustics::RegressionResult r;
    r.weights_j_per_pa = std::move(weights);
    r.intercept_j = intercept;
    r.intercept = intercept != 0.0;
    s.fit = r;
  }
  return s;
}

}  // namespace

// `--estimator auto` (the default): each target gets the estimator of least mean held-out nRMSE, here a different
// one per target (E80: eq6 0.5; impact rate: rate 0.3; power: a tie of mean and eq6 at 1.0 goes to the earlier,
// mean); an estimator that was not fitted never wins, however low its number. The fit file holds each target's own
// estimator (name, features, ranges) and why, and reads back the same; `predict` says of the `mean` target that the
// recording's features did not beat the training mean.
TEST(Estimators, AutoPicksEachTargetsWinnerAndTheFitFileKeepsThem) {
  using study::Target;
  study::EstimatorComparison c;
  c.peaks = {1};
  const std::vector<std::string> p1 = {"P1_pa"}, rates = {"shot_rate_per_s", "transient_ms_pa2"};
  const double nrmse[3][3] = {{1.0, 0.5, 0.8}, {1.0, 0.9, 0.3}, {1.0, 1.0, 1.5}};  // [target][mean, eq6, rate]
  for (std::size_t k = 0; k < 3; ++k) {
    const Target t = study::kTargets[k];
    c.scores.push_back(score("mean", t, nrmse[k][0]));
    c.scores.push_back(score("eq6", t, nrmse[k][1], p1, {2.0 + static_cast<double>(k)}));
    c.scores.push_back(score("rate", t, nrmse[k][2], rates, {0.5, 3.0}, 1.0));
    study::EstimatorScore bad = score("peaks", t, 0.01, p1, {1.0});
    bad.error = "not fitted";
    c.scores.push_back(bad);
  }
  c.winner = study::held_out_winners(c.scores);
  EXPECT_EQ(c.winner, (std::vector<std::string>{"eq6", "rate", "mean"}));

  const study::FittedEstimator e = study::fitted_estimator(c, "auto", 0, "bottom", {});
  EXPECT_EQ(e.choice, "auto");
  ASSERT_EQ(e.targets.size(), 3u);
  EXPECT_TRUE(e.unfitted.empty());
  EXPECT_EQ(e.targets[0].name, "eq6");
  EXPECT_EQ(e.targets[1].name, "rate");
  EXPECT_EQ(e.targets[2].name, "mean");
  EXPECT_EQ(e.targets[0].features, p1);
  EXPECT_EQ(e.targets[1].features, rates) << "each target its own features";
  EXPECT_TRUE(e.targets[2].features.empty());
  EXPECT_EQ(e.targets[1].held_out_nrmse, 0.3);
  EXPECT_EQ(e.targets[1].mean_held_out_nrmse, 1.0) << "why: against the training mean's";
  EXPECT_NE(e.targets[1].why.find("least mean held-out nRMSE"), std::string::npos) << e.targets[1].why;
  EXPECT_EQ(e.label(), "e80_J: eq6, impacts_per_s: rate, power_W: mean");

  // the per-target fit file round trip
  const nlohmann::json j = nlohmann::json::parse(study::estimator_to_json(e).dump());
  EXPECT_FALSE(j.contains("name")) << "no top-level estimator: each target holds its own";
  EXPECT_FALSE(j.contains("features"));
  ASSERT_EQ(j["targets"].size(), 3u);
  EXPECT_EQ(j["targets"][1]["estimator"], "rate");
  EXPECT_EQ(j["targets"][1]["held_out_nrmse"], 0.3);
  EXPECT_EQ(j["targets"][1]["mean_held_out_nrmse"], 1.0);
  const study::FittedEstimator back = study::estimator_from_json(j);
  EXPECT_EQ(back.choice, "auto");
  ASSERT_EQ(back.targets.size(), 3u);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(back.targets[k].target, e.targets[k].target);
    EXPECT_EQ(back.targets[k].name, e.targets[k].name);
    EXPECT_EQ(back.targets[k].kind, e.targets[k].kind);
    EXPECT_EQ(back.targets[k].features, e.targets[k].features);
    EXPECT_EQ(back.targets[k].feature_min, e.targets[k].feature_min);
    EXPECT_EQ(back.targets[k].feature_max, e.targets[k].feature_max);
    EXPECT_EQ(back.targets[k].mean_value, e.targets[k].mean_value);
    EXPECT_EQ(back.targets[k].loo_rmse, e.targets[k].loo_rmse);
    EXPECT_EQ(back.targets[k].why, e.targets[k].why);
    EXPECT_EQ(back.targets[k].fit.has_value(), e.targets[k].fit.has_value());
  }
  // applied to a window: each target by its own estimator
  study::SignalFeatures f;
  f.peaks_pa = {4.0};
  f.band_ms_pa2 = {1.0};  // features from a signal
  f.shot_rate_per_s = 20.0;
  f.transient_ms_pa2 = 2.0;
  for (const study::FittedEstimator& x : {e, back}) {
    bool in_range = false;
    const std::vector<study::Estimate> est = study::apply_estimator(x, f, &in_range);
    ASSERT_EQ(est.size(), 3u);
    EXPECT_TRUE(in_range);
    EXPECT_EQ(est[0].value, 2.0 * 4.0);
    EXPECT_EQ(est[0].estimator, "eq6");
    EXPECT_EQ(est[1].value, 1.0 + 0.5 * 20.0 + 3.0 * 2.0);
    EXPECT_EQ(est[1].estimator, "rate");
    EXPECT_EQ(est[2].value, 12.0) << "the training mean";
    EXPECT_EQ(est[2].estimator, "mean");
  }
  f.shot_rate_per_s = 200.0;  // outside the rate estimator's training range only
  bool in_range = true;
  study::apply_estimator(e, f, &in_range);
  EXPECT_FALSE(in_range);

  // the mean-wins message predict prints
  const std::string note = study::mean_estimator_note(e, e.targets[2]);
  EXPECT_NE(note.find("power draw: the recording's features did not beat the training mean on held-out data"), std::string::npos) << note;
  EXPECT_NE(note.find("12 W is the training conditions' mean, not a measurement of the recording"), std::string::npos) << note;
  EXPECT_EQ(study::mean_estimator_note(e, e.targets[0]), "") << "no note for an estimator that reads the recording";

  // --estimator NAME: that one on every target, whatever wins
  const study::FittedEstimator all_eq6 = study::fitted_estimator(c, "eq6", 0, "bottom", {});
  for (const auto& t : all_eq6.targets) EXPECT_EQ(t.name, "eq6");
  EXPECT_EQ(all_eq6.label(), "eq6");
  EXPECT_NE(error_of([&] { study::fitted_estimator(c, "peaks", 0, "bottom", {}); }).find("was not fitted for e80_J: not fitted"), std::string::npos);

  // a target no estimator was scored for: auto leaves it out and says why
  for (auto& s : c.scores)
    if (s.target == Target::power) s.held_out_nrmse = std::nan("");
  c.winner = study::held_out_winners(c.scores);
  EXPECT_EQ(c.winner[2], "");
  const study::FittedEstimator partial = study::fitted_estimator(c, "auto", 0, "bottom", {});
  ASSERT_EQ(partial.targets.size(), 2u);
  ASSERT_EQ(partial.unfitted.size(), 1u);
  EXPECT_EQ(partial.unfitted[0].target, Target::power);
  EXPECT_NE(partial.unfitted[0].why.find("no estimator of power draw was scored on held-out data"), std::string::npos) << partial.unfitted[0].why;
  EXPECT_EQ(partial.label(), "e80_J: eq6, impacts_per_s: rate, power_W: none fitted");
  const study::FittedEstimator partial_back = study::estimator_from_json(nlohmann::json::parse(study::estimator_to_json(partial).dump()));
  ASSERT_EQ(partial_back.unfitted.size(), 1u);
  EXPECT_EQ(partial_back.unfitted[0].why, partial.unfitted[0].why);
}

// Fit files from before per-target estimators still load and predict as before: the single-estimator block (one
// "name", "features" and ranges for every target, as estimator_to_json wrote it) applies that estimator to every
// target, and a file without "estimator" is the paper's Eq. 6 on E80 alone.
TEST(Estimators, OldFitFilesPredictAsBefore) {
  const auto fit_of = [](std::vector<double> w, double c) {
    acoustics::RegressionResult r;
    r.weights_j_per_pa = std::move(w);
    r.intercept_j = c;
    r.intercept = c != 0.0;
    r.conditions = 8;
    return acoustics::regression_to_json(r);
  };
  const nlohmann::json old_block = nlohmann::json::parse(R"({"name": "peaks", "sensor": 0, "sensor_name": "bottom", "peaks": [1, 3],
      "features": ["P1_pa", "P3_pa"], "feature_min": [1.0, 1.0], "feature_max": [5.0, 7.0],
      "settings": {"transient_cut_hz": 22300.0, "transient_taper_hz": 500.0, "transient_pulse_s": 5e-5, "burst_threshold_rms": 4.0,
                   "burst_dead_time_s": 0.002}})");
  nlohmann::json j = old_block;
  j["targets"] = {{{"target", "e80_J"}, {"mean", 3.0}, {"loo_rmse", 0.25}, {"held_out_nrmse", 1.5}, {"fit", fit_of({2.0, 0.5}, 1.0)}},
                  {{"target", "impacts_per_s"}, {"mean", 9.0}, {"loo_rmse", 2.0}, {"held_out_nrmse", nullptr}, {"fit", fit_of({1.0, 1.0}, 0.5)}},
                  {{"target", "power_W"}, {"mean", 1.0}, {"loo_rmse", nullptr}, {"fit", fit_of({0.25, 0.0}, 0.125)}}};
  const study::FittedEstimator e = study::estimator_from_json(j);
  EXPECT_EQ(e.choice, "");
  EXPECT_EQ(e.label(), "peaks");
  ASSERT_EQ(e.targets.size(), 3u);
  for (const auto& t : e.targets) {
    EXPECT_EQ(t.name, "peaks");
    EXPECT_EQ(t.kind, study::EstimatorKind::peaks);
    EXPECT_EQ(t.features, (std::vector<std::string>{"P1_pa", "P3_pa"}));
    EXPECT_EQ(t.feature_max, (std::vector<double>{5.0, 7.0}));
  }
  EXPECT_EQ(e.settings.transient_cut_hz, 22300.0);
  study::SignalFeatures f;
  f.peaks_pa = {4.0, 9.0, 6.0};
  bool in_range = false;
  const std::vector<study::Estimate> est = study::apply_estimator(e, f, &in_range);
  ASSERT_EQ(est.size(), 3u);
  EXPECT_TRUE(in_range);
  EXPECT_EQ(est[0].value, 1.0 + 2.0 * 4.0 + 0.5 * 6.0);  // what the single-estimator code computed: c + w . (P1, P3)
  EXPECT_EQ(est[0].loo_rmse, 0.25);
  EXPECT_EQ(est[1].value, 0.5 + 4.0 + 6.0);
  EXPECT_EQ(est[2].value, 0.125 + 1.0);
  EXPECT_TRUE(std::isnan(est[2].loo_rmse));
  for (const auto& x : est) EXPECT_EQ(x.estimator, "peaks");
  f.peaks_pa[2] = 8.0;  // P3 above its training range
  study::apply_estimator(e, f, &in_range);
  EXPECT_FALSE(in_range);
  // a bad old block names what is wrong
  nlohmann::json bad = j;
  bad["features"] = {"P1_pa"};
  EXPECT_NE(error_of([&] { study::estimator_from_json(bad); }).find("2 weights for 1 features"), std::string::npos);

  // no "estimator" at all: Eq. 6 of the file's own fit, E80 only
  study::Eq6Fit eq6;
  eq6.sensor = 0;
  eq6.sensor_name = "bottom";
  eq6.peaks = {1, 3};
  eq6.result.weights_j_per_pa = {2e-4, 5e-4};
  eq6.result.loo_rmse_j = 1e-5;
  eq6.peak_min_pa = {1.0, 1.0};
  eq6.peak_max_pa = {5.0, 7.0};
  const study::FittedEstimator plain = study::estimator_of_fit_file(nlohmann::json::object(), eq6);
  ASSERT_EQ(plain.targets.size(), 1u);
  EXPECT_EQ(plain.targets[0].name, "eq6");
  EXPECT_EQ(plain.label(), "eq6");
  f.peaks_pa = {4.0, 9.0, 6.0};
  const std::vector<study::Estimate> p = study::apply_estimator(plain, f);
  ASSERT_EQ(p.size(), 1u);
  EXPECT_EQ(p[0].target, study::Target::e80);
  EXPECT_EQ(p[0].value, 2e-4 * 4.0 + 5e-4 * 6.0);
  EXPECT_EQ(p[0].loo_rmse, 1e-5);
  EXPECT_EQ(p[0].estimator, "eq6");
}

TEST(Estimators, UnknownNameListsTheEstimators) {
  const std::string e = error_of([] { study::estimator_spec("eq7"); });
  EXPECT_NE(e.find("unknown estimator 'eq7'"), std::string::npos) << e;
  EXPECT_NE(e.find("mean, eq6, eq6_nnls, peaks, bands, rate, per_impact, combined"), std::string::npos) << e;
  EXPECT_EQ(std::string(study::kDefaultEstimator), "auto") << "Eq. 6 does not win on the replicated paper sweep";
  EXPECT_NO_THROW(study::check_estimator_choice("auto"));
  EXPECT_NO_THROW(study::check_estimator_choice("eq6"));
  const std::string c = error_of([] { study::check_estimator_choice("eq7"); });
  EXPECT_NE(c.find("unknown estimator 'eq7'; the estimators are mean, eq6, eq6_nnls, peaks, bands, rate, per_impact, combined (or auto"),
            std::string::npos) << c;
}
