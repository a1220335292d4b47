#pragma once
// Error against run time (issue 6): `millsound convergence SCENE --out DIR` varies the accuracy knobs and
// measures what each costs and what it buys — DEM dt as a fraction of the Rayleigh time against the analytic
// Hertz impact (drum::hertz_impact_convergence) and against the finest drum run, the neighbour skin, the AE
// `direct` window against the exact `modal` synthesis, and the spectrum resolution (Welch FFT length).
#include <filesystem>
#include <string>
#include <vector>

#include "millsound/drum/scene.hpp"

namespace millsound::study {

/// The knobs varied by run_convergence.
struct ConvergenceOptions {
  std::filesystem::path out_dir;                                          ///< must not exist or be empty
  std::vector<double> hertz_dt_fractions{0.02, 0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.5};
  std::vector<double> drum_dt_fractions{0.05, 0.1, 0.15, 0.2, 0.25};    ///< finest = reference
  std::vector<double> skin_factors{0.25, 0.5, 1.0, 2.0, 4.0};           ///< × the scene's time.skin_m
  std::vector<double> direct_windows_s{0.005, 0.01, 0.02, 0.05, 0.1, 0.2};
  std::vector<int> welch_segments{1, 3, 7, 15, 31, 63};                  ///< 1 = full-length FFT (reference)
  int threads = 1;
  bool quiet = true;                                                     ///< false: one stderr line per run
};

/// One measured point of a study: the knob's value, what it changed, the error against the study's reference and
/// what it cost.
struct ConvergenceRow {
  std::string study, knob;
  double value = 0.0;   ///< the knob's value (infinite: ae_direct_window's exact modal reference)
  std::string quantity;
  double error = 0.0;   ///< relative error; NaN = not measured (refused run)
  double wall_s = 0.0;
  std::string note;
};

/// What run_convergence measured (DIR/convergence.json holds it with the scene).
struct ConvergenceResult {
  double rayleigh_time_s = 0.0;  ///< of the scene (drum::rayleigh_time): the dt knobs' unit
  std::vector<ConvergenceRow> rows;
};

/// Runs every study and writes DIR/convergence.csv (study, knob, value, quantity, error, wall_s),
/// DIR/convergence.md (one table per study), DIR/convergence.svg (error vs wall time, log–log, one panel
/// per study), DIR/convergence.json and the drum runs under DIR/runs/. The directory appears atomically.
ConvergenceResult run_convergence(const drum::Scene& scene, const ConvergenceOptions& options);

}  // namespace millsound::study
