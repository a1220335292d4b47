// Tests of the AE-model calibration (paper section 2.2): a synthetic single-impact recording made from
// Table 1 is fitted back (matrix pencil + Levenberg-Marquardt), with and without noise; bad input is rejected.
#include "millsound/acoustics/calibration.hpp"
#include "millsound/acoustics/synthesis.hpp"

#include <gtest/gtest.h>
#include <sndfile.h>
#include <unistd.h>

#include <toml++/toml.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <vector>

#include "../common/test_util.hpp"

namespace ma = millsound::acoustics;

namespace {

struct TrueMode {
  double amplitude_pa, f_hz, phase_rad;
};

// Paper Table 1 (eps*u_max in Pa, f in kHz converted to Hz, phi in rad).
const std::vector<TrueMode> table1 = {{4.05, 5810.0, 2.24},  {3.38, 7180.0, 1.79},  {7.17, 11600.0, 3.13},
                                      {5.68, 13500.0, -2.48}, {2.63, 15900.0, 1.71}, {5.61, 21300.0, -1.62}};
constexpr double beta_table1 = 57.0;  // 1/s, paper section 2.2
constexpr double fs = 1e5;            // Hz, paper section 4

// The recording written out independently of the library: Eq. 2 summed over the modes, impact at t0_s.
std::vector<double> synthetic_recording(std::size_t samples, double t0_s, double noise_fraction_of_rms, unsigned seed,
                                        double beta = beta_table1) {
  std::vector<double> y(samples, 0.0);
  for (std::size_t n = 0; n < samples; ++n) {
    const double t = static_cast<double>(n) / fs - t0_s;
    if (t < 0.0) continue;
    for (const TrueMode& m : table1)
      y[n] += m.amplitude_pa * std::exp(-beta * t) * std::sin(2.0 * std::numbers::pi * m.f_hz * t + m.phase_rad);
  }
  if (noise_fraction_of_rms > 0.0) {
    double ss = 0.0;
    std::size_t active = 0;
    for (std::size_t n = 0; n < samples; ++n)
      if (static_cast<double>(n) / fs >= t0_s) {
        ss += y[n] * y[n];
        ++active;
      }
    const double sigma = noise_fraction_of_rms * std::sqrt(ss / static_cast<double>(active));
    std::mt19937_64 rng(seed);
    std::normal_distribution<double> noise(0.0, sigma);
    for (double& v : y) v += noise(rng);
  }
  return y;
}

// The fitted mode nearest in frequency to f_hz.
const ma::Mode& nearest(const ma::CalibrationResult& r, double f_hz) {
  return *std::min_element(r.modes.begin(), r.modes.end(), [&](const ma::Mode& a, const ma::Mode& b) {
    return std::abs(a.f_hz - f_hz) < std::abs(b.f_hz - f_hz);
  });
}

double phase_difference(double a, double b) { return std::abs(std::remainder(a - b, 2.0 * std::numbers::pi)); }

// Every Table 1 mode recovered to rounding (1e-8 relative in f and A, 1e-8 rad in phase, and in beta unless
// check_beta is false): for noise-free recordings of the exact model.
void expect_table1_exact(const ma::CalibrationResult& r, bool check_beta = true) {
  for (const TrueMode& t : table1) {
    const ma::Mode& m = nearest(r, t.f_hz);
    EXPECT_NEAR(m.f_hz, t.f_hz, 1e-8 * t.f_hz);
    EXPECT_NEAR(m.amplitude_pa, t.amplitude_pa, 1e-8 * t.amplitude_pa);
    EXPECT_LT(phase_difference(m.phase_rad, t.phase_rad), 1e-8);
    if (check_beta) {
      EXPECT_NEAR(m.beta_per_s, beta_table1, 1e-8 * beta_table1);
    }
  }
}

// Every Table 1 mode within issue 4's acceptance tolerances for 5 % noise: f 0.5 %, A 5 %, beta 5 %.
void expect_table1_within_noise_tolerances(const ma::CalibrationResult& r, const std::string& label = "") {
  for (const TrueMode& t : table1) {
    const ma::Mode& m = nearest(r, t.f_hz);
    EXPECT_NEAR(m.f_hz, t.f_hz, 0.005 * t.f_hz) << label;
    EXPECT_NEAR(m.amplitude_pa, t.amplitude_pa, 0.05 * t.amplitude_pa) << label;
    EXPECT_NEAR(m.beta_per_s, beta_table1, 0.05 * beta_table1) << label;
  }
}

using millsound::testutil::contains;
using millsound::testutil::error_of;

}  // namespace

