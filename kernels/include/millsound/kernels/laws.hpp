#pragma once
// Contact laws of the DEM engine: Hertz-Mindlin (no-slip) as LIGGGHTS defines it, paper Eqs. 4-5, and the
// analytic Hertz impact solution the tests and the drum/acoustics docs use. Small stateless functions on
// plain numbers; the kernels call these and nothing else for physics.
//
// Conventions: delta is the overlap (m, > 0 in contact); R* = R_i R_j/(R_i + R_j) (wall: R* = R_i);
// m* = m_i m_j/(m_i + m_j) (wall: m* = m_i); E*, G* from effective_modulus / effective_shear_modulus.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

/// 1/E* = (1 - nu_a^2)/E_a + (1 - nu_b^2)/E_b (Hertz effective modulus).
inline double effective_modulus(const Material& a, const Material& b) {
  return 1.0 / ((1.0 - a.poisson_ratio * a.poisson_ratio) / a.youngs_modulus_pa +
                (1.0 - b.poisson_ratio * b.poisson_ratio) / b.youngs_modulus_pa);
}

/// 1/G* = 2(2 - nu_a)(1 + nu_a)/E_a + 2(2 - nu_b)(1 + nu_b)/E_b (Mindlin effective shear modulus, LIGGGHTS).
inline double effective_shear_modulus(const Material& a, const Material& b) {
  return 1.0 / (2.0 * (2.0 - a.poisson_ratio) * (1.0 + a.poisson_ratio) / a.youngs_modulus_pa +
                2.0 * (2.0 - b.poisson_ratio) * (1.0 + b.poisson_ratio) / b.youngs_modulus_pa);
}

/// R* = R_a R_b / (R_a + R_b).
inline double effective_radius(double radius_a_m, double radius_b_m) {
  return radius_a_m * radius_b_m / (radius_a_m + radius_b_m);
}

/// m* = m_a m_b / (m_a + m_b).
inline double effective_mass(double mass_a_kg, double mass_b_kg) {
  return mass_a_kg * mass_b_kg / (mass_a_kg + mass_b_kg);
}

/// beta = ln e / sqrt(ln^2 e + pi^2) (Tsuji/LIGGGHTS; beta in (-1, 0], 0 for e = 1).
inline double damping_ratio_from_restitution(double restitution) {
  const double log_e = std::log(restitution);
  return log_e / std::sqrt(log_e * log_e + std::numbers::pi * std::numbers::pi);
}

/// Hertz normal force F_n = (4/3) E* sqrt(R*) delta^{3/2} (paper Eq. 4 normal term, elastic part).
inline double hertz_normal_force(double effective_modulus_pa, double effective_radius_m, double overlap_m) {
  return 4.0 / 3.0 * effective_modulus_pa * std::sqrt(effective_radius_m * overlap_m) * overlap_m;
}

/// The same with sqrt(R* delta) already at hand (the kernels share it between k_n, S_n and S_t).
inline double hertz_normal_force_sq(double effective_modulus_pa, double sqrt_radius_overlap_m, double overlap_m) {
  return 4.0 / 3.0 * effective_modulus_pa * sqrt_radius_overlap_m * overlap_m;
}

/// Normal contact stiffness S_n = 2 E* sqrt(R* delta) (LIGGGHTS Hertz; dF_n/d delta).
inline double normal_contact_stiffness(double effective_modulus_pa, double sqrt_radius_overlap_m) {
  return 2.0 * effective_modulus_pa * sqrt_radius_overlap_m;
}

/// Tangential stiffness k_t = S_t = 8 G* sqrt(R* delta) (Mindlin no-slip, LIGGGHTS).
inline double tangential_stiffness(double effective_shear_modulus_pa, double sqrt_radius_overlap_m) {
  return 8.0 * effective_shear_modulus_pa * sqrt_radius_overlap_m;
}

/// Viscous coefficient gamma = -2 sqrt(5/6) beta sqrt(S m*) (LIGGGHTS; S = S_n for gamma_n, S_t for gamma_t).
inline double viscous_damping_coefficient(double damping_ratio_beta, double stiffness_n_m, double effective_mass_kg) {
  constexpr double two_sqrt_five_sixths = 1.8257418583505538;  // 2 * sqrt(5/6)
  return -two_sqrt_five_sixths * damping_ratio_beta * std::sqrt(stiffness_n_m * effective_mass_kg);
}

