// The acoustics facade used by `millsound run` / `millsound synth` and embedding programs.
#include "millsound/acoustics/pipeline.hpp"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/signal_io.hpp"

namespace millsound::acoustics {

AcousticsResult analyse_impacts(const ImpactList& impacts, const AcousticsConfig& config) {
  AcousticsResult result;
  result.signal = synthesise(impacts, config, &result.sources, &result.synthesis_s);
  result.sources.amplitude.clear();
  result.sources.amplitude.shrink_to_fit();
  for (std::size_t c = 0; c < result.signal.channels.size(); ++c) {
    const double* y = result.signal.channel(c);
    for (std::size_t n = 0; n < result.signal.samples; ++n)
      if (!std::isfinite(y[n])) {
        std::ostringstream message;
        message.precision(17);
        message << "synthesis produced a non-finite pressure (" << y[n] << ") at sensor '" << result.signal.channels[c]
                << "', sample " << n << " (t = " << result.signal.time_s(n)
                << " s): check the modes, the impact list's vn_mps/energy_J and the response file for huge or invalid values";
        throw std::runtime_error(message.str());
      }
  }
  const auto start = std::chrono::steady_clock::now();
  result.spectrum = amplitude_spectrum(result.signal, config.spectrum);
  result.peaks = find_peaks(result.spectrum, config.modes, config.spectrum);
  result.spectrum_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

nlohmann::json summarise(const AcousticsResult& result, const AcousticsConfig& config) {
  auto peak_json = [](const Peak& p) { return nlohmann::json{{"f_hz", p.f_hz}, {"amplitude_pa", p.amplitude_pa}}; };
  nlohmann::json peaks = nlohmann::json::array();
  for (const ChannelPeaks& channel : result.peaks) {
    nlohmann::json modes = nlohmann::json::array(), top = nlohmann::json::array();
    for (const Peak& p : channel.modes) modes.push_back(peak_json(p));
    for (const Peak& p : channel.top) top.push_back(peak_json(p));
    peaks.push_back({{"sensor", channel.sensor}, {"modes", modes}, {"top", top}});
  }
  nlohmann::json summary = {
      {"method", to_string(config.method)},
      {"impacts", result.sources.impacts_used},
      {"impacts_in_list", result.sources.impacts_in_list},
      {"pairs_skipped_far", result.sources.pairs_skipped_far},
      {"samples", result.signal.samples},
      {"sample_rate_hz", result.signal.sample_rate_hz},
      {"start_s", result.signal.start_s},
      {"duration_s", static_cast<double>(result.signal.samples) / result.signal.sample_rate_hz},
      {"sensors", result.signal.channels.size()},
      {"sensor_names", result.signal.channels},
      {"amplitude_law", to_string(config.amplitude_law)},
      {"spectrum_window", to_string(config.spectrum.window)},
      {"welch_segments", config.spectrum.welch_segments},
      {"spectrum_df_hz", result.spectrum.df_hz},
      {"synthesis_s", result.synthesis_s},
      {"spectrum_s", result.spectrum_s},
      {"peaks", peaks},
  };
  if (config.method == SynthesisMethod::direct)
    summary["direct_window_s"] = std::isfinite(config.direct_window_s) ? nlohmann::json(config.direct_window_s) : nlohmann::json("inf");
  if (config.method == SynthesisMethod::response) summary["response_path"] = config.response_path.string();
  return summary;
}

nlohmann::json synthesise_to_directory(const ImpactList& impacts, const AcousticsConfig& config,
                                       const std::filesystem::path& out_dir) {
  const AcousticsResult result = analyse_impacts(impacts, config);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + out_dir.string() + "': " + ec.message());
  // refused before a byte is written when the disk cannot hold it: signal.wav (4 B a value), signal.csv and
  // spectrum.csv (at most 25 B a value, %.17g and a separator)
  const double values = static_cast<double>(result.signal.samples) * static_cast<double>(result.signal.channels.size());
  const double bytes = values * (4.0 + 25.0) + static_cast<double>(result.spectrum.bins) * static_cast<double>(result.spectrum.channels.size() + 1) * 25.0;
  const std::filesystem::space_info space = std::filesystem::space(out_dir, ec);
  if (!ec && bytes > static_cast<double>(space.available)) {
    std::ostringstream m;
    m.precision(3);
    m << "the AE outputs (signal.wav, signal.csv, spectrum.csv) need about " << bytes * 1e-9 << " GB and '" << out_dir.string()
      << "' has " << static_cast<double>(space.available) * 1e-9 << " GB free; shorten the signal window or free space";
    throw std::invalid_argument(m.str());
  }
  StagedFiles files;  // all three appear together or not at all
  write_signal_wav(files.stage(out_dir / "signal.wav"), result.signal);
  write_signal_csv(files.stage(out_dir / "signal.csv"), result.signal);
  write_spectrum_csv(files.stage(out_dir / "spectrum.csv"), result.spectrum);
  files.commit();
  nlohmann::json summary = summarise(result, config);
  summary["files"] = {"signal.wav", "signal.csv", "spectrum.csv"};
  return summary;
}

}  // namespace millsound::acoustics
