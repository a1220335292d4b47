// The report (figures, tables, fit files) from synthetic and from real tiny sweeps; shards merged equal the
// unsharded sweep; the sweep/report/predict commands end to end.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "millsound/acoustics/signal_io.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/predict.hpp"
#include "millsound/study/report.hpp"
#include "millsound/study/sweep.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;
using millsound::testutil::error_of;

namespace {

study::Sweep tiny() { return study::load_sweep(sweeps_dir() / "tiny.toml"); }

/// Synthetic runner: peaks grow with rpm and fill, E80 = 2e-4 P1 + 5e-4 P3 (J/Pa) exactly.
study::Runner synthetic_runner() {
  return [](const study::RunRequest& r) {
    const double fl = r.scene->drum.fill_level, rpm = r.scene->drum.rpm;
    const std::vector<double> p = {rpm / 10.0, 1.0 + fl, 0.02 * rpm * rpm * fl, 4.0, 5.0, 6.0};
    write_synthetic_condition(r.out_dir, fl, rpm, 2e-4 * p[0] + 5e-4 * p[2], p, drum::scene_to_json(*r.scene));
    return read_json(r.out_dir / "summary.json");
  };
}

void expect_report(const fs::path& dir, std::size_t conditions, const std::vector<std::string>& figures) {
  ASSERT_TRUE(fs::exists(dir / "report.md"));
  ASSERT_TRUE(fs::exists(dir / "report.json"));
  const auto rep = read_json(dir / "report.json");
  EXPECT_EQ(rep["conditions"].size(), conditions);
  for (const auto& f : figures) {
    const fs::path png = dir / "report" / (f + ".png");
    ASSERT_TRUE(fs::exists(png)) << png;
    EXPECT_GT(fs::file_size(png), 5000u) << png << ": a real plot, not an empty canvas";
    const auto size = study::png_size(png);
    ASSERT_TRUE(size.has_value()) << png;
    EXPECT_EQ(size->width, study::kFigureWidthPx);
    EXPECT_EQ(size->height, study::kFigureHeightPx);
  }
  std::ifstream md(dir / "report.md");
  std::stringstream ss;
  ss << md.rdbuf();
  for (const auto& f : figures) EXPECT_NE(ss.str().find("report/" + f + ".png"), std::string::npos) << f;
}

const std::vector<std::string> kAllFigures = {"fig2", "fig3a", "fig3b", "power", "fig4a", "fig4b", "fig5", "estimators"};

}  // namespace

TEST(Report, SyntheticSweepGivesEveryFigureTableAndFit) {
  ScratchDir d("synrep");
  study::run_sweep(tiny(), sweep_opts(d.path(), synthetic_runner()));
  const auto r = study::write_report(d.path(), report_opts(plot_script()));
  EXPECT_EQ(r.conditions, 4u);
  EXPECT_TRUE(r.missing.empty());
  EXPECT_EQ(r.figures.size(), kAllFigures.size());
  expect_report(d.path(), 4, kAllFigures);
  // the fit the report saved recovers the synthetic weights (P1, P3 as the tiny sweep file asks)
  const auto fit = study::eq6_from_json(read_json(d.path() / "eq6_fit.json"));
  ASSERT_EQ(fit.peaks, (std::vector<std::size_t>{1, 3}));
  EXPECT_NEAR(fit.result.weights_j_per_pa[0], 2e-4, 1e-12);
  EXPECT_NEAR(fit.result.weights_j_per_pa[1], 5e-4, 1e-12);
  const auto rep = read_json(d.path() / "report.json");
  EXPECT_EQ(rep["featured"], "FL0.5_N45rpm");
  EXPECT_EQ(rep["conditions"][0]["regime"], "cataracting");  // Fr = 0.17 at 45 rpm in D = 0.15 m, r = 0.8
}

