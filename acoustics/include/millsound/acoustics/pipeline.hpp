#pragma once
// The acoustics facade: impact list + config -> signal, spectrum, peaks, files and a JSON summary.
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/impacts.hpp"
#include "millsound/acoustics/signal.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {

/// Everything one synthesis produces.
struct AcousticsResult {
  Signal signal;
  Spectrum spectrum;
  std::vector<ChannelPeaks> peaks;
  SourceTerms sources;   // impact counts (the per-pair amplitudes are released to save memory)
  double synthesis_s = 0.0;  // wall time of synthesis alone [s]
  double spectrum_s = 0.0;   // wall time of the spectrum and peaks [s]
};

/// Validates config, synthesises with config.method, computes the spectrum and peaks.
AcousticsResult analyse_impacts(const ImpactList& impacts, const AcousticsConfig& config);

/// Summary object: {method, impacts, impacts_in_list, pairs_skipped_far, samples, sample_rate_hz, start_s,
/// duration_s, sensors, sensor_names, synthesis_s, spectrum_s, peaks: [{sensor, modes: [{f_hz, amplitude_pa}],
/// top: [...]}]} (plus direct_window_s for `direct`, response_path for `response`).
nlohmann::json summarise(const AcousticsResult& result, const AcousticsConfig& config);

/// analyse_impacts + writes out_dir/signal.wav, signal.csv, spectrum.csv (created together, atomically; on
/// error none is left behind; out_dir is created if missing) and returns summarise() with `files` added.
nlohmann::json synthesise_to_directory(const ImpactList& impacts, const AcousticsConfig& config,
                                       const std::filesystem::path& out_dir);

}  // namespace millsound::acoustics
