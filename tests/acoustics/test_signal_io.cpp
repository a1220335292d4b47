// WAV/CSV signal files, and synthesise_to_directory's atomic outputs and summary.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/pipeline.hpp"
#include "millsound/acoustics/signal_io.hpp"

namespace millsound::acoustics {
namespace {

Signal two_channel_signal() {
  Signal s;
  s.sample_rate_hz = 1e5;
  s.start_s = 0.5;
  s.samples = 3001;
  s.channels = {"near", "far"};
  s.data.resize(2 * s.samples);
  for (std::size_t n = 0; n < s.samples; ++n) {
    s.data[n] = 12.0 * std::sin(0.01 * static_cast<double>(n));  // |x| > 1: float WAV keeps Pa as-is
    s.data[s.samples + n] = 1e-3 * std::cos(0.02 * static_cast<double>(n));
  }
  return s;
}

TEST(SignalIo, WavRoundTripKeepsPascalsAsFloat) {
  testing::TempDir dir("wav");
  const Signal s = two_channel_signal();
  write_signal_wav(dir.path() / "signal.wav", s);
  const Signal back = read_signal(dir.path() / "signal.wav");
  EXPECT_EQ(back.sample_rate_hz, 1e5);
  ASSERT_EQ(back.channels.size(), 2u);
  ASSERT_EQ(back.samples, s.samples);
  for (std::size_t i = 0; i < s.data.size(); ++i)
    EXPECT_NEAR(back.data[i], s.data[i], 6e-8 * std::abs(s.data[i]) + 1e-45);  // float rounding: 2^-24 relative
}

TEST(SignalIo, WavBytesDependOnTheSignalOnly) {
  // libsndfile's default PEAK chunk carries the wall-clock time of writing: two runs of one scene (e.g. on
  // 1 and 2 threads) wrote signal.wav files that differed in that stamp. The file must hold no such chunk.
  testing::TempDir dir("wav_bytes");
  write_signal_wav(dir.path() / "signal.wav", two_channel_signal());
  std::ifstream in(dir.path() / "signal.wav", std::ios::binary);
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t data = bytes.find("data");
  ASSERT_NE(data, std::string::npos);
  EXPECT_EQ(bytes.substr(0, data).find("PEAK"), std::string::npos);
}

TEST(SignalIo, CsvRoundTripIsExact) {
  testing::TempDir dir("csv");
  const Signal s = two_channel_signal();
  write_signal_csv(dir.path() / "signal.csv", s);
  const Signal back = read_signal(dir.path() / "signal.csv");
  EXPECT_EQ(back.channels, s.channels);
  EXPECT_EQ(back.sample_rate_hz, 1e5);
  EXPECT_DOUBLE_EQ(back.start_s, 0.5);
  EXPECT_EQ(back.data, s.data);  // %.17g round-trips every double
  std::ofstream(dir.path() / "bad.csv") << "t_s,a\n0,1\n1e-5,x\n";
  try {
    read_signal(dir.path() / "bad.csv");
    ADD_FAILURE() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("line 3"), std::string::npos) << e.what();
  }
}

TEST(SignalIo, SynthesiseToDirectoryWritesFilesAndSummary) {
  testing::TempDir dir("pipeline");
  AcousticsConfig config = testing::one_sensor_config();
  config.sensors.push_back(Sensor{"s50", SensorMount::shell, 0.0, 0.05, 0, 0});
  config.end_s = 0.05;
  ImpactList impacts;
  impacts.push_back(testing::reference_impact(0.0));
  impacts.push_back(testing::reference_impact(0.01));
  const SynthesisSummary summary = synthesise_to_directory(impacts, config, dir.path() / "out");
  for (const char* name : {"signal.wav", "signal.csv", "spectrum.csv"}) EXPECT_TRUE(std::filesystem::exists(dir.path() / "out" / name)) << name;
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir.path() / "out"), std::filesystem::directory_iterator()), 3);
  EXPECT_EQ(summary.method, SynthesisMethod::modal);
  EXPECT_EQ(summary.impacts, 2u);
  EXPECT_EQ(summary.samples, 5001u);
  EXPECT_EQ(summary.sensor_names, (std::vector<std::string>{"s0", "s50"}));
  EXPECT_EQ(summary.files, (std::vector<std::string>{"signal.wav", "signal.csv", "spectrum.csv"}));
  EXPECT_GE(summary.synthesis_s, 0.0);
  ASSERT_EQ(summary.peaks.size(), 2u);
  EXPECT_EQ(summary.peaks[1].sensor, "s50");
  ASSERT_EQ(summary.peaks[0].modes.size(), 6u);
  // The sensor 50 mm away reads half the pressure at every peak (1e-9: identical spectra up to rounding).
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(summary.peaks[1].modes[i].amplitude_pa, 0.5 * summary.peaks[0].modes[i].amplitude_pa, 1e-9);
  const Signal csv = read_signal(dir.path() / "out" / "signal.csv");
  EXPECT_EQ(csv.channels, (std::vector<std::string>{"s0", "s50"}));

  // The record reads back to the same summary, and what it writes (a run's summary.json `acoustics`) keeps its keys.
  const nlohmann::json j = summary;
  EXPECT_EQ(j["method"], "modal");
  EXPECT_EQ(j["sensors"], 2);
  EXPECT_EQ(j["peaks"][1]["sensor"], "s50");
  EXPECT_FALSE(j.contains("direct_window_s"));
  const SynthesisSummary back = nlohmann::json::parse(j.dump()).get<SynthesisSummary>();
  EXPECT_EQ(nlohmann::json(back), j);
  EXPECT_EQ(back.peaks[1].modes[3].amplitude_pa, summary.peaks[1].modes[3].amplitude_pa);
  // a direct synthesis without a truncation window writes "inf", which reads back as infinity
  SynthesisSummary direct = summary;
  direct.method = SynthesisMethod::direct;
  direct.direct_window_s = std::numeric_limits<double>::infinity();
  const nlohmann::json jd = direct;
  EXPECT_EQ(jd["direct_window_s"], "inf");
  EXPECT_EQ(jd.get<SynthesisSummary>().direct_window_s, std::numeric_limits<double>::infinity());
  nlohmann::json bad = j;
  bad.erase("samples");
  EXPECT_THROW(bad.get<SynthesisSummary>(), std::invalid_argument);
  bad = j;
  bad["method"] = "fourier";
  EXPECT_THROW(bad.get<SynthesisSummary>(), std::invalid_argument);
}

