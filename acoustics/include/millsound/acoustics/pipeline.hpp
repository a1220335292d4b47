#pragma once
// The acoustics facade: impact list + config -> signal, spectrum, peaks, files and a JSON summary.
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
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

/// The report of one synthesis, typed: what a run's summary.json holds as `acoustics` and `millsound synth`
/// writes as its summary.json (to_json), and what a reader gets back (from_json).
struct SynthesisSummary {
  SynthesisMethod method = SynthesisMethod::modal;
  std::size_t impacts = 0;             ///< impacts used (SourceTerms::impacts_used)
  std::size_t impacts_in_list = 0;
  std::size_t pairs_skipped_far = 0;   ///< (impact, sensor) pairs below AcousticsConfig::delta_threshold
  std::size_t samples = 0;
  double sample_rate_hz = 0.0, start_s = 0.0;
  double duration_s = 0.0;             ///< samples / sample_rate_hz
  std::vector<std::string> sensor_names;  ///< `sensors` is their count
  AmplitudeLaw amplitude_law = AmplitudeLaw::peak_force;
  SpectrumWindow spectrum_window = SpectrumWindow::rect;
  int welch_segments = 1;
  double spectrum_df_hz = 0.0;
  double synthesis_s = 0.0, spectrum_s = 0.0;  ///< wall times
  std::vector<ChannelPeaks> peaks;     ///< per sensor: P_1..P_m and the top-k maxima
  std::optional<double> direct_window_s;     ///< method direct only (infinite: written as "inf")
  std::optional<std::string> response_path;  ///< method response only
  std::vector<std::string> files;      ///< what synthesise_to_directory wrote (none: no `files` key)
};
/// {method, impacts, impacts_in_list, pairs_skipped_far, samples, sample_rate_hz, start_s, duration_s, sensors,
/// sensor_names, amplitude_law, spectrum_window, welch_segments, spectrum_df_hz, synthesis_s, spectrum_s, peaks:
/// [{sensor, modes: [{f_hz, amplitude_pa}], top: [...]}], [direct_window_s], [response_path], [files]}.
void to_json(nlohmann::json& j, const SynthesisSummary& s);
/// Reads to_json's record; throws std::invalid_argument naming a missing or malformed key.
void from_json(const nlohmann::json& j, SynthesisSummary& s);

/// The summary of a synthesis with its configuration (no files).
SynthesisSummary summarise(const AcousticsResult& result, const AcousticsConfig& config);

/// analyse_impacts + writes out_dir/signal.wav, signal.csv, spectrum.csv (created together, atomically; on
/// error none is left behind; out_dir is created if missing) and returns summarise() with `files`.
SynthesisSummary synthesise_to_directory(const ImpactList& impacts, const AcousticsConfig& config,
                                         const std::filesystem::path& out_dir);

}  // namespace millsound::acoustics
