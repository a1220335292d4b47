#pragma once
// The AE model's physics laws (paper Eqs. 1-3 and the Hertz impact that scales u_max) as small stateless
// functions on the plain structs of config.hpp.
#include <cmath>
#include <numbers>

#include "millsound/acoustics/config.hpp"

namespace millsound::acoustics {

/// delta(x) = exp(-alpha x), spatial decay from the impact point to a sensor at surface distance x (Eq. 1).
inline double spatial_attenuation(double alpha_per_m, double distance_m) {
  return std::exp(-alpha_per_m * distance_m);
}

/// Mass of the ball, m = 4/3 pi R^3 rho [kg].
inline double sphere_mass(const ContactBody& body) {
  return 4.0 / 3.0 * std::numbers::pi * body.radius_m * body.radius_m * body.radius_m * body.density_kg_m3;
}

/// Hertz effective modulus E* = 1 / ((1 - nu1^2)/E1 + (1 - nu2^2)/E2) [Pa].
inline double effective_modulus(const ContactBody& body) {
  return 1.0 / ((1.0 - body.poisson_ratio * body.poisson_ratio) / body.youngs_modulus_pa +
                (1.0 - body.wall_poisson_ratio * body.wall_poisson_ratio) / body.wall_youngs_modulus_pa);
}

/// Hertz effective radius R*: 1/R* = 1/R - 1/R_wall for a concave wall, R* = R for a flat one [m].
inline double effective_radius(const ContactBody& body) {
  if (body.wall_radius_m <= 0.0) return body.radius_m;
  return 1.0 / (1.0 / body.radius_m - 1.0 / body.wall_radius_m);
}

/// Impact energy E = 1/2 m v_n^2 [J] (paper section 3.1).
inline double impact_energy(double mass_kg, double vn_mps) { return 0.5 * mass_kg * vn_mps * vn_mps; }

/// Hertz peak normal force of an elastic sphere-wall impact at normal speed v_n [N]:
/// delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^(2/5), F = 4/3 E* sqrt(R*) delta_max^(3/2), m* = m (rigid wall).
inline double hertz_peak_force(const ContactBody& body, double vn_mps) {
  const double e_star = effective_modulus(body);
  const double sqrt_r_star = std::sqrt(effective_radius(body));
  const double overlap_max =
      std::pow(15.0 * sphere_mass(body) * vn_mps * vn_mps / (16.0 * e_star * sqrt_r_star), 0.4);
  return 4.0 / 3.0 * e_star * sqrt_r_star * overlap_max * std::sqrt(overlap_max);
}

/// Reference values an impact's amplitude scale is measured against (computed once per synthesis).
struct AmplitudeReference {
  double peak_force_N;           // peak force of the reference impact under the DEM's law (elastic Hertz if not given)
  double energy_J;               // 1/2 m_ref v_ref^2
  double body_mass_kg;           // mass of the impacting ball (energy from v_n when energy_J is unknown)
  double body_force_at_1mps_N;   // estimated peak force of the impacting ball at 1 m/s: F(v) = this * v^{6/5}
};

/// Reference values of `config` for amplitude_scale(). An impact without a recorded peak force gets the
/// elastic Hertz peak F_el(v) times the reference's ratio F_ref / F_el,ref: restitution damping lowers every
/// peak by the same factor (the damped Hertz law is self-similar in v), so such an impact at the reference
/// speed scales exactly as a simulated one.
inline AmplitudeReference amplitude_reference(const AcousticsConfig& config) {
  const ContactBody& ref = config.reference.body;
  const double elastic_reference_N = hertz_peak_force(ref, config.reference.speed_mps);
  const double reference_N = config.reference.peak_force_N > 0.0 ? config.reference.peak_force_N : elastic_reference_N;
  return {reference_N, impact_energy(sphere_mass(ref), config.reference.speed_mps), sphere_mass(config.body),
          hertz_peak_force(config.body, 1.0) * (reference_N / elastic_reference_N)};
}

/// u_max / u_max,ref of one impact under `law`; peak_force_N or energy_J <= 0 means unknown (derived from v_n:
/// Hertz F ~ v^{6/5} since delta_max ~ v^{4/5}, and E = 1/2 m v^2).
inline double amplitude_scale(AmplitudeLaw law, const AmplitudeReference& ref, double vn_mps, double energy_J,
                              double peak_force_N) {
  switch (law) {
    case AmplitudeLaw::peak_force: {
      const double force = peak_force_N > 0.0 ? peak_force_N : ref.body_force_at_1mps_N * std::pow(vn_mps, 1.2);
      return force / ref.peak_force_N;
    }
    case AmplitudeLaw::energy:
      return (energy_J > 0.0 ? energy_J : impact_energy(ref.body_mass_kg, vn_mps)) / ref.energy_J;
    case AmplitudeLaw::sqrt_energy:
      return std::sqrt((energy_J > 0.0 ? energy_J : impact_energy(ref.body_mass_kg, vn_mps)) / ref.energy_J);
  }
  return 0.0;
}

/// Wraps an angle difference to [-pi, pi], exactly: angle - 2 pi k (std::remainder rounds nothing). The AE
/// path's wrap (shell distances, drum-frame angles of a CSV's lab-frame impacts).
inline double wrap_angle(double angle_rad) {
  // remainder() returns its argument unchanged on [-pi, pi]; skip the slow call there (same result)
  if (std::abs(angle_rad) <= std::numbers::pi) return angle_rad;
  return std::remainder(angle_rad, 2.0 * std::numbers::pi);
}

/// Wraps an angle to [-pi, pi) as fmod(angle + pi, 2 pi) - pi (pi itself only where angle + pi lies within
/// rounding below a multiple of 2 pi): the mill's impact recorder's wrap of the drum-frame angle (impacts.csv
/// theta_rad). Not wrap_angle: the shift by pi rounds, so the two differ in the last bits even
/// on [-pi, pi]; the recorder keeps this one so that every impacts.csv, and the AE synthesised from it, stays
/// bitwise what it has been (ARCHITECTURE.md, one home for each fact).
inline double wrap_angle_half_open(double angle_rad) {
  constexpr double two_pi = 2.0 * std::numbers::pi;
  double a = std::fmod(angle_rad + std::numbers::pi, two_pi);
  if (a < 0.0) a += two_pi;
  return a - std::numbers::pi;
}

/// Geodesic distance on the unrolled shell between two points (angle difference, axial difference) [m];
/// nearest periodic axial image when period_m > 0.
inline double shell_distance(double radius_m, double period_m, double dtheta_rad, double daxial_m) {
  const double arc = radius_m * wrap_angle(dtheta_rad);
  const double axial = period_m > 0.0 && std::abs(daxial_m) > 0.5 * period_m ? std::remainder(daxial_m, period_m) : daxial_m;
  return std::sqrt(arc * arc + axial * axial);
}

}  // namespace millsound::acoustics
