#pragma once
// The run driver's state and its checkpoint files (private to drum/src): what a checkpoint holds besides the
// engine, and the files engine.bin, state.json, scene.toml with manifest.json (sizes and FNV-1a checksums,
// written last) that `millsound run --resume` verifies before it writes anything.
#include <array>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "impact_recorder.hpp"
#include "millsound/drum/monitors.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

enum Phase : int { kSettle = 0, kRotate = 1, kRecord = 2, kDone = 3 };
const char* const kPhaseNames[] = {"settle", "rotate", "record", "done"};

/// Everything besides the engine that a checkpoint must restore for a bitwise identical continuation.
struct DriverState {
  int phase = kSettle;
  std::uint64_t phase_steps[3] = {0, 0, 0};
  double phase_wall_s[3] = {0.0, 0.0, 0.0};
  double fill_wall_s = 0.0;
  std::uint64_t fill_steps = 0;            // steps of the frictionless compaction (its own engine)
  double fill_level_compacted = 0.0;       // FL measured at the end of the compaction (after the surplus is removed)
  double fill_solid_fraction_compacted = 0.0;  // interior solid fraction of the compacted bed, sets the count
  std::int64_t particles_inserted = 0;     // the surplus inserted before the count is known
  double fill_solid_fraction = 0.0;        // bulk solid fraction of the settled bed's interior
  double fill_level_envelope = 0.0;        // area under the settled bed's ball-top profile / πR²
  std::int64_t particles = 0;
  double fill_level = 0.0;                 // achieved, measured after settling
  std::uint64_t rotate_steps_target = 0;   // fixed steady state: steps of rotation before recording
  // auto steady state: window means of KE and power
  double win_ke = 0.0, win_power = 0.0;
  double win_ke_sq = 0.0, win_power_sq = 0.0;  // sums of squares: the fluctuation within a window
  double prev_ke_sd = 0.0, prev_power_sd = 0.0;
  std::uint64_t win_samples = 0;
  std::uint64_t win_start_step = 0;
  double prev_ke = 0.0, prev_power = 0.0;
  bool have_prev = false;
  double steady_at_s = 0.0;                // rotation time when the steady state was declared
  double record_start_s = 0.0;
  double record_angle0_rad = 0.0;          // drum angle at t = 0 extrapolated from the recording start
  // recording-window means
  double rec_ke = 0.0, rec_torque = 0.0, rec_power = 0.0, rec_bed_omega = 0.0, rec_shell_omega = 0.0;
  double rec_surface_angle = 0.0, rec_corotating = 0.0;  // free-surface angle (rad), co-rotating fraction
  double rec_airborne = 0.0;                              // fraction of balls in flight above the bed
  double rec_axial = 0.0;                                 // axial share of the translational motion (3D flow)
  std::uint64_t rec_samples = 0;
  std::vector<MonitorSample> monitors;
  BedOrigin origin;                        // where the bed came from: the fill method, or the imported file

  nlohmann::json to_json() const;
  void from_json(const nlohmann::json& j);
};

/// FNV-1a 64-bit hash as 16 hex digits: detects a damaged checkpoint file (not a cryptographic guarantee).
std::string fnv1a64_hex(std::string_view data);

/// The checkpoint's files (name -> contents), verified against manifest.json (present, sizes, checksums);
/// throws SceneError naming the file and what is wrong.
std::map<std::string, std::string> read_checkpoint(const std::filesystem::path& checkpoint_dir);

/// Writes the files into checkpoint_dir (created), then manifest.json with their sizes and checksums.
void write_checkpoint(const std::filesystem::path& checkpoint_dir, const std::map<std::string, std::string>& files);

/// The files of a checkpoint of a running driver: engine.bin (Engine::save), state.json (the driver state,
/// the engine's event setting and the recorder's impacts) and scene.toml (the resolved scene).
std::map<std::string, std::string> checkpoint_files(const Scene& scene, const DriverState& state, const kernels::Engine& engine,
                                                    const ImpactRecorder* recorder);

/// What a checkpoint restores for a bitwise identical continuation: the driver state, the engine (with the
/// checkpoint's event setting) and, in the recording phase, the recorder.
struct RestoredRun {
  DriverState state;
  std::optional<kernels::Engine> engine;
  std::optional<ImpactRecorder> recorder;
};
/// Restores from files verified by read_checkpoint; throws SceneError naming the damaged or inconsistent file.
RestoredRun restore_checkpoint(const Scene& scene, const std::filesystem::path& checkpoint_dir,
                               const std::map<std::string, std::string>& files);

}  // namespace millsound::drum
