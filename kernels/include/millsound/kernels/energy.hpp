#pragma once
// Mechanical energy of an engine state and the energy-growth run-time guard for scenes that cannot gain
// energy (the engine's own guards, engine.hpp, cover overlap, NaN/Inf and escapes).
#include "millsound/kernels/engine.hpp"

namespace millsound::kernels {

/// Total mechanical energy [J]: translational + rotational kinetic, gravitational potential −Σ m g·x, and
/// the Hertz elastic energy (8/15) E* √R* δ^{5/2} of every pair, shell and plane contact (∫F_n dδ of Eq. 4).
/// Tangential springs and lifter contacts are not counted (both small against the guard's tolerance).
double mechanical_energy(const Engine& engine);

/// Run-time guard for a scene that cannot gain energy (still shell, resting planes): stops the run when the
/// mechanical energy rises above its value at construction by more than the tolerance.
class EnergyGrowthGuard {
 public:
  /// Records the starting energy. Throws std::invalid_argument if a wall is driven (shell turning, plane
  /// moving), since such a scene may gain energy legitimately.
  EnergyGrowthGuard(const Engine& engine, double relative_tolerance, double absolute_tolerance_j = 0.0);
  /// Throws NumericalError naming the step, the particle with the largest kinetic energy, the
  /// quantity ("mechanical energy growth, J") and the fix (a smaller dt) when the energy grew too much.
  void check(const Engine& engine) const;
  double initial_energy_j() const { return initial_j_; }

 private:
  double initial_j_ = 0.0, relative_ = 0.0, absolute_j_ = 0.0;
};

}  // namespace millsound::kernels
