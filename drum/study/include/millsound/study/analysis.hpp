#pragma once
// Analysis of a finished sweep (paper sections 3.1-4): each condition's summary read back (E80, power draw,
// flow regime, AE peaks), the Eq. 6 fit E80 = sum w_i P_i over the conditions (through
// acoustics/regression.hpp), its fit file for `millsound predict`, and how the peaks follow E80.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/regression.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/regime.hpp"

namespace millsound::study {

/// How a condition's AE peaks were measured: a recording read by predict_recording() is analysed with
/// exactly these settings (the amplitude of a spectral peak depends on the window, the Welch segments, the band
/// and the record length, README "The spread of an answer").
struct SignalSettings {
  double sample_rate_hz = 0.0;               ///< [Hz]
  std::size_t samples = 0;                   ///< signal length [samples]: a condition's own; a fit's, the median of its conditions
  std::size_t samples_min = 0, samples_max = 0;
  acoustics::SpectrumOptions spectrum;       ///< window, Welch segments, peak band, top-k
  std::vector<double> mode_frequencies_hz;   ///< nominal f_i of every mode: P_i = max within f_i +- band
};

/// One finished condition, read from its summary.json (as a drum::RunSummary).
struct ConditionResult {
  std::string name;
  std::filesystem::path dir;
  double fill_level_requested = 0.0, fill_level = 0.0, rpm = 0.0;
  std::int64_t particles = 0, impacts = 0, onsets = 0;
  double e80_J = 0.0, e50_J = 0.0, e80_all_J = 0.0, power_W = 0.0;
  FlowRegime regime;
  double wall_s = 0.0, simulated_s = 0.0, particle_steps_per_s = 0.0;
  std::int64_t steps = 0;
  std::vector<std::string> sensors;                  ///< sensor names, in summary order
  std::vector<std::vector<acoustics::Peak>> peaks;   ///< per sensor: the mode peaks P_1..P_m
  drum::RunSummary run;                              ///< the whole summary, typed
  std::optional<SignalSettings> signal;              ///< how its peaks were measured (unset: signal_note says why)
  std::string signal_note;
  /// scene keys ("section.key") the sweep's protocol set to start this condition (sweep.json protocol.keys:
  /// chain_protocol_keys() for a chain), not part of what the condition is; empty for an independent sweep
  std::vector<std::string> protocol_keys;
  std::vector<acoustics::Mode> modes;                ///< its scene's AE modes (Eq. 2; empty when signal is unset)
};

/// Reads a run summary (drum::RunSummary's from_json; throws std::runtime_error naming `origin` and the missing key).
ConditionResult condition_from_summary(const nlohmann::json& summary, const std::string& name,
                                       const std::filesystem::path& dir, const std::string& origin);

/// Every finished condition under a sweep directory, in the order of DIR/sweep.json (others after, by name).
/// Throws std::runtime_error naming the file when a condition's summary.json exists but is damaged (not a finished run's).
std::vector<ConditionResult> load_conditions(const std::filesystem::path& dir);

/// Eq. 6 fitted to a set of conditions: which sensor and peaks, and the regression.
struct Eq6Fit {
  std::size_t sensor = 0;
  std::string sensor_name;
  std::vector<std::size_t> peaks;            ///< 1-based P_i used
  std::vector<double> peak_frequencies_hz;   ///< mean frequency of each used peak over the conditions
  std::vector<std::string> conditions;       ///< names of the fitted conditions, in row order
  std::vector<double> e80_J;                 ///< their E80
  acoustics::RegressionResult result;
  std::vector<double> peak_min_pa, peak_max_pa;  ///< range of each used peak over the fitted conditions [Pa]
  /// The settings the peaks were measured with; unset when the conditions lack them (summaries without an
  /// acoustics block or scene) or disagree on them (then signal_note says which), and in fit files written
  /// before they were recorded: such a fit predicts from summaries, not from recordings.
  std::optional<SignalSettings> signal;
  std::string signal_note;
};

/// The design matrix row of a condition: its peaks P_i (Pa) of `sensor` for the 1-based `peaks`.
/// Throws std::runtime_error naming the condition when the sensor or a peak is missing.
std::vector<double> peak_row(const ConditionResult& c, std::size_t sensor, const std::vector<std::size_t>& peaks);

/// Fits Eq. 6 over the conditions (peaks empty = all modes of the sensor).
Eq6Fit fit_eq6(const std::vector<ConditionResult>& conditions, std::size_t sensor, std::vector<std::size_t> peaks,
               const acoustics::FitOptions& options);

/// The fit file `millsound predict` reads: {sensor, sensor_name, peaks, peak_frequencies_hz, conditions,
/// e80_J, fit: acoustics::regression_to_json}.
nlohmann::json eq6_to_json(const Eq6Fit& fit);
/// Reads eq6_to_json output; throws std::invalid_argument naming the bad key.
Eq6Fit eq6_from_json(const nlohmann::json& j);
/// E80 (J) that the fit predicts from a condition's peaks (Eq. 6).
double predict_e80(const Eq6Fit& fit, const ConditionResult& condition);

/// How the peaks of a fit follow E80 and the impact rate (impacts_per_s of each summary) over its conditions:
/// Pearson correlation coefficients, NaN where a quantity does not vary.
struct PeakCorrelations {
  std::vector<std::size_t> peaks;          ///< 1-based P_i, as in the fit
  std::vector<double> with_e80;            ///< r(P_i, E80)
  std::vector<double> with_impact_rate;    ///< r(P_i, impacts per second)
  double e80_with_impact_rate = 0.0;       ///< r(E80, impacts per second)
};
PeakCorrelations peak_correlations(const Eq6Fit& fit, const std::vector<ConditionResult>& conditions);
/// Pearson correlation coefficient of two equally long series; NaN when either has no variance or n < 2.
double pearson(const std::vector<double>& a, const std::vector<double>& b);

}  // namespace millsound::study
