#pragma once
// One Hertz-Mindlin contact evaluation (paper Eqs. 4-5, LIGGGHTS hertz + tangential_history + cdt rolling),
// shared by the fast kernels and the reference implementation so both run the very same law.
#include <cmath>
#include <stdexcept>
#include <string>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

/// Constants of one material pairing (particle-particle or particle-wall), resolved once.
struct ContactLaw {
  double effective_modulus_pa = 0.0;        // E*
  double effective_shear_modulus_pa = 0.0;  // G*
  double damping_ratio = 0.0;               // beta from the restitution; 0 when a raw gamma_n is given
  bool raw_damping = false;                 // true: gamma_n = raw_normal_damping (N s/m)
  double raw_normal_damping = 0.0;          // N s/m; 0 in restitution mode
  double tangential_damping_ratio = 0.0;    // gamma_t / gamma_n = sqrt(4 G*/E*)
  double friction = 0.0;                    // mu
  double rolling_friction = 0.0;            // mu_r
};

/// Builds the law of a pairing; restitution, mu, mu_r and a raw damping come from `contact_material`
/// (the particle material for pairs, the wall material for walls).
inline ContactLaw make_contact_law(const Material& a, const Material& b, const Material& contact_material) {
  ContactLaw law;
  law.effective_modulus_pa = effective_modulus(a, b);
  law.effective_shear_modulus_pa = effective_shear_modulus(a, b);
  law.raw_damping = contact_material.normal_damping_coefficient.has_value();
  law.damping_ratio = law.raw_damping ? 0.0 : damping_ratio_from_restitution(contact_material.restitution);
  law.raw_normal_damping = contact_material.normal_damping_coefficient.value_or(0.0);
  law.tangential_damping_ratio =
      tangential_to_normal_damping_ratio(law.effective_modulus_pa, law.effective_shear_modulus_pa);
  law.friction = contact_material.friction;
  law.rolling_friction = contact_material.rolling_friction;
  return law;
}

/// Particle material k of a config: 0 = particle_material, k >= 1 = extra_particle_materials[k - 1].
inline const Material& particle_material(const EngineConfig& c, int k) {
  return k == 0 ? c.particle_material : c.extra_particle_materials.at(static_cast<std::size_t>(k - 1));
}

/// The law of a pair of particle materials a and b: E*, G* of the two materials; restitution, mu, mu_r and a raw
/// damping of the pair: material a's own when a == b (as a one-material engine's pair law), else the pair's
/// PairContact entry (LIGGGHTS' per-type-pair matrices, config.hpp). Throws std::invalid_argument for a pair of
/// two materials without an entry.
inline ContactLaw particle_pair_law(const EngineConfig& c, int a, int b) {
  const Material& ma = particle_material(c, a);
  const Material& mb = particle_material(c, b);
  if (a == b) return make_contact_law(ma, mb, ma);
  for (const PairContact& p : c.pair_contacts)
    if ((p.material_a == a && p.material_b == b) || (p.material_a == b && p.material_b == a)) {
      Material contact = ma;  // only the contact properties below enter make_contact_law from it
      contact.restitution = p.restitution;
      contact.friction = p.friction;
      contact.rolling_friction = p.rolling_friction;
      contact.normal_damping_coefficient = p.normal_damping_coefficient;
      return make_contact_law(ma, mb, contact);
    }
  throw std::invalid_argument("EngineConfig.pair_contacts: no entry for particle materials " + std::to_string(a) + " and " +
                              std::to_string(b) + "; give their pair's restitution and friction (PairContact{" +
                              std::to_string(a) + ", " + std::to_string(b) + ", e, mu, mu_r}): a pair of two "
                              "materials has its own, as in LIGGGHTS' peratomtypepair matrices");
}

/// Geometry and kinematics of a contact between i and j (or i and a wall), n pointing from j to i.
struct ContactGeometry {
  Vec3 normal;                   // unit, from j (wall) towards i
  double overlap_m = 0.0;        // delta > 0
  double radius_i_m = 0.0;
  double radius_j_m = 0.0;       // 0 for a wall
  double effective_radius_m = 0.0;
  double effective_mass_kg = 0.0;
  Vec3 relative_velocity_m_s;    // v_i - v_j (wall: v_i - wall velocity at the contact point)
  Vec3 lever_angular_m_s;        // R_i w_i + R_j w_j (wall: R_i w_i)
  Vec3 relative_angular_rad_s;   // w_i - w_j (wall: w_i - wall angular velocity)
};

/// What the contact does to i (and j): force on i (j gets minus it), torques on i and j.
struct ContactResult {
  Vec3 force_i_n;
  Vec3 torque_i_n_m;
  Vec3 torque_j_n_m;
  double normal_force_n = 0.0;  // signed: elastic + damping (may be slightly negative at separation, LIGGGHTS)
};

