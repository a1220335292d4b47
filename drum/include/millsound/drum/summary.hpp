#pragma once
// The result of a drum run as a typed struct: what millsound::run writes as summary.json (to_json) and what the
// study reads back from it (from_json), so no reader goes by string keys. The single-contact scenes
// (plate_impact, sphere_collision) write their own, smaller summary (plate.cpp).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/spectrum.hpp"
#include "millsound/drum/scene.hpp"

namespace millsound::drum {

/// A summary.json that is not a drum run's summary: the message names the missing or malformed key.
class SummaryError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One phase of a run (fill, settle, rotate, record): steps, wall time, simulated time = steps · dt.
struct PhaseSummary {
  std::string name;
  std::uint64_t steps = 0;
  double wall_s = 0.0;
  double simulated_s = 0.0;
  double particle_steps_per_s = 0.0;
};

/// A point of the cumulative impact-energy distribution (paper Fig. 3a): `fraction` of the energies lie below energy_J.
struct EnergyQuantile {
  double energy_J = 0.0;
  double fraction = 0.0;
};

/// Counts, rates and quantiles of the recording window's impacts (impacts.hpp impact_statistics): over the
/// counted impacts (v_n ≥ the threshold) and over all onsets.
struct ImpactStatistics {
  std::uint64_t onsets = 0, impacts = 0;
  double onsets_per_s = 0.0, impacts_per_s = 0.0;
  double e50_J = 0.0, e80_J = 0.0, e50_all_J = 0.0, e80_all_J = 0.0;
  double median_vn_all_mps = 0.0;
};

/// One sensor's AE peaks in the acoustics block of a summary: P_1..P_m at the mode frequencies.
struct SensorPeaks {
  std::string sensor;
  std::vector<acoustics::Peak> modes;
};

/// summary.json of a drum run. Recording-window means are over the monitor samples of the window; times of
/// impacts.csv and monitors.csv start at 0 when the fill ends.
struct RunSummary {
  std::string name;
  SceneKind kind = SceneKind::drum;
  std::int64_t particles = 0;
  // the bed: requested, compacted (the fill), settled (measured after settling)
  double fill_level = 0.0, fill_level_requested = 0.0, fill_level_compacted = 0.0, fill_level_envelope = 0.0;
  double fill_solid_fraction = 0.0, fill_solid_fraction_compacted = 0.0;
  std::int64_t particles_inserted = 0, particles_nominal = 0;
  double rpm = 0.0, dt_s = 0.0;
  // steps, simulated_s, wall_s, particle_steps_per_s: sums over `phases` (fill included)
  std::uint64_t steps = 0;
  double simulated_s = 0.0, wall_s = 0.0, particle_steps_per_s = 0.0;
  double fill_end_s = 0.0;  ///< simulated time of the fill before t = 0 of impacts.csv
  int threads = 0;
  std::vector<PhaseSummary> phases;
  // recording-window means
  double power_W = 0.0, torque_N_m = 0.0, kinetic_energy_J = 0.0;
  double froude = 0.0, critical_speed_fraction = 0.0;  ///< Ω²R/g of the shell, Ω/Ω_c = √Fr
  double bed_angular_velocity_rad_s = 0.0;
  // the flow measures (absent in summaries written before them)
  std::optional<double> bed_rotation_ratio, shell_layer_rotation_ratio, surface_angle_deg, corotating_fraction, airborne_fraction;
  std::optional<double> axial_velocity_fraction;  ///< √(Σv_z²/Σ|v|²) over the recording: 0 in a bed of axial planes
  SteadyMode steady_mode = SteadyMode::automatic;
  double steady_reached_after_s = 0.0;
  /// Where the bed came from (summary.json `bed`): {method: the fill, or "import" with file, format, ...} and the
  /// settled bed's axial_layering (bed.hpp). A provenance record the study passes through; null in older summaries.
  nlohmann::json bed;
  /// Monitor means over output.means_window_s of rotation time (monitors.hpp window_means); null in older summaries.
  nlohmann::json window;
  double record_start_s = 0.0, record_s = 0.0;
  /// Drum angle at t = 0 the AE used (acoustics::drum_angle0); absent in summaries written before it.
  std::optional<double> record_angle0_rad;
  bool impacts_enabled = true;
  double min_normal_velocity_mps = 0.0;
  ImpactStatistics statistics;
  std::vector<EnergyQuantile> energy_distribution, energy_distribution_all;  ///< counted impacts, all onsets
  std::string variant;
  double bytes_per_particle = 0.0;
  nlohmann::json scene;  ///< the resolved scene as scene_to_json writes it
  /// The acoustics module's own report of the synthesis (acoustics::synthesise_to_directory), when it ran.
  std::optional<nlohmann::json> acoustics;
};

/// Writes every field under its summary.json key (the statistics at top level, steady as {mode, reached_after_s}).
void to_json(nlohmann::json& j, const RunSummary& s);

/// Reads a drum run's summary. Required: rpm, fill_level, particles, impacts, e80_J, power_W, froude (throws
/// SummaryError "summary has no numeric '<key>' ..."); every other key may be absent (a summary written before
/// it): fill_level_requested defaults to fill_level, onsets to impacts, e80_all_J to e80_J, impacts_per_s to
/// impacts / record_s, the flow measures and acoustics stay unset, the rest 0 or empty.
void from_json(const nlohmann::json& j, RunSummary& s);

/// The AE peaks per sensor in the summary's acoustics block (from_json moves an old summary's top-level `peaks`
/// there); sensors without a name are s0, s1, ...; empty when the run made no sound.
std::vector<SensorPeaks> sensor_peaks(const RunSummary& summary);

}  // namespace millsound::drum
