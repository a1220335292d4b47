// The AE amplitude law's reference impact (paper section 2.2: the 12.7 mm steel ball at 1.2 m/s on a steel
// plate that Table 1 is calibrated for) under the scene's own contact law.
#include "millsound/drum/api.hpp"
#include "millsound/drum/simulation.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/normal_impact.hpp"

namespace millsound {

acoustics::ReferenceImpact reference_impact(const drum::Scene& s) {
  acoustics::ReferenceImpact ref;  // the experiment's ball (radius, density) and speed
  const kernels::EngineConfig engine = drum::engine_config(s, false);
  const kernels::Material& ball = engine.particle_material;
  const kernels::Material& plate = engine.wall_material;
  ref.body.youngs_modulus_pa = ball.youngs_modulus_pa;
  ref.body.poisson_ratio = ball.poisson_ratio;
  ref.body.wall_youngs_modulus_pa = plate.youngs_modulus_pa;
  ref.body.wall_poisson_ratio = plate.poisson_ratio;
  ref.body.wall_radius_m = 0.0;  // a flat plate
  // walls contact with the wall material's restitution (kernels README); flat plate: R* = R, m* = m
  const kernels::ContactLaw law = kernels::make_contact_law(ball, plate, plate);
  const double mass = kernels::sphere_mass(ref.body.radius_m, ref.body.density_kg_m3);
  ref.peak_force_N = kernels::normal_impact(law, ref.body.radius_m, mass, ref.speed_mps).peak_force_n;
  return ref;
}

}  // namespace millsound