TEST(Calibration, RecoversTable1FromNoiselessRecordingToHighPrecision) {
  const std::vector<double> y = synthetic_recording(5000, 0.0, 0.0, 0);  // 50 ms at 100 kHz
  ma::CalibrationOptions opt;
  opt.t0_s = 0.0;
  const ma::CalibrationResult r = ma::calibrate(y, fs, opt);
  ASSERT_EQ(r.modes.size(), 6u);
  EXPECT_TRUE(r.converged);
  // Exact model, exact data: LM converges to the true parameters up to rounding in the 5000-sample sums
  // (relative ~1e-13 per parameter, amplified by the conditioning of the Jacobian); 1e-8 leaves ample margin.
  expect_table1_exact(r);
  EXPECT_LT(r.residual_rel, 1e-10);
  EXPECT_TRUE(r.warnings.empty());
}

TEST(Calibration, RecoversTable1WithFivePercentNoise) {
  // 5 % white Gaussian noise: sigma = 0.05 x RMS of the 50 ms noiseless signal (issue 4's acceptance test).
  const std::vector<double> y = synthetic_recording(5000, 0.0, 0.05, 42);
  for (ma::BetaModel beta : {ma::BetaModel::shared, ma::BetaModel::per_mode}) {
    ma::CalibrationOptions opt;
    opt.t0_s = 0.0;
    opt.beta = beta;
    const ma::CalibrationResult r = ma::calibrate(y, fs, opt);
    ASSERT_EQ(r.modes.size(), 6u);
    EXPECT_TRUE(r.converged);
    // Acceptance tolerances of issue 4. The Cramer-Rao bounds at this noise level are far tighter (f ~ 0.1 Hz,
    // A ~ 0.3 %, beta ~ 1 % per mode), so these bounds test the fit, not the luck of the seed.
    expect_table1_within_noise_tolerances(r, to_string(beta));
    // The residual is the noise: 5 % of the RMS over the same window, so residual_rel ~ 0.05.
    EXPECT_NEAR(r.residual_rel, 0.05, 0.005);
  }
}

TEST(Calibration, RecoversDistinctPerModeBeta) {
  // Each mode with its own decay (40 ... 90 1/s), as a scene with per-mode beta_per_s would make.
  std::vector<ma::Mode> truth;
  for (std::size_t i = 0; i < table1.size(); ++i)
    truth.push_back({table1[i].f_hz, table1[i].amplitude_pa, table1[i].phase_rad, 40.0 + 10.0 * static_cast<double>(i)});
  std::vector<double> y(4000, 0.0);
  for (std::size_t n = 0; n < y.size(); ++n) {
    const double t = static_cast<double>(n) / fs;
    for (const ma::Mode& m : truth)
      y[n] += m.amplitude_pa * std::exp(-m.beta_per_s * t) * std::sin(2.0 * std::numbers::pi * m.f_hz * t + m.phase_rad);
  }
  ma::CalibrationOptions opt;
  opt.t0_s = 0.0;
  opt.beta = ma::BetaModel::per_mode;
  const ma::CalibrationResult r = ma::calibrate(y, fs, opt);
  EXPECT_EQ(r.beta, ma::BetaModel::per_mode);
  // Noise-free: exact to rounding, as in the shared-beta case (1e-8).
  for (const ma::Mode& t : truth) {
    const ma::Mode& m = nearest(r, t.f_hz);
    EXPECT_NEAR(m.beta_per_s, t.beta_per_s, 1e-8 * t.beta_per_s);
    EXPECT_NEAR(m.amplitude_pa, t.amplitude_pa, 1e-8 * t.amplitude_pa);
  }
  // A shared beta cannot represent this signal: the fit is worse and the single beta lies among the true ones.
  opt.beta = ma::BetaModel::shared;
  const ma::CalibrationResult shared = ma::calibrate(y, fs, opt);
  EXPECT_GT(shared.residual_rel, 1e-3);
  EXPECT_GT(shared.modes[0].beta_per_s, 40.0);
  EXPECT_LT(shared.modes[0].beta_per_s, 90.0);
}

