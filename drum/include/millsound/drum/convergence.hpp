#pragma once
// Error against run time (issue 6): `millsound convergence SCENE --out DIR` varies the accuracy knobs and
// measures what each costs and what it buys — DEM dt as a fraction of the Rayleigh time against the analytic
// Hertz impact and against the finest drum run, the neighbour skin, the AE `direct` window against the exact
// `modal` synthesis, and the spectrum resolution (Welch FFT length). Also the energy-growth run-time guard
// for scenes that cannot gain energy (the engine's own guards cover overlap, NaN/Inf and escapes).
#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/drum/scene.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// Total mechanical energy [J]: translational + rotational kinetic, gravitational potential −Σ m g·x, and
/// the Hertz elastic energy (8/15) E* √R* δ^{5/2} of every pair, shell and plane contact (∫F_n dδ of Eq. 4).
/// Tangential springs and lifter contacts are not counted (both small against the guard's tolerance).
double mechanical_energy(const kernels::Engine& engine);

/// Run-time guard for a scene that cannot gain energy (still shell, resting planes): stops the run when the
/// mechanical energy rises above its value at construction by more than the tolerance.
class EnergyGrowthGuard {
 public:
  /// Records the starting energy. Throws std::invalid_argument if a wall is driven (shell turning, plane
  /// moving), since such a scene may gain energy legitimately.
  EnergyGrowthGuard(const kernels::Engine& engine, double relative_tolerance, double absolute_tolerance_j = 0.0);
  /// Throws kernels::NumericalError naming the step, the particle with the largest kinetic energy, the
  /// quantity ("mechanical energy growth, J") and the fix (a smaller dt) when the energy grew too much.
  void check(const kernels::Engine& engine) const;
  double initial_energy_j() const { return initial_j_; }

 private:
  double initial_j_ = 0.0, relative_ = 0.0, absolute_j_ = 0.0;
};

/// One sphere–plane impact at a dt fraction: relative errors against the analytic Hertz solution (elastic
/// run) and against the requested restitution (damped run with the scene's restitution).
struct HertzImpactPoint {
  double dt_rayleigh_fraction = 0.0;
  double steps_per_contact = 0.0;     ///< analytic contact duration / dt
  double peak_force_error = 0.0;      ///< |F_max − F_Hertz| / F_Hertz
  double duration_error = 0.0;        ///< |t_c − t_Hertz| / t_Hertz (contact measured as steps with F_n > 0)
  double max_overlap_error = 0.0;     ///< |δ_max − δ_Hertz| / δ_Hertz
  double restitution_error = 0.0;     ///< |e − e_requested| / e_requested
  double wall_s = 0.0;                ///< wall time of one (elastic) impact, median of repetitions
};

/// The Hertz impact of the scene's ball on a plate of the scene's wall material at plate.impact_speed_mps,
/// at each dt fraction (the engine's dt limit is raised to the largest fraction so the error is measured).
std::vector<HertzImpactPoint> hertz_impact_convergence(const Scene& scene, const std::vector<double>& fractions);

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

/// Runs every study and writes DIR/convergence.csv (study, knob, value, quantity, error, wall_s),
/// DIR/convergence.md (one table per study), DIR/convergence.svg (error vs wall time, log–log, one panel
/// per study), DIR/convergence.json and the drum runs under DIR/runs/. The directory appears atomically.
nlohmann::json run_convergence(const Scene& scene, const ConvergenceOptions& options);

}  // namespace millsound::drum
