// `millsound windows`: a finished run's recording cut into windows of rotation time. One tiny drum run: the
// windows' counts add up to the summary's, one window over the whole record gives back the summary's E80,
// power, KE and AE peaks bitwise, and bad input is refused (exit 2); a constructed recording gives known
// quantiles and spreads.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "millsound/drum/api.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/study/spread.hpp"
#include "millsound/study/windows.hpp"
#include "study_fixtures.hpp"

using namespace millsound;
using namespace study_test;
using millsound::testutil::error_of;

namespace {

// One tiny drum run (tiny_drum.toml: ~250 balls, 150 mm drum, a lab-mounted sensor at the bottom) recorded
// for 0.1 s after 0.15 s of rotation (the bed needs that long from rest to throw counted impacts).
class TinyRecording : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new ScratchDir("windows");
    const drum::Scene scene = drum::load_scene(sweeps_dir() / "tiny_drum.toml", {{"time.steady_s", "0.15"}, {"time.record_s", "0.1"}});
    RunOptions o;
    o.out_dir = dir_->path() / "run";
    o.threads = 1;
    summary_ = new nlohmann::json(run(scene, o));
  }
  static void TearDownTestSuite() {
    delete summary_;
    delete dir_;
  }
  static fs::path run_dir() { return dir_->path() / "run"; }
  static ScratchDir* dir_;
  static nlohmann::json* summary_;
};
ScratchDir* TinyRecording::dir_ = nullptr;
nlohmann::json* TinyRecording::summary_ = nullptr;

TEST_F(TinyRecording, WindowCountsAddUpToTheSummarys) {
  const study::RunRecording rec = study::load_recording(run_dir());
  const auto& s = *summary_;
  EXPECT_NEAR(rec.record_start_s - rec.rotation_start_s, 0.15, rec.dt_s);  // the drum clock starts at the fill's end
  study::WindowOptions o;
  o.window_s = 0.025;
  const study::WindowSeries ws = study::cut_windows(rec, o);
  ASSERT_EQ(ws.windows.size(), 4u);
  EXPECT_EQ(ws.uncovered_s, 0.0);
  std::int64_t impacts = 0, onsets = 0;
  std::size_t samples = 0;
  for (const auto& w : ws.windows) impacts += w.impacts, onsets += w.onsets, samples += w.monitor_samples;
  EXPECT_GT(s["impacts"].get<std::int64_t>(), 2);
  EXPECT_EQ(impacts, s["impacts"].get<std::int64_t>());
  EXPECT_EQ(onsets, s["onsets"].get<std::int64_t>());
  // tiny_drum samples the monitors every 200 steps: the windows share the record's samples out, none twice
  study::WindowOptions whole;
  EXPECT_EQ(samples, study::cut_windows(rec, whole).windows.at(0).monitor_samples);
  EXPECT_EQ(ws.e80_J.n, 4u);
  EXPECT_TRUE(ws.e80_J.measured());
  ASSERT_EQ(ws.sensors.size(), 1u);
  ASSERT_EQ(ws.peaks[0].size(), 6u);
  EXPECT_GT(ws.peaks[0][0].mean, 0.0);
}

TEST_F(TinyRecording, OneWindowOverTheRecordIsTheSummaryExactly) {
  const auto& s = *summary_;
  const study::WindowSeries ws = study::cut_windows(study::load_recording(run_dir()), {});
  ASSERT_EQ(ws.windows.size(), 1u);
  const auto& w = ws.windows[0];
  EXPECT_EQ(w.impacts, s["impacts"].get<std::int64_t>());
  EXPECT_EQ(w.impacts_per_s, s["impacts_per_s"].get<double>());
  EXPECT_EQ(w.e80_J, s["e80_J"].get<double>());
  EXPECT_EQ(w.e50_J, s["e50_J"].get<double>());
  EXPECT_EQ(w.power_W, s["power_W"].get<double>());
  EXPECT_EQ(w.ke_per_ball_J, s["kinetic_energy_J"].get<double>() / s["particles"].get<double>());
  const auto& peaks = s["acoustics"]["peaks"];
  ASSERT_EQ(w.peaks.size(), peaks.size());
  for (std::size_t c = 0; c < peaks.size(); ++c) {
    ASSERT_EQ(w.peaks[c].size(), peaks[c]["modes"].size());
    for (std::size_t m = 0; m < w.peaks[c].size(); ++m) {
      EXPECT_EQ(w.peaks[c][m].amplitude_pa, peaks[c]["modes"][m]["amplitude_pa"].get<double>()) << "P" << m + 1;
      EXPECT_EQ(w.peaks[c][m].f_hz, peaks[c]["modes"][m]["f_hz"].get<double>()) << "P" << m + 1;
    }
  }
  // one window: the spread is unmeasured, never a zero
  EXPECT_EQ(ws.e80_J.n, 1u);
  EXPECT_FALSE(ws.e80_J.measured());
  EXPECT_TRUE(std::isnan(ws.e80_J.sd));
}