TEST(Calibration, DetectsOnsetAfterQuietPreTrigger) {
  // 3 ms of silence before the impact; the onset detector must find the impact sample.
  const double t0 = 0.003;
  const std::vector<double> y = synthetic_recording(300 + 3000, t0, 0.0, 0);
  const ma::CalibrationResult r = ma::calibrate(y, fs);
  EXPECT_TRUE(r.t0_detected);
  EXPECT_EQ(r.first_sample, 300u);
  EXPECT_NEAR(r.t0_s, t0, 1e-12);
  expect_table1_exact(r, /*check_beta=*/false);
}

TEST(Calibration, DetectsOnsetInNoisyRecording) {
  // 3 ms of pre-trigger noise, then the impact, 5 % noise throughout (as a real triggered recording).
  const double t0 = 0.003;
  const std::vector<double> y = synthetic_recording(300 + 5000, t0, 0.05, 11);
  const ma::CalibrationResult r = ma::calibrate(y, fs);
  EXPECT_TRUE(r.t0_detected);
  // The first signal samples can hide below the 4-sigma noise level (the mode sum starts near 0 Pa), so
  // the onset may land a few samples late: allow 5 samples (50 us).
  EXPECT_GE(r.first_sample, 300u);
  EXPECT_LE(r.first_sample, 305u);
  // An onset delta samples late rescales amplitudes by e^{-beta delta / fs} (< 0.3 %) and shifts phases only.
  expect_table1_within_noise_tolerances(r);
}

TEST(Calibration, InvertsModalSynthesisOfOneOffGridImpact) {
  // Round trip through the synthesis module: one reference impact (amplitude factor 1, distance 0) between
  // two samples, synthesised by the exact modal recursion; fitting with t0 = the impact time must give the
  // scene's modes back (Table 1 with beta = 57).
  const double t_impact = 0.0012345;  // s, 0.45 samples after sample 123
  ma::SourceTerms sources;
  sources.t_s = {t_impact};
  sources.amplitude = {1.0};
  sources.sensor_names = {"sensor"};
  sources.impacts_in_list = sources.impacts_used = 1;
  const ma::SampleGrid grid{0.0, fs, 4000};
  const std::vector<ma::Mode> modes = ma::table1_modes();
  const ma::Signal signal = ma::synthesise_modal(sources, modes, grid);
  ASSERT_EQ(signal.samples, 4000u);
  ma::CalibrationOptions opt;
  opt.t0_s = t_impact;
  const ma::CalibrationResult r = ma::calibrate(std::span<const double>(signal.channel(0), signal.samples), fs, opt);
  EXPECT_EQ(r.first_sample, 124u);
  // The recursion is exact to ~1e-12 relative, so the fitted parameters agree to far better than 1e-7.
  for (const ma::Mode& t : modes) {
    const ma::Mode& m = nearest(r, t.f_hz);
    EXPECT_NEAR(m.f_hz, t.f_hz, 1e-7 * t.f_hz);
    EXPECT_NEAR(m.amplitude_pa, t.amplitude_pa, 1e-7 * t.amplitude_pa);
    EXPECT_LT(phase_difference(m.phase_rad, t.phase_rad), 1e-7);
    EXPECT_NEAR(m.beta_per_s, t.beta_per_s, 1e-7 * t.beta_per_s);
  }
}