TEST(Report, PartialSweepListsMissingAndFailedConditions) {
  ScratchDir d("partial");
  auto runner = synthetic_runner();
  study::Runner failing = [runner](const study::RunRequest& r) -> nlohmann::json {
    if (r.out_dir.filename() == "FL0.5_N60rpm") throw std::runtime_error("no steady state within time.max_s = 3 s");
    return runner(r);
  };
  study::run_sweep(tiny(), sweep_opts(d.path(), failing, 1, 2));  // conditions 0 and 2
  study::run_sweep(tiny(), sweep_opts(d.path(), failing, 2, 2));  // 1 and 3 (3 fails)
  fs::remove_all(d.path() / "FL0.35_N60rpm");                                              // a shard that never ran
  const auto r = study::write_report(d.path(), report_opts());                                        // no script: data only
  EXPECT_EQ(r.conditions, 2u);
  EXPECT_EQ(r.missing, (std::vector<std::string>{"FL0.35_N60rpm", "FL0.5_N60rpm"}));
  EXPECT_EQ(r.failed, std::vector<std::string>{"FL0.5_N60rpm"});
  std::ifstream md(d.path() / "report.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("no steady state within time.max_s"), std::string::npos);
  EXPECT_TRUE(fs::exists(d.path() / "report" / "data" / "conditions.csv"));
}

TEST(Report, MissingMatplotlibOrScriptFailsClearly) {
  ScratchDir d("noplot");
  study::run_sweep(tiny(), sweep_opts(d.path(), synthetic_runner()));
  try {
    study::write_report(d.path(), report_opts(plot_script(), "/bin/false"));
    FAIL() << "expected the plotting failure to be reported";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("plotting failed"), std::string::npos);
  }
  EXPECT_TRUE(fs::exists(d.path() / "report.md"));  // the tables and fit are still written
  EXPECT_THROW(study::write_report(d.path(), report_opts(d.path() / "nope.py")), std::runtime_error);
  // no interpreter at all: refused before anything is written, naming the interpreter and packages it needs
  ScratchDir np("nopython");
  study::run_sweep(tiny(), sweep_opts(np.path(), synthetic_runner()));
  for (const fs::path& python : {np.path() / "no" / "python3", fs::path("millsound-no-such-python3"), np.path()}) {
    try {
      study::write_report(np.path(), report_opts(plot_script(), python));
      FAIL() << python << ": expected the missing interpreter to be reported";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(python.string() + ": Python interpreter not found"), std::string::npos) << what;
      EXPECT_NE(what.find("/usr/bin/python3 with python3-numpy and python3-matplotlib"), std::string::npos) << what;
      EXPECT_NE(what.find("--no-plots"), std::string::npos) << what;
    }
    EXPECT_FALSE(fs::exists(np.path() / "report.md")) << python;
    EXPECT_FALSE(fs::exists(np.path() / "report")) << python;
  }
  ScratchDir empty("empty");
  EXPECT_THROW(study::write_report(empty.path(), report_opts()), std::runtime_error);
}

// Real runs of the tiny sweep (2 x 2 conditions, 150 mm drum, ~200 balls, 0.35 s simulated each).
class TinyRuns : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    whole_ = new ScratchDir("whole");
    sharded_ = new ScratchDir("sharded");
    whole_result_ = study::run_sweep(tiny(), sweep_opts(whole_->path(), {}, 1, 1, 1, 1));
    for (std::size_t i = 1; i <= 2; ++i)
      study::run_sweep(tiny(), sweep_opts(sharded_->path(), {}, i, 2, 2, 2));
  }
  static void TearDownTestSuite() {
    delete whole_;
    delete sharded_;
  }
  static ScratchDir* whole_;
  static ScratchDir* sharded_;
  static study::SweepResult whole_result_;
};
ScratchDir* TinyRuns::whole_ = nullptr;
ScratchDir* TinyRuns::sharded_ = nullptr;
study::SweepResult TinyRuns::whole_result_;

TEST_F(TinyRuns, EveryConditionFinishesWithImpactsAndPeaks) {
  ASSERT_TRUE(whole_result_.failed.empty()) << whole_result_.failed[0].name << ": " << whole_result_.failed[0].message;
  EXPECT_EQ(whole_result_.ran, 4u);
  for (const auto& c : study::load_conditions(whole_->path())) {
    EXPECT_GT(c.impacts, 0) << c.name;
    EXPECT_GT(c.e80_J, 0.0) << c.name;
    EXPECT_GT(c.power_W, 0.0) << c.name;
    ASSERT_EQ(c.peaks.size(), 1u) << c.name;
    EXPECT_EQ(c.peaks[0].size(), 6u) << c.name;  // Table 1: six modes
  }
}

