#pragma once
// The dt convergence of the Hertz impact behind `millsound convergence`: paper section 2.2's plate impact (one
// ball of the scene's material hits a plate of the wall material) at a range of time steps. The plate_impact and
// sphere_collision scenes themselves run through millsound::run (summary.hpp SingleContactSummary).
#include <vector>

#include "millsound/drum/scene.hpp"

namespace millsound::drum {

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

}  // namespace millsound::drum