TEST(Calibration, RejectsBadInput) {
  const std::vector<double> y = synthetic_recording(5000, 0.0, 0.0, 0);
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(std::vector<double>(y.begin(), y.begin() + 40), fs); }),
                       "only 40 samples after t0"));
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(std::vector<double>(1000, 0.0), fs); }), "is zero"));
  std::vector<double> with_nan = y;
  with_nan[123] = std::nan("");
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(with_nan, fs); }), "sample 123 (t = 0.00123 s) is nan"));
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(y, 0.0); }), "sample rate 0 Hz"));
  ma::CalibrationOptions late;
  late.t0_s = 0.0499;
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(y, fs, late); }), "samples after t0"));
  ma::CalibrationOptions none;
  none.modes = 0;
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate(y, fs, none); }), "modes = 0"));
  EXPECT_TRUE(contains(error_of([&] { ma::parse_beta_model("global"); }), "unknown beta model 'global'"));
}

// ---- files: CSV and WAV recordings in, calibration.json and the [[acoustics.modes]] TOML fragment out ----

namespace {

namespace stdfs = std::filesystem;

using TempDir = millsound::testutil::ScratchDir;

void write_csv(const stdfs::path& path, const std::vector<double>& y, double start_s) {
  std::ofstream out(path);
  out << "t_s,p_pa\n";
  out.precision(17);
  for (std::size_t n = 0; n < y.size(); ++n) out << start_s + static_cast<double>(n) / fs << ',' << y[n] << '\n';
}

// 32-bit float WAV with the given channels (each the same length), written directly with libsndfile.
void write_wav(const stdfs::path& path, const std::vector<std::vector<double>>& channels) {
  SF_INFO info{};
  info.samplerate = static_cast<int>(fs);
  info.channels = static_cast<int>(channels.size());
  info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
  SNDFILE* f = sf_open(path.c_str(), SFM_WRITE, &info);
  ASSERT_NE(f, nullptr) << sf_strerror(nullptr);
  std::vector<float> inter(channels[0].size() * channels.size());
  for (std::size_t n = 0; n < channels[0].size(); ++n)
    for (std::size_t c = 0; c < channels.size(); ++c) inter[n * channels.size() + c] = static_cast<float>(channels[c][n]);
  sf_writef_float(f, inter.data(), static_cast<sf_count_t>(channels[0].size()));
  sf_close(f);
}

}  // namespace

TEST(CalibrationFiles, CsvRecordingToDirectoryWritesJsonAndSceneToml) {
  TempDir dir("calibration_csv");
  // 1 ms of silence, then the impact; the CSV clock starts at 0.25 s (t0 on that clock = 0.251 s).
  const std::vector<double> y = synthetic_recording(100 + 2000, 0.001, 0.0, 0);
  write_csv(dir.path() / "impact.csv", y, 0.25);
  const stdfs::path out = dir.path() / "out";
  const ma::CalibrationRun run = ma::calibrate_recording_to_directory(dir.path() / "impact.csv", {}, out);

  std::ifstream json_file(out / "calibration.json");
  const nlohmann::json j = nlohmann::json::parse(json_file);
  ASSERT_EQ(j["modes"].size(), 6u);
  EXPECT_EQ(j, ma::calibration_file_json(run));  // the file is the typed record's
  ASSERT_EQ(run.fit.modes.size(), 6u);
  EXPECT_EQ(j["modes"][2]["f_hz"].get<double>(), run.fit.modes[2].f_hz);
  EXPECT_LT(run.fit.residual_rel, 1e-6);  // CSV at %.17g: exact data, the fit is exact
  EXPECT_NEAR(j["fit"]["t0_recording_s"].get<double>(), 0.251, 1e-9);
  EXPECT_EQ(run.t0_recording_s, j["fit"]["t0_recording_s"].get<double>());
  EXPECT_NEAR(run.start_s, 0.25, 1e-12);
  EXPECT_EQ(run.modes_toml, out / "modes.toml");
  EXPECT_EQ(run.calibration_json, out / "calibration.json");
  for (const TrueMode& t : table1) {
    const auto it = std::min_element(j["modes"].begin(), j["modes"].end(), [&](const auto& a, const auto& b) {
      return std::abs(a["f_hz"].template get<double>() - t.f_hz) < std::abs(b["f_hz"].template get<double>() - t.f_hz);
    });
    EXPECT_NEAR((*it)["f_hz"].get<double>(), t.f_hz, 1e-6 * t.f_hz);
    EXPECT_NEAR((*it)["amplitude_pa"].get<double>(), t.amplitude_pa, 1e-6 * t.amplitude_pa);
    EXPECT_LT(phase_difference((*it)["phase_rad"].get<double>(), t.phase_rad), 1e-6);
    EXPECT_NEAR((*it)["beta_per_s"].get<double>(), beta_table1, 1e-6 * beta_table1);
  }

  // The TOML fragment parses and carries exactly the JSON modes (shortest round-trip decimals).
  const toml::table scene = toml::parse_file((out / "modes.toml").string());
  const toml::array* modes = scene["acoustics"]["modes"].as_array();
  ASSERT_NE(modes, nullptr);
  ASSERT_EQ(modes->size(), 6u);
  for (std::size_t i = 0; i < 6; ++i) {
    const toml::table& m = *modes->get(i)->as_table();
    for (const char* key : {"f_hz", "amplitude_pa", "phase_rad", "beta_per_s"}) {
      ASSERT_TRUE(m[key].is_floating_point()) << key;
      EXPECT_EQ(m[key].value<double>().value(), j["modes"][i][key].get<double>()) << key;
    }
  }
  // Written atomically: nothing but the two outputs is left in the directory.
  std::size_t entries = 0;
  for (const auto& e : stdfs::directory_iterator(out)) {
    ++entries;
    EXPECT_TRUE(e.path().filename() == "calibration.json" || e.path().filename() == "modes.toml") << e.path();
  }
  EXPECT_EQ(entries, 2u);
}