TEST_F(TinyRuns, ShardedRunsMergedEqualTheUnshardedRun) {
  for (const auto& c : study::expand(tiny())) {
    const auto a = read_json(whole_->path() / c.name / "summary.json");
    const auto b = read_json(sharded_->path() / c.name / "summary.json");
    EXPECT_EQ(study::strip_timing(a), study::strip_timing(b)) << c.name;
    EXPECT_EQ(a["e80_J"].get<double>(), b["e80_J"].get<double>()) << c.name;  // bitwise
  }
}

TEST_F(TinyRuns, ReportOfTheMergedShards) {
  const auto r = study::write_report(sharded_->path(), report_opts(plot_script()));
  EXPECT_EQ(r.conditions, 4u);
  expect_report(sharded_->path(), 4, kAllFigures);
}

TEST_F(TinyRuns, Eq6SensitivityScriptReproducesTheReportsFit) {
  // drum/study/report/eq6_sensitivity.py re-synthesises each condition's impacts.csv over its recording window; its
  // `paper` variant must give back the run's own peaks (the script checks them to 1e-6 and exits 1 if not)
  // and so the report's ordinary least-squares fit; another variant runs through the same path
  study::write_report(whole_->path(), report_opts());
  const fs::path json = whole_->path() / "sensitivity.json";
  const auto [rc, text] = shell("/usr/bin/python3 " + (source_dir() / "drum" / "study" / "report" / "eq6_sensitivity.py").string() + " " +
                                whole_->path().string() + " --millsound " + MILLSOUND_CLI + " --variants paper,energy --json " +
                                json.string());
  ASSERT_EQ(rc, 0) << text;
  const auto sens = read_json(json);
  const auto rep = read_json(whole_->path() / "report.json");
  EXPECT_NEAR(sens["variants"]["paper"]["r2"].get<double>(), rep["fits"]["ols"]["fit"]["r2"].get<double>(), 1e-6);
  EXPECT_EQ(sens["variants"]["energy"]["r_peaks_e80"].size(), rep["fits"]["ols"]["peaks"].size());
  // bad input: a directory that is not a sweep
  const auto [rc2, text2] = shell("/usr/bin/python3 " + (source_dir() / "drum" / "study" / "report" / "eq6_sensitivity.py").string() + " " +
                                  (whole_->path() / "FL0.5_N45rpm").string());
  EXPECT_EQ(rc2, 2) << text2;
  EXPECT_NE(text2.find("sweep.json"), std::string::npos) << text2;
}

