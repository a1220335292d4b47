#pragma once
// One contact, simulated with the production engine and measured: a sphere hitting the plane y = 0, or two
// spheres colliding (the single-contact benchmarks of Chung & Ooi 2011, and the plate impact of paper 2.2).
//
// Frame: the contact normal n is +y (from the plane, or from sphere 2 below, towards sphere 1 above); the
// contact point is at the origin at first touch; incident tangential motion is along t = +x, so the spin axis
// of a ball rolling forwards is -z (t x n = +z: a positive z spin is back-spin). Sizes may differ, and so may
// the materials (material_2: the engine's per-particle-material variant).
#include <cstdint>
#include <optional>

#include "millsound/values/material.hpp"  // the plain value types the mill's API speaks of (drum::Material, Vec3)
#include "millsound/values/vec3.hpp"

namespace millsound::drum {

/// Velocity and spin of a sphere at first touch (lab frame above).
struct SphereMotion {
  values::Vec3 velocity_m_s;
  values::Vec3 angular_velocity_rad_s;
};

struct SingleContactSpec {
  bool two_spheres = false;         ///< false: sphere 1 against the plane y = 0
  values::Material material;       ///< the sphere(s): E, nu, density; restitution, mu, mu_r of a sphere pair
  /// Sphere 2's material (two_spheres): its E, nu, density; empty = `material`. The pair's restitution, mu and
  /// mu_r stay `material`'s: the engine gets them as the pair's own (kernels::PairContact, LIGGGHTS'
  /// per-type-pair convention), so E*, G*, m* come from the two materials and e, mu from the pair.
  std::optional<values::Material> material_2;
  values::Material plane_material; ///< the plane: E, nu and the wall contact's restitution, mu, mu_r
  double radius_m = 0.01;           ///< sphere 1
  double radius_2_m = 0.0;          ///< sphere 2 (two_spheres); 0 = radius_m
  SphereMotion sphere_1;            ///< its normal velocity (y) must approach the plane / sphere 2
  SphereMotion sphere_2;            ///< two_spheres only
  values::Vec3 gravity_m_s2{0.0, 0.0, 0.0};
  /// dt = elastic Hertz duration at the incident normal speed / this, or the engine's stable step
  /// (kernels::stable_dt: 0.2 x the Rayleigh time of the stiffer material, the plane's counted) if that is shorter
  double steps_per_contact = 400.0;
  /// Surface gap at the start; 0 = half a step of approach. The start state is the touch state flown back
  /// ballistically under gravity, so sphere_1/sphere_2 are the velocities and spins at touch whatever the gap.
  double gap_m = 0.0;
  double after_s = 0.0;             ///< simulated time after separation (the spheres fly on)
  double dt_s = 0.0;                ///< > 0: this time step instead of the one steps_per_contact gives
};

/// What the contact did, measured on the engine's trajectory, with the theory beside it. Incident values are
/// those of the last step before touch, rebound values those of the first step after separation.
struct SingleContactResult {
  double normal_speed_m_s = 0.0;             ///< incident approach speed v_n = -(v_1 - v_2).n > 0
  double tangential_speed_m_s = 0.0;         ///< incident (v_1 - v_2).t of the centres
  double contact_tangential_speed_m_s = 0.0; ///< incident slip velocity of the contact point along t
  double peak_normal_force_n = 0.0;          ///< max over the steps of the normal contact force on sphere 1
  double contact_duration_s = 0.0;           ///< touch to separation (overlap crossings interpolated in the step)
  double max_overlap_m = 0.0;
  double rebound_normal_speed_m_s = 0.0;     ///< (v_1 - v_2).n after separation (> 0 receding)
  double rebound_tangential_speed_m_s = 0.0; ///< (v_1 - v_2).t of the centres after separation
  double rebound_contact_tangential_speed_m_s = 0.0;  ///< slip velocity of the contact point after separation
  SphereMotion final_1, final_2;             ///< after separation
  double normal_restitution = 0.0;           ///< rebound / incident normal speed
  double tangential_restitution = 0.0;       ///< rebound / incident tangential centre speed (NaN when 0)
  double rebound_angle_centre_deg = 0.0;     ///< atan(v'_t / v'_n) of the centres
  double rebound_angle_contact_deg = 0.0;    ///< atan(v'_ct / v'_n) of the contact point
  // theory at the incident normal speed, for the pair's E*, R*, m*
  double effective_modulus_pa = 0.0, effective_radius_m = 0.0, effective_mass_kg = 0.0;
  double hertz_peak_force_n = 0.0, hertz_duration_s = 0.0, hertz_max_overlap_m = 0.0;  ///< elastic Hertz
  /// the kernels' normal law (damping included), finely integrated (kernels::normal_impact)
  double law_peak_force_n = 0.0, law_duration_s = 0.0, law_max_overlap_m = 0.0, law_restitution = 0.0;
  double dt_s = 0.0;
  std::uint64_t steps = 0;         ///< engine steps, start to separation (+ after_s)
  double touch_time_s = 0.0;       ///< simulated time of first touch (interpolated in its step)
  double simulated_s = 0.0;        ///< at the end
};

/// Runs the contact on kernels::Engine until separation (then after_s more). Throws std::invalid_argument for a
/// spec that does not approach, or whose gap cannot be flown under gravity (the message names the field and the
/// fix), NumericalFailure when the contact does not end within 50 elastic Hertz durations or an engine guard
/// fires (the engine's message).
SingleContactResult run_single_contact(const SingleContactSpec& spec);

/// The tangential law of the single-contact reference integrator (run_single_contact_reference).
enum class TangentialLaw {
  no_slip,              ///< the engine's: LIGGGHTS' displacement-history Mindlin spring k_t = 8 G* a (kernels/contact.hpp)
  mindlin_deresiewicz,  ///< microslip with load history (kernels/mindlin_deresiewicz.hpp), no tangential damping
};

struct ReferenceContactOptions {
  TangentialLaw law = TangentialLaw::no_slip;
  double tangential_stiffness_scale = 1.0;  ///< G* in the tangential law x this (a measurement knob; 1 = the law's)
  bool tangential_damping = true;           ///< no_slip only: the engine's gamma_t = gamma_n sqrt(4 G*/E*); false = 0
};

/// The same contact integrated by a planar two-body reference integrator instead of the engine: the normal
/// force is the engine's (kernels::hertz_mindlin_contact, so e and F_n are the same law), the normal stays +y,
/// velocity Verlet in the engine's order (forces from the half-step velocities) at the engine's dt, from half a
/// step of approach before touch; no gravity. With TangentialLaw::no_slip it runs the engine's own contact law
/// (it agrees with run_single_contact, tested); with mindlin_deresiewicz the second tangential law, which the
/// drum's kernels do not have. Throws std::invalid_argument for a spec it cannot integrate (non-zero gravity,
/// motion out of the x-y plane or a spin not about z, a tangential_stiffness_scale <= 0; the field and the fix in
/// the message), as run_single_contact for the rest.
SingleContactResult run_single_contact_reference(const SingleContactSpec& spec, const ReferenceContactOptions& options);

}  // namespace millsound::drum