TEST(CalibrationFiles, WavChannelsAndErrors) {
  TempDir dir("calibration_wav");
  const std::vector<double> y = synthetic_recording(3000, 0.0, 0.0, 0);
  write_wav(dir.path() / "two.wav", {std::vector<double>(y.size(), 0.0), y});
  ma::CalibrationOptions opt;
  opt.channel = 1;
  opt.t0_s = 0.0;
  const ma::Recording rec = ma::read_recording(dir.path() / "two.wav", opt);
  EXPECT_EQ(rec.channels, 2u);
  EXPECT_EQ(rec.sample_rate_hz, fs);
  ASSERT_EQ(rec.samples.size(), y.size());
  const ma::CalibrationResult r = ma::calibrate(rec.samples, rec.sample_rate_hz, opt);
  // float32 WAV: samples rounded to 2^-24 relative (~6e-8), i.e. noise ~1e-7 of the RMS; the fitted
  // parameters then agree with Table 1 to ~1e-7, so 1e-5 is a safe bound.
  for (const TrueMode& t : table1) {
    EXPECT_NEAR(nearest(r, t.f_hz).f_hz, t.f_hz, 1e-5 * t.f_hz);
    EXPECT_NEAR(nearest(r, t.f_hz).amplitude_pa, t.amplitude_pa, 1e-5 * t.amplitude_pa);
  }
  EXPECT_LT(r.residual_rel, 1e-6);

  ma::CalibrationOptions missing;
  missing.channel = 2;
  EXPECT_TRUE(contains(error_of([&] { ma::read_recording(dir.path() / "two.wav", missing); }),
                       "channel 2 requested but the file has 2 channel(s)"));
  EXPECT_TRUE(contains(error_of([&] { ma::calibrate_recording_to_directory(dir.path() / "two.wav", {}, dir.path() / "o"); }),
                       "channel 0: calibrate: every one of the 3000 samples is zero"));
  EXPECT_FALSE(stdfs::exists(dir.path() / "o" / "calibration.json"));
  std::ofstream(dir.path() / "text.wav") << "this is not audio\n";
  EXPECT_TRUE(contains(error_of([&] { ma::read_recording(dir.path() / "text.wav"); }), "text.wav"));
  EXPECT_TRUE(contains(error_of([&] { ma::read_recording(dir.path() / "absent.csv"); }), "absent.csv"));
}