/// Hertz-Mindlin no-slip contact. Features switch terms off at compile time. `history` is the tangential
/// spring (displacement, m) of this contact as seen from i, updated in place (ignored without Tangential).
/// FLOPS ~ 90, 3 sqrt (+1 sliding, +1 rolling) with all features. Always inlined: the batched pair pass
/// vectorises its loop over contacts only with the law inside it (GCC's own limits dropped it once).
template <bool Rolling, bool Tangential, bool Damping>
[[gnu::always_inline]] inline ContactResult hertz_mindlin_contact(const ContactLaw& law, const ContactGeometry& g, Vec3& history,
                                           double dt_s) {
  ContactResult out;
  const Vec3& n = g.normal;
  const double sqrt_radius_overlap = std::sqrt(g.effective_radius_m * g.overlap_m);
  // Eq. 4 normal term: F_n = (4/3) E* sqrt(R*) delta^{3/2} + gamma_n v_n (v_n > 0 approaching); not clamped,
  // as LIGGGHTS (clamping would raise e = 0.3 to ~0.40).
  double normal_force = hertz_normal_force_sq(law.effective_modulus_pa, sqrt_radius_overlap, g.overlap_m);
  const double normal_velocity = dot(g.relative_velocity_m_s, n);  // < 0 approaching
  double gamma_n = 0.0;
  if constexpr (Damping) {
    // exactly one of the two terms is non-zero (make_contact_law); a sum instead of a select vectorises
    const double gamma_restitution = viscous_damping_coefficient(
        law.damping_ratio, normal_contact_stiffness(law.effective_modulus_pa, sqrt_radius_overlap),
        g.effective_mass_kg);
    gamma_n = law.raw_normal_damping + gamma_restitution;
    normal_force -= gamma_n * normal_velocity;
  }
  out.normal_force_n = normal_force;
  out.force_i_n = n * normal_force;
  if constexpr (Tangential) {
    // relative velocity of the contact point, tangential part: v_t = v_ij - (v_ij.n) n - (R_i w_i + R_j w_j) x n
    const Vec3 tangential_velocity =
        g.relative_velocity_m_s - n * normal_velocity - cross(g.lever_angular_m_s, n);
    // incremental spring: project the stored displacement onto the current tangent plane, then add v_t dt
    Vec3 spring = history - n * dot(history, n) + tangential_velocity * dt_s;
    const double k_t = tangential_stiffness(law.effective_shear_modulus_pa, sqrt_radius_overlap);
    Vec3 tangential_force = spring * (-k_t);
    double gamma_t = 0.0;
    if constexpr (Damping) {
      gamma_t = gamma_n * law.tangential_damping_ratio;
      tangential_force -= tangential_velocity * gamma_t;
    }
    // Branch-free (the batched kernels vectorise this law): scale == 1 when sticking, and F * 1.0 is exact.
    const double scale = coulomb_scale(law.friction, normal_force, dot(tangential_force, tangential_force));
    tangential_force = tangential_force * scale;
    // sliding: |F_t| = mu |F_n|, and the spring is rescaled so that it alone would give that force
    const Vec3 sliding_spring = (tangential_force + tangential_velocity * gamma_t) * (-1.0 / k_t);
    const bool sliding = scale < 1.0;
    history = {sliding ? sliding_spring.x : spring.x, sliding ? sliding_spring.y : spring.y,
               sliding ? sliding_spring.z : spring.z};
    out.force_i_n += tangential_force;
    // Eq. 5: torque R_i x F_t with R_i = -R_i n (centre of i to the contact point); j: R_j = +R_j n, force -F_t
    const Vec3 n_cross_ft = cross(n, tangential_force);
    out.torque_i_n_m = n_cross_ft * (-g.radius_i_m);
    out.torque_j_n_m = n_cross_ft * (-g.radius_j_m);
  } else {
    (void)history;
    (void)dt_s;
  }
  if constexpr (Rolling) {
    // Eq. 5 rolling term -mu_r R_i |F_n| w_hat, along the relative angular velocity (LIGGGHTS cdt)
    // branch-free: a zero relative angular velocity gives w_hat = 0 (no torque), as the unit vector is undefined
    const double w_sq = dot(g.relative_angular_rad_s, g.relative_angular_rad_s);
    const double inv_w_any = 1.0 / std::sqrt(w_sq);  // inf at w = 0, not selected then
    const double inv_w = w_sq > 0.0 ? inv_w_any : 0.0;
    const Vec3 w_hat = g.relative_angular_rad_s * inv_w;
    out.torque_i_n_m -= w_hat * rolling_torque_magnitude(law.rolling_friction, g.radius_i_m, normal_force);
    out.torque_j_n_m += w_hat * rolling_torque_magnitude(law.rolling_friction, g.radius_j_m, normal_force);
  }
  return out;
}

/// The Hertz-Mindlin law as a contact-law evaluator (HOOMD's Evaluator pattern): the pair and wall sweeps
/// (src/pair_sweep.hpp, src/particle_pass.hpp) are templates on the law and call only `Law::evaluate`. A second
/// law (Hooke, JKR) is a new struct of the same shape in its own header, plus a row in src/variants.hpp; the
/// sweeps stay as they are. `Params` are the constants of one material pairing, resolved once per engine
/// (here make_contact_law's ContactLaw); `evaluate` sees one contact and must be branch-free (selects of
/// computed values) for the batched pair pass to vectorise, as hertz_mindlin_contact is.
struct HertzMindlin {
  using Params = ContactLaw;
  template <bool Rolling, bool Tangential, bool Damping>
  [[gnu::always_inline]] static ContactResult evaluate(const Params& law, const ContactGeometry& g, Vec3& history, double dt_s) {
    return hertz_mindlin_contact<Rolling, Tangential, Damping>(law, g, history, dt_s);
  }
};

}  // namespace millsound::kernels