/// gamma_t / gamma_n = sqrt(S_t / S_n) = sqrt(4 G* / E*): LIGGGHTS' gamma_t = -2 sqrt(5/6) beta sqrt(S_t m*)
/// written as a multiple of gamma_n (saves one sqrt per contact; also used for a raw gamma_n).
inline double tangential_to_normal_damping_ratio(double effective_modulus_pa, double effective_shear_modulus_pa) {
  return std::sqrt(4.0 * effective_shear_modulus_pa / effective_modulus_pa);
}

/// Coulomb limit: scale factor (<= 1) bringing a trial tangential force of magnitude |F_t| down to mu |F_n|.
inline double coulomb_scale(double friction_mu, double normal_force_n, double tangential_force_sq_n2) {
  // both sides computed, then selected: branch-free, so the batched pair kernel vectorises
  const double limit = friction_mu * std::fabs(normal_force_n);
  const double sliding_scale = limit / std::sqrt(tangential_force_sq_n2);  // unused (maybe inf) when sticking
  return tangential_force_sq_n2 > limit * limit ? sliding_scale : 1.0;
}

/// Rolling torque magnitude mu_r R_i |F_n| of paper Eq. 5 (applied against the relative angular velocity).
inline double rolling_torque_magnitude(double rolling_friction_mu_r, double radius_m, double normal_force_n) {
  return rolling_friction_mu_r * radius_m * std::fabs(normal_force_n);
}

// ---- analytic Hertz impact of an elastic pair (F = k delta^{3/2}, k = 4/3 E* sqrt(R*)) -------------------

/// Maximum overlap delta_max = (15 m* v^2 / (16 E* sqrt(R*)))^{2/5} of an elastic Hertz impact at speed v.
inline double hertz_max_overlap(double effective_modulus_pa, double effective_radius_m, double effective_mass_kg,
                                double impact_speed_m_s) {
  return std::pow(15.0 * effective_mass_kg * impact_speed_m_s * impact_speed_m_s /
                      (16.0 * effective_modulus_pa * std::sqrt(effective_radius_m)),
                  0.4);
}

/// Peak force F_max = (4/3) E* sqrt(R*) delta_max^{3/2}.
inline double hertz_peak_force(double effective_modulus_pa, double effective_radius_m, double effective_mass_kg,
                               double impact_speed_m_s) {
  return hertz_normal_force(effective_modulus_pa, effective_radius_m,
                            hertz_max_overlap(effective_modulus_pa, effective_radius_m, effective_mass_kg,
                                              impact_speed_m_s));
}

/// Contact duration t_c = 2.943 delta_max / v (Johnson, Contact Mechanics, sec. 11.4).
inline double hertz_contact_duration(double effective_modulus_pa, double effective_radius_m,
                                     double effective_mass_kg, double impact_speed_m_s) {
  // 2 int_0^1 dx / sqrt(1 - x^{5/2}) = (4/5) sqrt(pi) Gamma(2/5) / Gamma(9/10)
  constexpr double duration_factor = 2.9432751843247043;
  return duration_factor *
         hertz_max_overlap(effective_modulus_pa, effective_radius_m, effective_mass_kg, impact_speed_m_s) /
         impact_speed_m_s;
}

/// Rayleigh time T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766), G = E / (2(1 + nu)) (the usual DEM step bound).
inline double rayleigh_time(double radius_m, const Material& m) {
  const double shear_modulus = m.youngs_modulus_pa / (2.0 * (1.0 + m.poisson_ratio));
  return std::numbers::pi * radius_m * std::sqrt(m.density_kg_m3 / shear_modulus) /
         (0.1631 * m.poisson_ratio + 0.8766);
}

/// Sphere mass rho (4/3) pi R^3.
inline double sphere_mass(double radius_m, double density_kg_m3) {
  return density_kg_m3 * 4.0 / 3.0 * std::numbers::pi * radius_m * radius_m * radius_m;
}

/// Moment of inertia of a solid sphere (2/5) m R^2.
inline double sphere_inertia(double mass_kg, double radius_m) { return 0.4 * mass_kg * radius_m * radius_m; }

}  // namespace millsound::kernels
