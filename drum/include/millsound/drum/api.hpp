#pragma once
// The small public API of millsound: run a scene, synthesise the AE of an impact list. The CLI is a thin
// layer over exactly these functions, and so are the tests and any embedding program.
//
//   auto scene = millsound::drum::load_scene("drum/scenes/quick.toml", {{"drum.rpm", "60"}});
//   nlohmann::json summary = millsound::run(scene, {.out_dir = "out"});
//   double e80 = summary["e80_J"];
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/impacts.hpp"
#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/scene.hpp"

namespace millsound {

/// Progress of a run, reported about ten times per second of wall time.
/// The stage of a run a progress report is from: the fill (drum.fill = compact) or the pour (= pour), the
/// settling, the rotation to steady state, the recording, and the last report when it is done.
enum class RunPhase { fill, pour, settle, rotate, record, done };
/// "fill", "pour", "settle", "rotate", "record", "done" (what the progress lines print).
const char* to_string(RunPhase phase);

struct Progress {
  RunPhase phase = RunPhase::fill;
  double simulated_s = 0.0;     ///< simulated time so far
  double target_s = 0.0;        ///< estimated simulated time at the end (grows for auto steady state)
  double wall_s = 0.0;
  double particle_steps_per_s = 0.0;
};

struct RunOptions {
  std::filesystem::path out_dir;     ///< results go here; created atomically at the end (must not exist, or be empty)
  int threads = 0;                   ///< TBB threads; 0 = all cores
  bool progress_bar = false;         ///< draw a progress bar on stderr
  const std::atomic<bool>* stop = nullptr;     ///< when it becomes true: checkpoint into out_dir, throw Interrupted
  std::function<void(const Progress&)> on_progress;  ///< optional observer (called from the run's thread)
  std::uint64_t checkpoint_at_step = 0;  ///< > 0: checkpoint and stop (Interrupted) once this step is done (batch time limits, tests)
};

/// A run stopped by RunOptions::stop; the checkpoint in `dir` continues with resume().
class Interrupted : public std::runtime_error {
 public:
  Interrupted(const std::filesystem::path& dir, double simulated_s);
  std::filesystem::path dir;
};

/// A numerical failure (blow-up, no steady state): step, particle and quantity are in the message. The mill's
/// API reports the engine's guards (kernels::NumericalError) as this, so its callers never need the kernels.
class NumericalFailure : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace drum {
/// The stop flag was raised during the fill. The fill is not checkpointed (it is a few seconds of wall time),
/// so the run ends at once with nothing written; running the same command again repeats it exactly.
class FillStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
}  // namespace drum

/// Throws drum::SceneError for what run(scene) of a drum scene would refuse at its start, before a step: the given
/// bed (drum.initial_state) read and checked against the scene and put into its engine, or the fill: room on the
/// fill lattice for the balls and, for drum.fill = "pour", the seeded random insertion as the run will do it
/// (it can jam). Writes nothing. A sweep checks every condition with it before the first one runs.
void check_start(const drum::Scene& scene);

/// Runs a scene end to end (fill, settle, rotate to steady state, record; or the plate impact) and writes
/// summary.json, impacts.csv, monitors.csv, snapshots and AE outputs into options.out_dir. Returns the summary.
nlohmann::json run(const drum::Scene& scene, const RunOptions& options);

/// Continues the interrupted run whose checkpoint is in options.out_dir; the result is identical to an
/// uninterrupted run of the same scene.
nlohmann::json resume(const RunOptions& options);

/// A drum run stopped at the end of its settle phase (the fill, then time.settle_s in the still drum): the bed
/// the rotation starts from, shared by runs whose scenes differ only in keys that act after the settle
/// (settle_independent_keys()), e.g. the speeds of one fill level in a sweep. Opaque: the engine state and the
/// driver's state as millsound::run had them, so a run from it is bitwise the run that filled its own bed.
struct SettledBed {
  nlohmann::json scene_key;    ///< scene_to_json of the scene that made it, without the settle-independent keys
  std::string engine_state;    ///< kernels::Engine::save at the end of the settle
  nlohmann::json driver_state; ///< the run driver's state then (fill statistics, settle monitors, wall times)
};

/// Scene keys ("section.key") that act only after the settle phase: drum.rpm, drum.ramp_s, time.steady,
/// time.steady_s, time.record_s, time.steady_window_s, time.steady_tolerance, time.max_s, scene.name and the
/// impacts, acoustics and output.beds / snapshots / means_window_s settings. Two scenes equal but for these fill and
/// settle the same bed bitwise.
const std::vector<std::string>& settle_independent_keys();

/// The scene as settle() and run(scene, options, bed) compare it: scene_to_json without settle_independent_keys().
nlohmann::json settle_key(const drum::Scene& scene);

/// Fills and settles a drum scene (as millsound::run does) and stops at the end of the settle; writes nothing.
/// options.stop: throws drum::FillStopped (nothing to resume; settle again). A scene with output.vtk_every > 0 or
/// drum.initial_state is refused (std::invalid_argument): its settle writes files or imports them.
SettledBed settle(const drum::Scene& scene, const RunOptions& options);

/// millsound::run from a settled bed: the same outputs, bitwise (wall times apart), as run(scene, options),
/// with the same refusals (drum::SceneError: outputs the disk cannot hold). The bed's fill and settle wall times
/// are reported as this run's when charge_settle_wall, else as 0 (a sweep charges them to the condition that
/// made a shared bed and zero to the others). Throws std::invalid_argument when the bed was settled for a scene
/// that differs in a key other than settle_independent_keys() (naming that key).
nlohmann::json run(const drum::Scene& scene, const RunOptions& options, const SettledBed& bed, bool charge_settle_wall = true);

/// The acoustics module's configuration for a scene (modes, sensors, geometry, materials, method).
acoustics::AcousticsConfig acoustics_config(const drum::Scene& scene, double omega_rad_s = 0.0,
                                            double drum_angle0_rad = 0.0);

/// The impact Table 1 is calibrated for (paper 2.2: 12.7 mm, 7800 kg/m³ ball at 1.2 m/s on a flat plate) with the
/// scene's ball and wall moduli, and its peak normal force under the scene's contact law (damping included),
/// integrated by kernels::normal_impact: a simulated reference impact then gives scale 1, i.e. Table 1.
acoustics::ReferenceImpact reference_impact(const drum::Scene& scene);

/// Signal window of synthesise(): NaN = from the first used impact / to the last one + the ring-out.
struct SynthesisWindow {
  double start_s = std::numeric_limits<double>::quiet_NaN();
  double end_s = std::numeric_limits<double>::quiet_NaN();
};

/// Synthesises the AE of an impact list with a scene's acoustics into out_dir (signal, spectrum, summary.json: the
/// acoustics summary with the scene) and returns the acoustics summary. Lab-mounted sensors of a drum scene see the drum turn at drum.rpm; its
/// angle at t = 0 comes from the list's own lab (x_m, y_m) and drum-frame (theta_rad) angles, so a run's
/// impacts.csv over the run's window (summary record_start_s, + record_s) gives back the run's signal.
acoustics::SynthesisSummary synthesise(const acoustics::ImpactList& impacts, const drum::Scene& scene,
                                       const std::filesystem::path& out_dir, const SynthesisWindow& window = {});

}  // namespace millsound
