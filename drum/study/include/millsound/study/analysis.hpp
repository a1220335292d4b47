#pragma once
// Analysis of a finished sweep (paper sections 3.1-4): each condition's summary read back (E80, power draw,
// flow regime, AE peaks), the Eq. 6 fit E80 = sum w_i P_i over the conditions (through
// acoustics/regression.hpp), its fit file for `millsound predict`, and how the peaks follow E80.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/regression.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/study/regime.hpp"

namespace millsound::study {

/// One finished condition, read from its summary.json.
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
  nlohmann::json summary;
};

/// Reads a run summary (throws std::runtime_error naming `origin` and the missing key).
ConditionResult condition_from_summary(const nlohmann::json& summary, const std::string& name,
                                       const std::filesystem::path& dir, const std::string& origin);

/// Every finished condition under a sweep directory, in the order of DIR/sweep.json (others after, by name).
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
