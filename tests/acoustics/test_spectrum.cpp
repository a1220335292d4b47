// Spectrum normalisation, window options, plan reuse and the Table 1 peaks of a single impact.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {
namespace {

Signal sinusoid(std::size_t n, double fs, double f, double amplitude, double phase) {
  Signal s;
  s.sample_rate_hz = fs;
  s.samples = n;
  s.channels = {"x"};
  s.data.resize(n);
  for (std::size_t i = 0; i < n; ++i) s.data[i] = amplitude * std::sin(2.0 * std::numbers::pi * f * static_cast<double>(i) / fs + phase);
  return s;
}

TEST(Spectrum, SinusoidOfAmplitudeAReadsA) {
  const double fs = 1e5, A = 3.7;
  for (std::size_t n : {std::size_t{20000}, std::size_t{4096}, std::size_t{12345}}) {
    const double f = 123.0 * fs / static_cast<double>(n);  // on bin 123
    for (SpectrumWindow window : {SpectrumWindow::rect, SpectrumWindow::hann}) {
      SpectrumOptions options;
      options.window = window;
      const Spectrum spectrum = amplitude_spectrum(sinusoid(n, fs, f, A, 0.4), options);
      ASSERT_EQ(spectrum.bins, n / 2 + 1);
      // 1e-10: FFT rounding ~ eps log2 N relative to the peak
      EXPECT_NEAR(spectrum.channel(0)[123], A, 1e-10 * A) << n << " " << to_string(window);
      EXPECT_NEAR(spectrum.frequency_hz(123), f, 1e-9);
    }
  }
  // A constant reads its value in bin 0.
  Signal dc = sinusoid(1000, fs, 0.0, 0.0, 0.0);
  for (double& v : dc.data) v = 2.5;
  EXPECT_NEAR(amplitude_spectrum(dc, {}).channel(0)[0], 2.5, 1e-12);
}

TEST(Spectrum, WelchAveragingKeepsAmplitude) {
  const double fs = 1e5, A = 1.3;
  SpectrumOptions options;
  options.welch_segments = 3;  // N = 4000 -> segments of 2000, hop 1000
  options.window = SpectrumWindow::hann;
  const double f = 50.0 * fs / 2000.0;
  const Spectrum spectrum = amplitude_spectrum(sinusoid(4000, fs, f, A, 1.0), options);
  ASSERT_EQ(spectrum.bins, 1001u);
  EXPECT_NEAR(spectrum.df_hz, 50.0, 1e-12);
  EXPECT_NEAR(spectrum.channel(0)[50], A, 1e-10 * A);  // every segment reads A, their rms too
}

TEST(Spectrum, PlansAreMadeOncePerSize) {
  const Signal s = sinusoid(7777, 1e5, 1000.0, 1.0, 0.0);
  amplitude_spectrum(s, {});
  const std::size_t plans = fft_plan_count();
  amplitude_spectrum(s, {});
  amplitude_spectrum(s, {});
  EXPECT_EQ(fft_plan_count(), plans);
}

TEST(Spectrum, SingleImpactPeaksAtTable1FrequenciesWithinOneBin) {
  AcousticsConfig config = testing::one_sensor_config();
  config.end_s = 0.2;  // paper: 0.2 s at 100 kHz
  ImpactList impacts;
  impacts.push_back(testing::reference_impact(0.0));
  const Signal signal = synthesise(impacts, config);
  const Spectrum spectrum = amplitude_spectrum(signal, config.spectrum);
  const std::vector<ChannelPeaks> peaks = find_peaks(spectrum, config.modes, config.spectrum);
  ASSERT_EQ(peaks.size(), 1u);
  ASSERT_EQ(peaks[0].modes.size(), 6u);
  ASSERT_EQ(peaks[0].top.size(), 6u);
  std::vector<double> top_f;
  for (const Peak& p : peaks[0].top) top_f.push_back(p.f_hz);
  std::sort(top_f.begin(), top_f.end());
  for (std::size_t i = 0; i < 6; ++i) {
    EXPECT_LE(std::abs(peaks[0].modes[i].f_hz - config.modes[i].f_hz), spectrum.df_hz) << "mode " << i;
    EXPECT_LE(std::abs(top_f[i] - config.modes[i].f_hz), spectrum.df_hz) << "top peak " << i;
    EXPECT_GT(peaks[0].modes[i].amplitude_pa, 0.0);
  }
  // Mode 3 (7.17 Pa) beats mode 5 (2.63 Pa): the peak heights follow the Table 1 amplitudes.
  EXPECT_GT(peaks[0].modes[2].amplitude_pa, peaks[0].modes[4].amplitude_pa);
}

}  // namespace
}  // namespace millsound::acoustics