TEST_F(TinyRuns, CommandLineSweepResumeFailureReportPredict) {
  const std::string cli = MILLSOUND_CLI;
  ScratchDir d("cli");
  // an impossible condition (FL 0.95 is outside the scene's (0, 0.9) range) is refused before any runs (issue 15)
  write(d.path() / "bad.toml", "scene = \"" + (sweeps_dir() / "tiny_drum.toml").string() +
                                 "\"\n[grid]\n\"drum.fill_level\" = [0.35, 0.95]\n\"drum.rpm\" = [45.0]\n");
  const auto [rc0, text0] = shell(cli + " sweep " + (d.path() / "bad.toml").string() + " --out " + (d.path() / "bad").string());
  EXPECT_EQ(rc0, 2) << text0;
  EXPECT_NE(text0.find("refused before any runs"), std::string::npos) << text0;
  EXPECT_NE(text0.find("FL0.95_N45rpm"), std::string::npos) << text0;
  EXPECT_FALSE(fs::exists(d.path() / "bad")) << "nothing run, nothing written";
  // two good conditions run; a rerun skips them (a condition failing while it runs is BadInputCli's sweep test)
  write(d.path() / "s.toml", "scene = \"" + (sweeps_dir() / "tiny_drum.toml").string() +
                               "\"\n[grid]\n\"drum.fill_level\" = [0.35]\n\"drum.rpm\" = [45.0, 50.0]\n"
                               "[set]\n\"time.dt_rayleigh_fraction\" = 0.2\n");
  const std::string out = (d.path() / "out").string();
  const auto [rc, text] = shell(cli + " sweep " + (d.path() / "s.toml").string() + " --out " + out + " --threads 2");
  EXPECT_EQ(rc, 0) << text;
  EXPECT_TRUE(fs::exists(d.path() / "out" / "FL0.35_N45rpm" / "summary.json"));
  const auto mtime = fs::last_write_time(d.path() / "out" / "FL0.35_N45rpm" / "summary.json");
  const auto [rc2, text2] = shell(cli + " sweep " + (d.path() / "s.toml").string() + " --out " + out);
  EXPECT_EQ(rc2, 0);
  EXPECT_NE(text2.find("FL0.35_N45rpm: already finished, skipped"), std::string::npos) << text2;
  EXPECT_EQ(fs::last_write_time(d.path() / "out" / "FL0.35_N45rpm" / "summary.json"), mtime);

  const auto [rc3, text3] = shell(cli + " report " + out + " --no-plots");
  EXPECT_EQ(rc3, 0) << text3;
  EXPECT_NE(text3.find("2 conditions merged"), std::string::npos) << text3;

  // predict with the Eq. 6 fit of the real tiny sweep, on its own conditions: equals the report's fitted values
  study::ReportOptions eq6_opts = report_opts();
  eq6_opts.estimator = "eq6";
  study::write_report(whole_->path(), eq6_opts);
  const auto [rc4, text4] = shell(cli + " predict " + (whole_->path() / "eq6_fit.json").string() + " " + whole_->path().string() + " --json");
  ASSERT_EQ(rc4, 0) << text4;
  const auto pred = nlohmann::json::parse(text4);
  const auto rep = read_json(whole_->path() / "report.json");
  ASSERT_EQ(pred.size(), 4u);
  for (std::size_t i = 0; i < 4; ++i)
    EXPECT_NEAR(pred[i]["e80_predicted_J"].get<double>(), rep["conditions"][i]["e80_fitted_J"].get<double>(),
                1e-12 * std::abs(rep["conditions"][i]["e80_J"].get<double>()))
        << "in-sample prediction = fitted value, up to rounding";
  const auto [rc5, text5] = shell(cli + " predict " + (whole_->path() / "eq6_fit.json").string() + " " +
                                  (whole_->path() / "FL0.5_N45rpm" / "summary.json").string());
  EXPECT_EQ(rc5, 0) << text5;
  EXPECT_NE(text5.find("FL0.5_N45rpm"), std::string::npos) << text5;
}