TEST(SignalIo, FailedSynthesisLeavesNothingBehind) {
  testing::TempDir dir("failed");
  AcousticsConfig config = testing::one_sensor_config();
  config.method = SynthesisMethod::response;
  config.response_path = dir.path() / "no_such_response.wav";
  ImpactList impacts;
  impacts.push_back(testing::reference_impact(0.0));
  EXPECT_THROW(synthesise_to_directory(impacts, config, dir.path() / "out"), std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir.path() / "out" / "signal.wav"));
  // A response recorded as WAV drives the response method.
  Signal h;
  h.sample_rate_hz = 1e5;
  h.samples = 2000;
  h.channels = {"h"};
  h.data = modal_impulse_response(config.modes, 1e5, 2000);
  write_signal_csv(dir.path() / "response.csv", h);
  config.response_path = dir.path() / "response.csv";
  config.end_s = 0.01;
  const SynthesisSummary summary = synthesise_to_directory(impacts, config, dir.path() / "out");
  EXPECT_EQ(summary.method, SynthesisMethod::response);
  EXPECT_EQ(summary.response_path, config.response_path.string());
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "out" / "signal.wav"));
}

TEST(SignalIo, NoImpactsGiveASilentSignal) {
  testing::TempDir dir("silent");
  AcousticsConfig config = testing::one_sensor_config();
  const SynthesisSummary summary = synthesise_to_directory(ImpactList{}, config, dir.path());
  EXPECT_EQ(summary.impacts, 0u);
  EXPECT_EQ(summary.samples, 5001u);  // tail_s = 0.05 s at 100 kHz from t = 0
  const Signal csv = read_signal(dir.path() / "signal.csv");
  for (double v : csv.data) EXPECT_EQ(v, 0.0);
}

}  // namespace
}  // namespace millsound::acoustics
