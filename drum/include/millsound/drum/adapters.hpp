#pragma once
// The mill's adapters between the scene and the two modules it composes: a scene as the DEM engine's
// configuration (scene -> kernels) and an impact list in the acoustics module's frame (scene -> acoustics).
// The public scene -> acoustics adapters, acoustics_config() and synthesise(), are in api.hpp (defined in
// adapters.cpp beside these).
#include <string>

#include "millsound/acoustics/impacts.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/config.hpp"

namespace millsound::drum {

/// Rayleigh time of the scene's smallest ball against the balls and the wall (kernels::contact_rayleigh_time
/// of its engine configuration): the scene's default dt is time.dt_rayleigh_fraction times it.
double rayleigh_time(const Scene& scene);

/// Mass of one ball of particles.diameter_m and the balls' density [kg] (kernels::sphere_mass).
double ball_mass(const Scene& scene);

/// Engine configuration for a scene: materials, gravity, dt, skin and, for a drum scene, the domain (periodic along
/// the drum axis z) and the cylinder shell (axis z through the origin) with lifters. The single-contact scenes
/// (plate_impact, sphere_collision) get no walls here: their engine is built by run_single_contact() from
/// single_contact_spec(). record_events switches on the wall-contact onset/end events (recording window only).
kernels::EngineConfig engine_config(const Scene& scene, bool record_events);

/// The plate lies in the lab x–z plane (normal +y, gravity −y); acoustics measures plate distances in its
/// x–y plane, so the impact point's z becomes acoustics' y.
acoustics::ImpactList plate_to_acoustics(const acoustics::ImpactList& impacts);

}  // namespace millsound::drum
