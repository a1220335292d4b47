#pragma once
// The mill's engine side of the single contacts (private to drum/src): run_single_contact with the engine
// watched after every step, and the plate_impact / sphere_collision scenes that millsound::run hands over to.
#include <functional>

#include <nlohmann/json.hpp>

#include "millsound/drum/output.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/drum/single_contact.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// The analytic references of one contact into `out` — E*, R*, m* of the pair (or sphere–plane), elastic Hertz's
/// peak force, duration and overlap, and the contact's own law integrated finely (kernels::normal_impact) — for
/// sphere 1 (radius r1; sphere 2 r2 when `pair`) meeting at normal speed v_n [m/s]; returns that contact law. The
/// engine's driver and the reference integrator (single_contact_reference.cpp) both start from it.
kernels::ContactLaw single_contact_theory(const SingleContactSpec& spec, bool pair, double r1, double r2, double v_n,
                                          SingleContactResult& out);

/// Called after every engine step of a single contact (the plate scene's ImpactRecorder::observe).
using EngineObserver = std::function<void(const kernels::Engine&)>;

/// run_single_contact(spec) with the engine's wall-contact events on and `observe` called after every step.
SingleContactResult run_single_contact(const SingleContactSpec& spec, const EngineObserver& observe);

/// The single-contact run of a plate_impact or sphere_collision scene: materials, gravity and dt of the scene,
/// the plate impact's speed, incident angle (tilted towards +x) and spin, or the collision's two balls.
/// Throws SceneError for a drum scene.
SingleContactSpec single_contact_spec(const Scene& scene);

/// Runs a plate_impact or sphere_collision scene into `out` and commits it: summary.json (a SingleContactSummary,
/// summary.hpp), and for the plate impacts.csv and the AE outputs; millsound::run calls it for every kind but "drum".
nlohmann::json run_single_contact_scene(const Scene& scene, StagedDirectory& out, int threads);

}  // namespace millsound::drum
