#pragma once
// The single-contact scenes: paper section 2.2's plate impact (one ball of the scene's material hits a plate of the
// wall material; sensors at distances along the plate reproduce Fig. 1a/1b), at any incident angle and spin, and
// two balls colliding (kind sphere_collision).
#include <filesystem>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/drum/output.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/drum/single_contact.hpp"

namespace millsound::drum {

/// The single-contact run of a plate_impact or sphere_collision scene: materials, gravity and dt of the scene,
/// the plate impact's speed, incident angle (tilted towards +x) and spin, or the collision's two balls.
/// Throws SceneError for a drum scene.
SingleContactSpec single_contact_spec(const Scene& scene);

/// The measured contact with Hertz and the law's finely integrated impact beside it (summary.json "contact").
nlohmann::json single_contact_json(const SingleContactResult& result);

/// Runs a plate_impact or sphere_collision scene into `out` and commits it: summary.json (the measured contact
/// beside the analytic Hertz one, "contact"), and for the plate impacts.csv and the AE outputs; millsound::run
/// calls it for every kind but "drum".
nlohmann::json run_single_contact_scene(const Scene& scene, StagedDirectory& out, int threads);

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