TEST_F(TinyRecording, CommandLineWritesTheCsvAndRefusesBadInput) {
  const std::string cli = MILLSOUND_CLI;
  const fs::path csv = dir_->path() / "w.csv";
  auto [rc, text] = shell(cli + " windows " + run_dir().string() + " --window 0.02 --from 0.16 --out " + csv.string());
  ASSERT_EQ(rc, 0) << text;
  EXPECT_NE(text.find("4 windows of 0.02 s over 0.16-0.24 s of rotation"), std::string::npos) << text;
  EXPECT_NE(text.find("e80_J"), std::string::npos) << text;
  std::ifstream in(csv);
  std::string line;
  std::vector<std::string> lines;
  while (std::getline(in, line)) lines.push_back(line);
  ASSERT_EQ(lines.size(), 1u + 4u + 4u) << "header, 4 windows, mean/sd/cv/n";
  EXPECT_EQ(lines[0].rfind("window,from_s,to_s,start_s,end_s,onsets,impacts,monitor_samples,impacts_per_s,e50_J,e80_J,power_W,ke_per_ball_J,bottom_P1_pa", 0), 0u)
      << lines[0];
  EXPECT_EQ(lines[5].rfind("mean,", 0), 0u);
  EXPECT_EQ(lines[8].rfind("n,", 0), 0u);

  struct Bad {
    std::string args, expect;
  };
  const std::vector<Bad> bad = {
      {"--window 0.5", "s window is longer than the"},
      {"--from 0.1", "is before the record"},
      {"--to 0.4", "is after the record"},
      {"--from 0.2 --to 0.18", "must be after --from"},
      {"--window 0", "--window: expected a duration > 0 s"},
  };
  for (const auto& b : bad) {
    auto [rc2, text2] = shell(cli + " windows " + run_dir().string() + " " + b.args);
    EXPECT_EQ(rc2, 2) << b.args << ": " << text2;
    EXPECT_NE(text2.find(b.expect), std::string::npos) << b.args << ": " << text2;
  }
  // a run directory without its impacts
  const fs::path broken = dir_->path() / "broken";
  fs::create_directories(broken);
  fs::copy_file(run_dir() / "summary.json", broken / "summary.json");
  fs::copy_file(run_dir() / "monitors.csv", broken / "monitors.csv");
  auto [rc3, text3] = shell(cli + " windows " + broken.string());
  EXPECT_EQ(rc3, 2) << text3;
  EXPECT_NE(text3.find("impacts.csv: missing"), std::string::npos) << text3;
  fs::copy_file(run_dir() / "impacts.csv", broken / "impacts.csv");
  fs::remove(broken / "monitors.csv");
  auto [rc4, text4] = shell(cli + " windows " + broken.string());
  EXPECT_EQ(rc4, 2) << text4;
  EXPECT_NE(text4.find("monitors.csv: missing"), std::string::npos) << text4;
  auto [rc5, text5] = shell(cli + " windows " + (dir_->path() / "nowhere").string());
  EXPECT_EQ(rc5, 2) << text5;
}

