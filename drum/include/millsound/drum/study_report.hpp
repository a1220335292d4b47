#pragma once
// Analysis of a finished sweep (paper sections 3.1-4) and its report: E80 per condition (Fig. 3b), impact
// energy distributions (Fig. 3a), flow regime and power draw per condition, the Eq. 6 fit E80 = sum w_i P_i
// (through acoustics/regression.hpp), and `millsound report` / `millsound predict`.
//
// Flow regime (classify_regime): named from what the recording window measured, in the order of Mellmann,
// "The transverse motion of solids in rotating cylinders - forms of motion and transition behavior", Powder
// Technol. 118 (2001) 251-270 (slipping, cascading and cataracting forms of motion):
//   slipping     the wall layer (balls within 1.5 d of the shell) turns at less than kSlipShellLayerRatio of
//                the shell speed: the smooth shell slides under the bed (Mellmann's sliding/surging);
//   centrifuging at least kCentrifugingCorotatingFraction of the balls turn with the shell (> Omega/2);
//   cataracting  at least kCataractingAirborneFraction of the balls are in flight above the bed
//                (drum::airborne_fraction: the curtain thrown off the shoulder);
//   rolling / cascading  the rest, split at Mellmann's Froude boundary (Table 1, the middle of his overlap,
//                Fr_bed = 10^-2.5) on the wall layer's Froude number Fr_bed = (r Omega)^2 R / g, r = the
//                wall-layer rotation ratio.
// The bed's mean rotation (angular momentum / moment of inertia) is reported but does not decide: in a
// cascading bed the layer running down the surface pulls it to 0.35-0.47 Omega although nothing slips.
// The airborne threshold was set against snapshots of the paper sweep (drum/report/paper_sweep): the curtain
// visible at FL 0.5 from 60 rpm is 1.2-2.5 % of the balls in single snapshots, the cascading S flows below
// it 0.1-0.6 %. Summaries without these measurements (written before them) fall back to Mellmann's Froude
// ranges on Fr_bed: cascading < 0.1 <= cataracting < 1 <= centrifuging.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/regression.hpp"
#include "millsound/acoustics/spectrum.hpp"

namespace millsound::study {

/// Thresholds of classify_regime (see the header comment).
inline constexpr double kSlipShellLayerRatio = 0.5;              // wall-layer / shell angular velocity
inline constexpr double kCentrifugingCorotatingFraction = 0.9;   // balls turning faster than Omega/2
inline constexpr double kCataractingAirborneFraction = 0.01;     // balls in flight above the bed
/// Mellmann (2001) regime boundaries in Froude number (see the header comment for the overlap rule).
inline constexpr double kFroudeRollingCascading = 3.1622776601683794e-3;  // 10^-2.5, middle of 1e-3..1e-2
inline constexpr double kFroudeCascadingCataracting = 0.1;
inline constexpr double kFroudeCataractingCentrifuging = 1.0;

/// Recording-window means a run summary reports on the flow (absent in summaries written before them).
struct FlowMeasures {
  std::optional<double> shell_layer_rotation_ratio;  ///< wall layer's angular velocity / Omega
  std::optional<double> corotating_fraction;         ///< balls turning faster than Omega/2
  std::optional<double> airborne_fraction;           ///< balls in flight above the bed
  std::optional<double> bed_rotation_ratio;          ///< bed angular momentum / (moment of inertia Omega); reported only
  std::optional<double> surface_angle_deg;           ///< dynamic angle of repose; reported only
};

/// The flow regime of one condition.
struct FlowRegime {
  double froude = 0.0;                       ///< shell: Omega^2 R / g
  double critical_speed_fraction = 0.0;      ///< Omega / Omega_c = sqrt(Fr)
  FlowMeasures measures;                     ///< what decided it
  double froude_bed = 0.0;                   ///< r^2 Fr with r the wall-layer ratio (= Fr when not measured)
  std::string name;                          ///< slipping | rolling | cascading | cataracting | centrifuging
  std::string reason;                        ///< the test that named it, e.g. "wall layer 0.36 < 0.5"
};

/// Regime from the shell's Froude number and the measured flow (rules and thresholds above).
FlowRegime classify_regime(double froude, const FlowMeasures& measures);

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

/// Pixel size of every PNG figure the report makes.
inline constexpr std::uint32_t kFigureWidthPx = 960;
inline constexpr std::uint32_t kFigureHeightPx = 720;

struct PngSize {
  std::uint32_t width = 0, height = 0;
};
/// Width and height from a PNG's IHDR chunk; nullopt when the file is missing or not a PNG.
std::optional<PngSize> png_size(const std::filesystem::path& file);

struct ReportOptions {
  std::filesystem::path python = "/usr/bin/python3";  ///< Debian's interpreter (python3-matplotlib, python3-numpy)
  std::filesystem::path script;        ///< plot_report.py (installed in <prefix>/share/millsound/report/); empty = no figures
  bool intercept = false;              ///< also fit E80 = sum w_i P_i + c
  std::optional<std::size_t> sensor;   ///< overrides the sweep file's [report] sensor
  std::vector<std::size_t> peaks;      ///< overrides the sweep file's [report] peaks when non-empty
  std::string featured;                ///< overrides the sweep file's [report] featured when non-empty
};

struct ReportResult {
  std::size_t conditions = 0;                   ///< finished conditions merged
  std::vector<std::string> missing;             ///< conditions of sweep.json without a result
  std::vector<std::string> failed;              ///< conditions with a DIR/<name>.error.txt
  std::filesystem::path markdown, json;
  std::vector<std::filesystem::path> figures;   ///< PNG files, each checked for size
  std::vector<std::string> warnings;
};

/// Merges every finished condition under dir (any shards), writes dir/report/data/*.csv (the numbers each
/// figure shows), dir/report.json (table + fits), dir/eq6_fit.json (primary fit for `predict`),
/// dir/report.md, and runs the plotting script; checks every PNG it lists exists at kFigureWidthPx x
/// kFigureHeightPx. Throws when no condition has finished, when options.script is set but options.python
/// is not an executable (before anything is written), or when the plotting fails (data files stay).
ReportResult write_report(const std::filesystem::path& dir, const ReportOptions& options);

}  // namespace millsound::study
