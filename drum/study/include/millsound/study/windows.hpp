#pragma once
// The spread of a run's answers over time (issue 12 point 3): `millsound windows RUN_DIR` cuts a finished drum
// run's recording into consecutive windows of rotation time and gives, per window, what the summary gives for
// the whole record — counted impacts per second, E50 and E80 (drum/impacts.hpp: counted impacts, the same
// quantile), mean power draw and kinetic energy per ball (monitors.csv), and the six AE peaks per sensor,
// synthesised through the acoustics library with exactly the run's acoustics settings — then the mean, sd,
// CV and n of each over the windows.
//
// Clocks: the drum clock (impacts.csv, monitors.csv, summary record_start_s) starts at 0 when the fill ends;
// rotation starts when the settle phase ends (summary phases[settle].simulated_s). Windows are given in
// rotation time; only the recording window holds impacts, so windows must lie inside it.
// Membership: an impact belongs to the window [a, b) of its onset time (the last window also takes t = b); a
// monitors.csv sample at the end of a DEM step belongs to the window holding that step, boundaries rounded
// to whole steps — so one window over the whole record holds exactly the samples the summary averaged.
// Ring-in: by default each window's AE also hears the ring-down of impacts before it (as a recording cut from
// a longer one would), back to where the slowest mode has decayed by 1e-12; the run's own record has no
// impacts before it, so a window over the whole record reproduces the summary's peaks exactly.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "millsound/acoustics/impacts.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/study/spread.hpp"

namespace millsound::study {

/// Bad input to the window analysis: not a finished drum run, missing files, windows that do not fit the
/// record (the message says what and how to fix it; the CLI exits 2).
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// One monitors.csv row (the drum clock).
struct MonitorSample {
  double t_s = 0.0;
  double kinetic_energy_J = 0.0;  ///< translational + rotational, whole bed
  double power_W = 0.0;           ///< drawn by the drive, −T Ω
};

/// A finished drum run read back from its directory.
struct RunRecording {
  std::filesystem::path dir;
  drum::Scene scene;                 ///< summary.json "scene" (the run's resolved scene)
  std::int64_t particles = 0;
  double dt_s = 0.0;
  double rotation_start_s = 0.0;     ///< drum clock at the end of the settle phase
  double record_start_s = 0.0, record_end_s = 0.0;  ///< drum clock
  double record_s = 0.0;
  double omega_rad_s = 0.0;          ///< drum.rpm as rad/s (constant over the record)
  double drum_angle0_rad = 0.0;      ///< the AE's drum angle at t = 0 (summary record_angle0_rad, else from the impacts)
  acoustics::ImpactList impacts;     ///< impacts.csv: every onset of the record
  std::vector<MonitorSample> monitors;  ///< monitors.csv, every phase
};

/// Reads RUN_DIR/summary.json, impacts.csv and monitors.csv; throws RecordingError naming the file and the fix.
RunRecording load_recording(const std::filesystem::path& run_dir);

struct WindowOptions {
  std::optional<double> window_s;   ///< window length; default the run's record_s
  std::optional<double> from_s;     ///< rotation time of the first window's start; default the record start
  std::optional<double> to_s;       ///< rotation time the windows end by; default the record end
  bool ring_in = true;              ///< false: each window's AE from its own impacts only
};

/// What one window measures (the summary's quantities over [from_s, to_s) of rotation time).
struct WindowMeasures {
  double from_s = 0.0, to_s = 0.0;       ///< rotation time
  double start_s = 0.0, end_s = 0.0;     ///< drum clock
  std::int64_t onsets = 0, impacts = 0;  ///< all onsets / counted impacts (v_n >= impacts.min_normal_velocity_mps)
  double impacts_per_s = 0.0;
  double e50_J = 0.0, e80_J = 0.0;       ///< NaN when the window has no counted impact
  double power_W = 0.0, ke_per_ball_J = 0.0;
  std::size_t monitor_samples = 0;
  std::vector<std::vector<acoustics::Peak>> peaks;  ///< [sensor][mode]: P_1..P_m; empty without sensors
};

/// The windows of a run and the spread of each quantity over them.
struct WindowSeries {
  std::filesystem::path run_dir;
  double window_s = 0.0, from_s = 0.0, to_s = 0.0;  ///< rotation time covered: [from_s, to_s)
  double uncovered_s = 0.0;          ///< the end of the requested span shorter than a window (left out)
  double record_from_s = 0.0, record_to_s = 0.0;    ///< the run's record in rotation time
  bool ring_in = true;
  std::vector<std::string> sensors;
  std::vector<WindowMeasures> windows;
  Spread impacts_per_s, e50_J, e80_J, power_W, ke_per_ball_J;
  std::vector<std::vector<Spread>> peaks;  ///< [sensor][mode]
};

/// Cuts the recording into consecutive windows; throws RecordingError for a span outside the record, a
/// window longer than the span, or a window holding no monitors.csv sample.
WindowSeries cut_windows(const RunRecording& run, const WindowOptions& options);

/// The series as CSV: one row per window (window index, rotation and drum-clock bounds, counts, quantities,
/// <sensor>_P<i>_pa), then rows "mean", "sd", "cv" and "n" over the windows (bounds and counts blank; empty
/// cells where a quantity is undefined).
std::string windows_csv(const WindowSeries& series);

}  // namespace millsound::study
