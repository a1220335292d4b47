#pragma once
// The stable time step of a configuration: one Rayleigh-time bound over the particles AND the walls. The
// engine's default dt and its dt refusal, the reference engine, the energy guard's advice, the drum scene's
// default dt and the convergence study all take it from here, so a soft ball on a stiff wall gets the same
// step on every path.
#include <algorithm>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound::kernels {

/// Rayleigh time of the stiffest contact a ball of radius r makes: the smaller of the Rayleigh times
/// (laws.hpp rayleigh_time) of the particle material(s) and of the wall material (each with its own density),
/// so a soft ball on a stiff wall is bounded by the wall.
inline double contact_rayleigh_time(const EngineConfig& config, double smallest_radius_m) {
  double t = std::min(rayleigh_time(smallest_radius_m, config.particle_material),
                      rayleigh_time(smallest_radius_m, config.wall_material));
  for (const Material& m : config.extra_particle_materials) t = std::min(t, rayleigh_time(smallest_radius_m, m));
  return t;
}

/// The default time step: dt_rayleigh_fraction × contact_rayleigh_time of the smallest ball.
inline double stable_dt(const EngineConfig& config, double smallest_radius_m) {
  return config.dt_rayleigh_fraction * contact_rayleigh_time(config, smallest_radius_m);
}

}  // namespace millsound::kernels
