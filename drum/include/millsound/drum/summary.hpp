#pragma once
// The result of a run as a typed struct: what millsound::run writes as summary.json (to_json) and what the study
// and the CLI read back from it (from_json), so no reader goes by string keys: RunSummary for a drum run,
// SingleContactSummary for the single-contact scenes (plate_impact, sphere_collision).
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/pipeline.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/drum/single_contact.hpp"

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

/// A bed read from a file instead of a fill (drum.initial_state; summary.json bed.method = "import").
struct ImportedBed {
  std::string file;                  ///< drum.initial_state, as resolved
  std::string format;                ///< bed_io.hpp bed_format_name, e.g. "LAMMPS data file"
  bool velocities = false;           ///< the file gave the balls' velocities
  bool angular_velocities = false;   ///< ... and their angular velocities
  double start_time_s = 0.0;         ///< the engine clock the run starts at (a .msbed continues its own)
  double max_overlap_ratio = 0.0;    ///< largest overlap / radius of the bed as read (bed_io.hpp BedFit)
};

/// Where the run's bed came from (summary.json `bed`, checkpoint state.json `origin`): the fill (drum.fill) or
/// an imported file, and the settled bed's axial layering (bed.hpp axial_layering). A record written before
/// either is known (a checkpoint from before imported beds) is empty and reads and writes as null.
struct BedOrigin {
  std::optional<FillMethod> fill;          ///< method = to_string(fill); unset for an imported bed
  std::optional<ImportedBed> imported;     ///< method = "import"
  std::optional<double> axial_layering;    ///< of the settled bed; unset until settling ends
  bool empty() const { return !fill && !imported && !axial_layering; }
};
/// {method, [file, format, velocities, angular_velocities, start_time_s, max_overlap_ratio], [axial_layering]}; null when empty.
void to_json(nlohmann::json& j, const BedOrigin& b);
/// Reads to_json's record (null = empty); throws SummaryError on an unknown method or a record that is no object.
void from_json(const nlohmann::json& j, BedOrigin& b);

/// Monitor means over a window of rotation time (summary.json `window`; monitors.hpp window_means): the
/// samples whose rotation time lies in (from_rotation_s, to_rotation_s]. The means are 0, and not written,
/// when the window holds no sample.
struct WindowMeans {
  double from_rotation_s = 0.0, to_rotation_s = 0.0;
  std::uint64_t samples = 0;
  double power_W = 0.0, torque_N_m = 0.0;
  double ke_translational_per_ball_J = 0.0, ke_rotational_per_ball_J = 0.0;
  double shell_contacts = 0.0;         ///< balls touching the shell, mean
  double shell_slip_speed_mps = 0.0;   ///< their mean speed relative to the shell surface
};
void to_json(nlohmann::json& j, const WindowMeans& w);
void from_json(const nlohmann::json& j, WindowMeans& w);

/// The airborne balls of RunSummary::airborne_fraction (the cataracting curtain; drum/src/bed.cpp airborne_fraction):
/// at most kAirborneMaxNeighbours other ball centres within kAirborneNeighbourRadius d_max, and off the shell.
inline constexpr double kAirborneNeighbourRadius = 1.5;  // neighbour sphere radius, in d_max
inline constexpr int kAirborneMaxNeighbours = 2;          // at most this many neighbours = airborne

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
  /// Where the bed came from; unset in older summaries (and for an empty record).
  std::optional<BedOrigin> bed;
  /// Monitor means over output.means_window_s of rotation time (monitors.hpp window_means); unset in older summaries.
  std::optional<WindowMeans> window;
  double record_start_s = 0.0, record_s = 0.0;
  /// Drum angle at t = 0 the AE used (acoustics::drum_angle0); absent in summaries written before it.
  std::optional<double> record_angle0_rad;
  bool impacts_enabled = true;
  double min_normal_velocity_mps = 0.0;
  ImpactStatistics statistics;
  std::vector<EnergyQuantile> energy_distribution, energy_distribution_all;  ///< counted impacts, all onsets
  std::string variant;
  double bytes_per_particle = 0.0;
  /// The resolved scene that ran (summary.json `scene`, scene_to_json; read back by scene_record_from_json);
  /// unset in summaries written before it.
  std::optional<Scene> scene;
  /// The acoustics module's own report of the synthesis (acoustics::synthesise_to_directory), when it ran.
  std::optional<acoustics::SynthesisSummary> acoustics;
  /// The AE peaks of a summary written before the synthesis report (its top-level `peaks`, or an `acoustics`
  /// record holding nothing but `peaks`); empty otherwise. to_json writes them as {"acoustics": {"peaks": ...}}.
  std::vector<acoustics::ChannelPeaks> peaks_without_report;
};