// `predict FIT RECORDING` (issue 17 pt 1): a condition's own recorded signal, read back with the settings its
// fit recorded, gives the E80 its summary gives: exactly from signal.csv (%.17g doubles, the same spectrum and
// peak code), to float precision from signal.wav (32-bit float samples: relative error ~6e-8 per peak, times the
// fit's condition number ~1e2, bound 1e-5). A recording three times as long is three windows of the same estimate;
// a shorter one, another sample rate and a fit without signal settings are refused with the reason (exit 2).
TEST_F(TinyRuns, RecordingThroughPredictGivesItsSummarysE80) {
  study::write_report(whole_->path(), report_opts());
  const nlohmann::json fit_json = read_json(whole_->path() / "eq6_fit.json");
  const study::Eq6Fit fit = study::eq6_from_json(fit_json);
  ASSERT_TRUE(fit.signal.has_value()) << fit.signal_note;
  EXPECT_EQ(fit.signal->sample_rate_hz, 1e5);
  EXPECT_EQ(fit.signal->mode_frequencies_hz.size(), 6u);
  const auto conds = study::load_conditions(whole_->path());
  ASSERT_FALSE(conds.empty());
  for (const auto& c : conds) {
    const double from_summary = study::predict_e80(fit, c);
    const acoustics::Signal csv = acoustics::read_signal(c.dir / "signal.csv");
    const study::RecordingEstimate e = study::predict_recording(fit, csv);
    ASSERT_EQ(e.windows.size(), 1u) << c.name;
    EXPECT_EQ(e.unused_samples, 0u);
    for (std::size_t i = 0; i < fit.peaks.size(); ++i) EXPECT_EQ(e.windows[0].peaks_pa[i], c.peaks[fit.sensor][fit.peaks[i] - 1].amplitude_pa) << c.name;
    EXPECT_EQ(e.e80_mean_J, from_summary) << c.name;
    EXPECT_TRUE(e.windows[0].in_range) << c.name << ": a fitted condition lies in its own training range";
    const study::RecordingEstimate w = study::predict_recording(fit, acoustics::read_signal(c.dir / "signal.wav"));
    EXPECT_NEAR(w.e80_mean_J, from_summary, 1e-5 * std::abs(from_summary)) << c.name;
  }
  // three copies end to end: three windows of the fit's length, the same estimate each
  const auto& c0 = conds.front();
  acoustics::Signal one = acoustics::read_signal(c0.dir / "signal.csv");
  ASSERT_EQ(one.samples, fit.signal->samples_min == fit.signal->samples_max ? fit.signal->samples : one.samples);
  acoustics::Signal three = one;
  three.samples = 3 * fit.signal->samples + 7;
  three.data.assign(three.samples * one.channels.size(), 0.0);
  for (std::size_t ch = 0; ch < one.channels.size(); ++ch)
    for (std::size_t k = 0; k < three.samples; ++k) three.data[ch * three.samples + k] = one.data[ch * one.samples + (k % one.samples)];
  if (one.samples == fit.signal->samples) {
    const study::RecordingEstimate e3 = study::predict_recording(fit, three);
    ASSERT_EQ(e3.windows.size(), 3u);
    EXPECT_EQ(e3.unused_samples, 7u);
    for (const auto& w : e3.windows) EXPECT_EQ(w.e80_J, study::predict_e80(fit, c0));
    EXPECT_EQ(e3.e80_window_sd_J, 0.0);
    EXPECT_NEAR(e3.windows[1].start_s - e3.windows[0].start_s, static_cast<double>(fit.signal->samples) / 1e5, 1e-12);
  }
  // refusals, each naming the reason
  acoustics::Signal short_rec = one;
  short_rec.samples = fit.signal->samples_min - 1;
  short_rec.data.resize(short_rec.samples * short_rec.channels.size());
  EXPECT_THROW(study::predict_recording(fit, short_rec), std::invalid_argument);  // bad input: exit 2 in the CLI
  EXPECT_NE(error_of([&] { study::predict_recording(fit, short_rec); }).find("depends on the record length"), std::string::npos);
  acoustics::Signal other_rate = one;
  other_rate.sample_rate_hz = 48000.0;
  EXPECT_NE(error_of([&] { study::predict_recording(fit, other_rate); }).find("resample it to 100000 Hz"), std::string::npos);
  study::RecordingOptions bad_channel;
  bad_channel.channel = "nowhere";
  EXPECT_NE(error_of([&] { study::predict_recording(fit, one, bad_channel); }).find("no such channel"), std::string::npos);
  acoustics::Signal with_nan = one;
  with_nan.data[5] = std::nan("");
  EXPECT_NE(error_of([&] { study::predict_recording(fit, with_nan); }).find("non-finite value at sample 5"), std::string::npos);

  // the command line: the WAV read, estimates.csv written; an old fit file (no signal settings) refused, exit 2
  const std::string cli = MILLSOUND_CLI;
  ScratchDir d("predict_rec");
  const auto [rc, text] = shell(cli + " predict " + (whole_->path() / "eq6_fit.json").string() + " " + (c0.dir / "signal.wav").string() +
                                " --out " + (d.path() / "est").string() + " --no-plots");
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("E80 predicted"), std::string::npos) << text;
  EXPECT_NE(text.find("leave-one-out RMSE"), std::string::npos) << text;
  std::ifstream est(d.path() / "est" / "estimates.csv");
  std::string header, row, extra;
  std::getline(est, header);
  std::getline(est, row);
  EXPECT_EQ(header.rfind("start_s,end_s,e80_J,P1_pa", 0), 0u) << header;
  EXPECT_FALSE(row.empty());
  EXPECT_FALSE(std::getline(est, extra)) << "one window";
  // the figure, where Debian's python3 has matplotlib (CI installs it)
  if (shell("/usr/bin/python3 -c 'import matplotlib, numpy' 2>/dev/null").first == 0) {
    const auto [rcp, textp] = shell(cli + " predict " + (whole_->path() / "eq6_fit.json").string() + " " + (c0.dir / "signal.csv").string() +
                                    " --out " + (d.path() / "fig").string());
    ASSERT_EQ(rcp, 0) << textp;
    EXPECT_GT(fs::file_size(d.path() / "fig" / "estimates.png"), 10000u) << textp;
    EXPECT_FALSE(fs::exists(d.path() / "fig" / "estimates.plot.log")) << "the log of a good plot is removed";
  }
  nlohmann::json old = fit_json;
  old.erase("signal");
  old.erase("signal_note");
  write(d.path() / "old_fit.json", old.dump());
  const auto [rc2, text2] = shell(cli + " predict " + (d.path() / "old_fit.json").string() + " " + (c0.dir / "signal.wav").string());
  EXPECT_EQ(rc2, 2) << text2;
  EXPECT_NE(text2.find("rerun `millsound report`"), std::string::npos) << text2;
  const auto [rc3, text3] = shell(cli + " predict " + (d.path() / "old_fit.json").string() + " " + c0.dir.string() + " --channel x");
  EXPECT_EQ(rc3, 2) << text3;
}

