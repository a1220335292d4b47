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

/// The engine's material for a scene material of the balls' density (0 raw damping = none given).
kernels::Material to_kernels(const Material& material, double density_kg_m3);

/// Rayleigh time of the scene's smallest ball, the smaller of the ball and wall materials (as scene.cpp).
double rayleigh_time(const Scene& scene);

/// Engine configuration for a scene: materials, gravity, dt, skin and, for a drum scene, the domain (periodic along
/// the drum axis z) and the cylinder shell (axis z through the origin) with lifters. The single-contact scenes
/// (plate_impact, sphere_collision) get no walls here: their engine is built by run_single_contact() from
/// single_contact_spec(). record_events switches on the wall-contact onset/end events (recording window only).
kernels::EngineConfig engine_config(const Scene& scene, bool record_events);

/// The plate lies in the lab x–z plane (normal +y, gravity −y); acoustics measures plate distances in its
/// x–y plane, so the impact point's z becomes acoustics' y.
acoustics::ImpactList plate_to_acoustics(const acoustics::ImpactList& impacts);

/// Drum angle at t = 0 (rad) of an impact list recorded at a constant drum speed omega (rad/s): the circular
/// mean of atan2(y, x) - theta - omega t over the rows with a lab position. Throws SceneError (naming `origin`
/// and the fix) when no row has one or the rows do not follow one constant speed.
double drum_angle0_from_impacts(const acoustics::ImpactList& impacts, double omega_rad_s, const std::string& origin);

}  // namespace millsound::drum