/// Writes every field under its summary.json key (the statistics at top level, steady as {mode, reached_after_s}).
void to_json(nlohmann::json& j, const RunSummary& s);

/// Reads a drum run's summary. Required: rpm, fill_level, particles, impacts, e80_J, power_W, froude (throws
/// SummaryError "summary has no numeric '<key>' ..."); every other key may be absent (a summary written before
/// it): fill_level_requested defaults to fill_level, onsets to impacts, e80_all_J to e80_J, impacts_per_s to
/// impacts / record_s, the flow measures, scene and acoustics stay unset, the rest 0 or empty. A scene or an
/// acoustics report that does not read (scene_record_from_json, acoustics' from_json) throws SummaryError naming it.
void from_json(const nlohmann::json& j, RunSummary& s);

/// Whether j is a finished drum run's summary as the sweep counts one: an object with e80_J (written by every
/// drum run since the first; a summary is written last, atomically).
bool is_finished_run_summary(const nlohmann::json& j);

/// The summary without the keys that measure the machine rather than the physics (wall times, rates, thread
/// count, the AE's wall times and file list, the engine's memory per ball, which depends on how its arrays grew),
/// at any depth: summaries of the same condition then compare equal.
nlohmann::json strip_timing(nlohmann::json summary);

/// The scene kind a summary.json names (`kind`; drum when absent, as in summaries written before it). Throws
/// SummaryError when `kind` names no scene kind.
SceneKind summary_kind(const nlohmann::json& summary);

/// from_json for a summary whose recording is read back (impacts.csv, monitors.csv: `millsound windows`): a
/// drum run's, with its scene, particles, dt_s, record_start_s and record_s. Throws SummaryError saying which
/// is missing.
RunSummary recording_summary_from_json(const nlohmann::json& summary);

/// scene.seed of the summary's resolved scene (RunSummary::scene); -1 when the summary has no scene.
std::int64_t scene_seed(const RunSummary& summary);
/// drum.diameter_m of the summary's resolved scene; 0 when the summary has no scene.
double scene_drum_diameter_m(const RunSummary& summary);
/// The summary's resolved scene as scene_to_json writes it, without the given "table.key" entries (e.g.
/// "scene.seed", "drum.rpm"; absent ones skipped): compared for equality, what two runs share apart from those
/// keys (a key an older summary lacks has its default). An object always (empty when the summary has no scene).
nlohmann::json scene_record_without(const RunSummary& summary, const std::vector<std::string>& dotted_keys);

/// summary.json `contact` of a single-contact scene: the measured contact (every SingleContactResult field but dt_s,
/// steps and simulated_s, which SingleContactSummary writes at its top level), with Hertz and the law beside it as
/// `hertz` and `law`. A NaN (tangential_restitution of a head-on impact) is written as null and read back as NaN.
void to_json(nlohmann::json& j, const SingleContactResult& r);
void from_json(const nlohmann::json& j, SingleContactResult& r);

/// summary.json of a single-contact scene (plate_impact, sphere_collision; drum/src/plate.cpp): the measured contact,
/// the run's bookkeeping, and for the plate the recorded impact and its AE. to_json writes the contact's headline
/// numbers at the top level too (impact_speed_mps, peak_force_N, contact_duration_s, restitution, hertz,
/// steps_per_contact) and its one phase ("impact"); from_json reads them from `contact`.
struct SingleContactSummary {
  std::string name;
  SceneKind kind = SceneKind::plate_impact;
  int particles = 1;                   ///< balls: 1 on the plate, 2 colliding
  double wall_s = 0.0, particle_steps_per_s = 0.0;
  int threads = 0;
  std::uint64_t impacts = 0;           ///< impact rows recorded (the plate's impacts.csv; 0 for a collision)
  double energy_J = 0.0;               ///< E of the recorded impact, else ½ m* v_n² at touch
  SingleContactResult contact;         ///< dt_s, steps, simulated_s at the top level of summary.json, the rest under `contact`
  std::optional<Scene> scene;          ///< the resolved scene that ran (scene_to_json; read by scene_record_from_json)
  /// The acoustics module's own report of the plate's synthesis (acoustics::synthesise_to_directory), when it ran.
  std::optional<acoustics::SynthesisSummary> acoustics;
};
void to_json(nlohmann::json& j, const SingleContactSummary& s);
/// Reads a single-contact summary. Required: kind (a single-contact one), dt_s, steps, simulated_s, contact (throws
/// SummaryError naming the key); the rest may be absent.
void from_json(const nlohmann::json& j, SingleContactSummary& s);

/// The AE peaks per sensor: the acoustics report's, else peaks_without_report (sensors without a name there are
/// s0, s1, ...); empty when the run made no sound.
std::vector<SensorPeaks> sensor_peaks(const RunSummary& summary);

}  // namespace millsound::drum