// `report --estimator NAME` writes that estimator into the fit file and `predict` applies it (issue 17 pt 2): a
// condition's own signal.csv through predict gives the report's in-sample prediction for it, for every target
// (features from the same %.17g samples by the same code: equal to rounding, 1e-9 relative). An unknown name is
// refused with the list (exit 2), an old fit file without an estimator still predicts with Eq. 6, and the report
// states the winner of each target and draws the held-out errors.
TEST_F(TinyRuns, ReportEstimatorRoundTripThroughPredict) {
  const std::string cli = MILLSOUND_CLI;
  ScratchDir d("estimator");
  fs::copy(whole_->path(), d.path() / "sweep", fs::copy_options::recursive);
  const fs::path sweep = d.path() / "sweep";
  for (const char* old_output : {"report.md", "report.json", "eq6_fit.json", "report"}) fs::remove_all(sweep / old_output);
  const auto [rc0, text0] = shell(cli + " report " + sweep.string() + " --no-plots --estimator eq7");
  EXPECT_EQ(rc0, 2) << text0;
  EXPECT_NE(text0.find("unknown estimator 'eq7'; the estimators are mean, eq6, eq6_nnls, peaks, bands, rate, per_impact, combined"), std::string::npos)
      << text0;
  EXPECT_FALSE(fs::exists(sweep / "report.md")) << "refused before anything is written";
  for (const char* name : {"bands", "rate", "auto"}) {
    const auto [rc, text] = shell(cli + " report " + sweep.string() + " --no-plots" + (std::string(name) == "auto" ? "" : std::string(" --estimator ") + name));
    ASSERT_EQ(rc, 0) << text;
    const auto fit = read_json(sweep / "eq6_fit.json");
    const auto rep = read_json(sweep / "report.json");
    ASSERT_EQ(fit["estimator"]["choice"], std::string(name)) << "auto is the default";
    EXPECT_FALSE(fit["estimator"].contains("name")) << "no top-level estimator: each target holds its own";
    EXPECT_EQ(rep["estimator_choice"], std::string(name));
    // each target's estimator: the one named, or (auto) the target's winner on held-out error
    std::map<std::string, std::string> of_target;
    for (const auto& t : fit["estimator"]["targets"]) {
      const std::string target = t["target"], chosen = t["estimator"];
      of_target[target] = chosen;
      EXPECT_EQ(chosen, std::string(name) == "auto" ? rep["estimators"]["winner_on_held_out"][target].get<std::string>() : std::string(name)) << target;
      if (std::string(name) == "auto") {
        EXPECT_TRUE(t["held_out_nrmse"].is_number()) << "auto claims no estimator without its held-out error: " << t.dump();
      }
      EXPECT_TRUE(t["mean_held_out_nrmse"].is_number()) << t.dump();
      EXPECT_FALSE(t["why"].get<std::string>().empty());
    }
    ASSERT_EQ(of_target.size(), 3u);
    if (std::string(name) != "auto") {
      EXPECT_EQ(rep["estimator"], std::string(name));
    }
    const auto& rows = rep["estimators"]["rows"];
    for (const auto& s : rep["estimators"]["scores"]) {
      if (of_target[s["target"].get<std::string>()] != s["estimator"].get<std::string>()) continue;
      ASSERT_FALSE(s.contains("error")) << s.dump();
      for (std::size_t r = 0; r < rows.size(); ++r) {
        const fs::path signal = sweep / rows[r].get<std::string>() / "signal.csv";
        const auto [rcp, textp] = shell(cli + " predict " + (sweep / "eq6_fit.json").string() + " " + signal.string() + " --json");
        ASSERT_EQ(rcp, 0) << textp;
        const auto pred = nlohmann::json::parse(textp);
        const auto& got = pred["estimates"][s["target"].get<std::string>()];
        if (std::string(name) != "auto") {
          EXPECT_EQ(pred["estimator"], std::string(name));
        }
        EXPECT_EQ(got["estimator"], s["estimator"]);
        const double want = s["fitted"][r].get<double>();
        EXPECT_NEAR(got["predicted"].get<double>(), want, 1e-9 * std::abs(want)) << name << " " << s["target"] << " " << rows[r];
        EXPECT_NEAR(got["loo_rmse"].get<double>(), s["loo_rmse"].get<double>(), 1e-12 * s["loo_rmse"].get<double>());
      }
    }
    // report.md names the estimator the fit file holds for each target
    std::ifstream md_file(sweep / "report.md");
    std::stringstream md_text;
    md_text << md_file.rdbuf();
    const std::string md = md_text.str();
    for (const auto& [target, chosen] : of_target)
      EXPECT_NE(md.find("**`" + chosen + "`**"), std::string::npos) << target << ": " << chosen;
    if (std::string(name) == "auto") {
      EXPECT_NE(md.find("holds, for each target, the estimator of least mean held-out nRMSE (`--estimator auto`"), std::string::npos);
      const auto [rct, textt] = shell(cli + " predict " + (sweep / "eq6_fit.json").string() + " " + (sweep / rows[0].get<std::string>() / "signal.csv").string());
      ASSERT_EQ(rct, 0) << textt;
      for (const auto& [target, chosen] : of_target) EXPECT_NE(textt.find("(estimator " + chosen + ";"), std::string::npos) << textt;
    }
  }
  // the per-target block with `mean` on one target: predict gives the training mean and says what it is
  {
    nlohmann::json with_mean = read_json(sweep / "eq6_fit.json");
    auto& power = with_mean["estimator"]["targets"][2];
    ASSERT_EQ(power["target"], "power_W");
    power["estimator"] = "mean";
    power["features"] = power["feature_min"] = power["feature_max"] = nlohmann::json::array();
    power.erase("fit");
    power["mean"] = 123.0;
    write(d.path() / "mean_fit.json", with_mean.dump());
    const fs::path signal = sweep / read_json(sweep / "report.json")["estimators"]["rows"][0].get<std::string>() / "signal.csv";
    const auto [rcm, textm] = shell(cli + " predict " + (d.path() / "mean_fit.json").string() + " " + signal.string());
    ASSERT_EQ(rcm, 0) << textm;
    EXPECT_NE(textm.find("power draw predicted 123 W"), std::string::npos) << textm;
    EXPECT_NE(textm.find("(estimator mean;"), std::string::npos) << textm;
    EXPECT_NE(textm.find("note: power draw: the recording's features did not beat the training mean on held-out data"), std::string::npos) << textm;
    EXPECT_NE(textm.find("123 W is the training conditions' mean, not a measurement of the recording"), std::string::npos) << textm;
    const auto [rcj, textj] = shell(cli + " predict " + (d.path() / "mean_fit.json").string() + " " + signal.string() + " --json --out " +
                                    (d.path() / "mean_est").string() + " --no-plots");
    ASSERT_EQ(rcj, 0) << textj;
    const auto pj = nlohmann::json::parse(textj.substr(0, textj.rfind('}') + 1));
    EXPECT_EQ(pj["estimates"]["power_W"]["predicted"], 123.0);
    EXPECT_NE(pj["estimates"]["power_W"]["note"].get<std::string>().find("not a measurement"), std::string::npos);
    std::ifstream est(d.path() / "mean_est" / "estimates.csv");
    std::string header, row;
    std::getline(est, header);
    std::getline(est, row);
    EXPECT_NE(header.find(",in_range,e80_J_estimator,impacts_per_s_estimator,power_W_estimator"), std::string::npos) << header;
    EXPECT_NE(row.find(",mean"), std::string::npos) << row;
  }
  // the older single-estimator block (one name, features and ranges for every target): the same numbers
  {
    const auto [rcr, textr] = shell(cli + " report " + sweep.string() + " --no-plots --estimator rate");
    ASSERT_EQ(rcr, 0) << textr;
    const nlohmann::json now = read_json(sweep / "eq6_fit.json");
    nlohmann::json legacy = now;
    nlohmann::json& b = legacy["estimator"];
    b.erase("choice");
    b["name"] = "rate";
    b["features"] = b["targets"][0]["features"];
    b["feature_min"] = b["targets"][0]["feature_min"];
    b["feature_max"] = b["targets"][0]["feature_max"];
    for (auto& t : b["targets"])
      for (const char* key : {"estimator", "why", "features", "feature_min", "feature_max", "mean_held_out_nrmse"}) t.erase(key);
    write(d.path() / "legacy_fit.json", legacy.dump());
    const auto [rcn, textn] = shell(cli + " predict " + (sweep / "eq6_fit.json").string() + " " + sweep.string() + " --json");
    const auto [rcl, textl] = shell(cli + " predict " + (d.path() / "legacy_fit.json").string() + " " + sweep.string() + " --json");
    ASSERT_EQ(rcn, 0) << textn;
    ASSERT_EQ(rcl, 0) << textl;
    EXPECT_EQ(nlohmann::json::parse(textl), nlohmann::json::parse(textn)) << "an old single-estimator fit file predicts as before";
  }
  // the summaries through predict: the same estimator, the same numbers
  const auto [rcs, texts] = shell(cli + " predict " + (sweep / "eq6_fit.json").string() + " " + sweep.string() + " --json");
  ASSERT_EQ(rcs, 0) << texts;
  const auto by_summary = nlohmann::json::parse(texts);
  ASSERT_EQ(by_summary.size(), 4u);
  EXPECT_TRUE(by_summary[0]["estimates"].contains("power_W"));
  // an old fit file (no "estimator"): Eq. 6, exactly the report's Eq. 6 fit
  nlohmann::json old = read_json(sweep / "eq6_fit.json");
  old.erase("estimator");
  write(d.path() / "old_fit.json", old.dump());
  const auto [rco, texto] = shell(cli + " predict " + (d.path() / "old_fit.json").string() + " " + sweep.string() + " --json");
  ASSERT_EQ(rco, 0) << texto;
  const auto by_old = nlohmann::json::parse(texto);
  const auto rep = read_json(sweep / "report.json");
  for (std::size_t i = 0; i < 4; ++i) {
    EXPECT_EQ(by_old[i]["e80_predicted_J"].get<double>(), rep["conditions"][i]["e80_fitted_J"].get<double>());
    EXPECT_FALSE(by_old[i]["estimates"].contains("power_W")) << "Eq. 6 of an old file estimates E80 only";
  }
  // report.md names the winner per target and the estimator the fit file holds; the figure's data are written
  std::ifstream md(sweep / "report.md");
  std::stringstream ss;
  ss << md.rdbuf();
  EXPECT_NE(ss.str().find("Wins on held-out error"), std::string::npos);
  EXPECT_NE(ss.str().find("The fit file (eq6_fit.json) holds **`rate`** for every target (`--estimator rate`"), std::string::npos);
  EXPECT_TRUE(fs::exists(sweep / "report" / "data" / "estimators.csv"));
  EXPECT_TRUE(fs::exists(sweep / "report" / "data" / "features.csv"));
}
