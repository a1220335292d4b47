#pragma once
// The mill's adapters between the scene and the two modules it composes (private to drum/src): a scene as the DEM
// engine's configuration (scene -> kernels) and an impact list in the acoustics module's frame (scene -> acoustics).
// The public adapters, acoustics_config(), reference_impact() and synthesise() (api.hpp), and the scene's
// rayleigh_time() and ball_mass() (scene.hpp) are defined in adapters.cpp beside these.
#include "millsound/acoustics/impacts.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/config.hpp"

namespace millsound::drum {

/// Engine configuration for a scene: materials, gravity, dt, skin and, for a drum scene, the domain (periodic along
/// the drum axis z) and the cylinder shell (axis z through the origin) with lifters. The single-contact scenes
/// (plate_impact, sphere_collision) get no walls here: their engine is built by run_single_contact() from
/// single_contact_spec(). record_events switches on the wall-contact onset/end events (recording window only).
kernels::EngineConfig engine_config(const Scene& scene, bool record_events);

/// The plate lies in the lab x–z plane (normal +y, gravity −y); acoustics measures plate distances in its
/// x–y plane, so the impact point's z becomes acoustics' y.
acoustics::ImpactList plate_to_acoustics(const acoustics::ImpactList& impacts);

}  // namespace millsound::drum