// A constructed recording: two 1 s windows, counted energies 1..100 J in the first and 101..200 J in the
// second (uncounted onsets of 1e6 J in both must not count), power 10 then 30 W, no sensors.
TEST(Windows, ConstructedRecordingGivesKnownQuantilesAndSpreads) {
  study::RunRecording r;
  r.scene = drum::parse_scene("", "(defaults)");
  r.particles = 10;
  r.dt_s = 1e-3;
  r.rotation_start_s = 0.5;
  r.record_start_s = 1.5;  // after 1 s of rotation
  r.record_s = 2.0;
  r.record_end_s = 3.5;
  for (int k = 0; k < 200; ++k) {
    acoustics::Impact im;
    im.t_s = 1.5 + (k + 0.5) * 0.01;
    im.energy_J = k + 1.0;
    im.vn_mps = 1.0;
    r.impacts.push_back(im);
    if (k % 50 == 0) {
      im.energy_J = 1e6;
      im.counted = 0;
      r.impacts.push_back(im);
    }
  }
  for (int n = 1; n <= 200; ++n) {  // a sample every 10 steps; the one at the record start belongs to neither window
    const double t = 1.5 + n * 1e-2;
    r.monitors.push_back({t, n <= 100 ? 5.0 : 15.0, n <= 100 ? 10.0 : 30.0});
  }
  r.monitors.insert(r.monitors.begin(), study::MonitorSample{1.5, 999.0, 999.0});
  study::WindowOptions o;
  o.window_s = 1.0;
  const study::WindowSeries ws = study::cut_windows(r, o);
  ASSERT_EQ(ws.windows.size(), 2u);
  EXPECT_DOUBLE_EQ(ws.windows[0].from_s, 1.0);
  EXPECT_EQ(ws.windows[0].impacts, 100);
  EXPECT_EQ(ws.windows[0].onsets, 102);
  EXPECT_DOUBLE_EQ(ws.windows[0].e80_J, 80.2);  // 1 + 0.8 * 99: linear between order statistics
  EXPECT_DOUBLE_EQ(ws.windows[0].e50_J, 50.5);
  EXPECT_DOUBLE_EQ(ws.windows[1].e80_J, 180.2);
  EXPECT_DOUBLE_EQ(ws.windows[0].impacts_per_s, 100.0);
  EXPECT_EQ(ws.windows[0].monitor_samples, 100u);
  EXPECT_DOUBLE_EQ(ws.windows[0].power_W, 10.0);
  EXPECT_DOUBLE_EQ(ws.windows[1].power_W, 30.0);
  EXPECT_DOUBLE_EQ(ws.windows[1].ke_per_ball_J, 1.5);
  EXPECT_TRUE(ws.windows[0].peaks.empty());
  EXPECT_EQ(ws.e80_J.n, 2u);
  EXPECT_DOUBLE_EQ(ws.e80_J.mean, 130.2);
  EXPECT_DOUBLE_EQ(ws.e80_J.sd, 100.0 / std::sqrt(2.0));  // two values 100 apart: sd = 100 / sqrt 2
  EXPECT_DOUBLE_EQ(ws.power_W.mean, 20.0);
  EXPECT_DOUBLE_EQ(ws.power_W.cv, std::sqrt(200.0) / 20.0);
  // a window the monitors do not sample is refused, not averaged over nothing
  o.window_s = 0.005;
  o.to_s = 1.02;
  EXPECT_NE(error_of([&] { study::cut_windows(r, o); }).find("holds no monitors.csv sample"), std::string::npos);
  o.window_s = 0.0005;  // and a window shorter than a DEM step
  EXPECT_NE(error_of([&] { study::cut_windows(r, o); }).find("shorter than one DEM step"), std::string::npos);
}

TEST(Spread, RuleNeedsTwoStandardErrorsAndTwoValuesASide) {
  const std::vector<double> a = {1.0, 2.0, 3.0}, b = {4.0, 5.0, 6.0}, c = {2.0, 3.0, 4.0}, one = {10.0};
  const study::Spread sa = study::spread_of(a), sb = study::spread_of(b), sc = study::spread_of(c), s1 = study::spread_of(one);
  EXPECT_DOUBLE_EQ(sa.mean, 2.0);
  EXPECT_DOUBLE_EQ(sa.sd, 1.0);
  EXPECT_DOUBLE_EQ(sa.cv, 0.5);
  // Δ = 3, SE = sqrt(1/3 + 1/3) = 0.816, threshold 1.63: supported; Δ = 1 < 1.63: within the spread
  const study::Difference ab = study::difference_of(sa, sb), ac = study::difference_of(sa, sc);
  EXPECT_EQ(ab.verdict, study::Support::supported);
  EXPECT_NEAR(ab.threshold, 2.0 * std::sqrt(2.0 / 3.0), 1e-15);
  EXPECT_EQ(ac.verdict, study::Support::within_spread);
  EXPECT_DOUBLE_EQ(ac.relative, 0.5);
  // one value: no sd, so no verdict — not "supported" by a zero spread
  EXPECT_EQ(study::difference_of(sa, s1).verdict, study::Support::unmeasured);
  EXPECT_TRUE(std::isnan(s1.sd));
  EXPECT_DOUBLE_EQ(study::difference_of(sa, s1).delta, 8.0);
  // NaN values (a window without impacts has no E80) are left out of n
  const std::vector<double> gaps = {1.0, std::nan(""), 3.0};
  EXPECT_EQ(study::spread_of(gaps).n, 2u);
}

}  // namespace
