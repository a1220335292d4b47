// Contact-law functions against closed forms and each other.
#include <gtest/gtest.h>

#include <cmath>

#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/laws.hpp"

using namespace millsound::kernels;

TEST(Laws, EffectiveModulusOfEqualMaterials) {
  Material m;  // Table 2 steel
  // same material: E* = E / (2 (1 - nu^2)); G* = E / (4 (2 - nu)(1 + nu)); exact up to rounding
  EXPECT_NEAR(effective_modulus(m, m), m.youngs_modulus_pa / (2.0 * (1.0 - 0.27 * 0.27)), 1e-6);
  EXPECT_NEAR(effective_shear_modulus(m, m), m.youngs_modulus_pa / (4.0 * (2.0 - 0.27) * 1.27), 1e-6);
}

TEST(Laws, RayleighTimeOfTable2SteelMakesTheAnchorStepTwentyPercent) {
  Material m;
  // the LIGGGHTS anchor states dt = 5e-6 s is 20 % of the Rayleigh time for d = 12.7 mm steel; the formula
  // pi R sqrt(rho/G)/(0.1631 nu + 0.8766) gives 2.49e-5 s, so 5e-6 / T_R = 0.2008 (0.5 % tolerance: the
  // anchor rounds to 20 %)
  EXPECT_NEAR(5e-6 / rayleigh_time(6.35e-3, m), 0.2, 0.001);
}

TEST(Laws, HertzForceIsMinusDerivativeOfHertzEnergy) {
  // U = (8/15) E* sqrt(R*) delta^{5/2}; central difference with h = 1e-4 delta has relative error ~ h^2 = 1e-8
  const double e_star = 8e9, r_star = 3e-3, delta = 2e-5, h = 1e-4 * delta;
  auto energy = [&](double d) { return 8.0 / 15.0 * e_star * std::sqrt(r_star) * std::pow(d, 2.5); };
  const double derivative = (energy(delta + h) - energy(delta - h)) / (2.0 * h);
  EXPECT_NEAR(hertz_normal_force(e_star, r_star, delta) / derivative, 1.0, 1e-7);
  EXPECT_DOUBLE_EQ(hertz_normal_force_sq(e_star, std::sqrt(r_star * delta), delta),
                   hertz_normal_force(e_star, r_star, delta));
}

TEST(Laws, DampingRatioAndCoulombScale) {
  EXPECT_EQ(damping_ratio_from_restitution(1.0), 0.0);
  EXPECT_LT(damping_ratio_from_restitution(0.5), 0.0);
  EXPECT_EQ(coulomb_scale(0.3, 10.0, 4.0), 1.0);     // |F_t| = 2 < 3: sticking
  EXPECT_DOUBLE_EQ(coulomb_scale(0.3, 10.0, 36.0), 0.5);  // |F_t| = 6 -> scaled to 3
}

TEST(Laws, AnalyticHertzImpactIsConsistent) {
  // energy balance: (1/2) m* v^2 = (2/5) F_max delta_max exactly for F = k delta^{3/2}
  const double e_star = 8e9, r_star = 3e-3, m_star = 4e-3, v = 2.0;
  const double d_max = hertz_max_overlap(e_star, r_star, m_star, v);
  const double f_max = hertz_peak_force(e_star, r_star, m_star, v);
  EXPECT_NEAR(0.4 * f_max * d_max / (0.5 * m_star * v * v), 1.0, 1e-12);
  EXPECT_NEAR(hertz_contact_duration(e_star, r_star, m_star, v) * v / d_max, 2.9432751843247043, 1e-12);
}

TEST(Laws, ContactForceIsAntisymmetricBitwise) {
  // swapping i and j negates n, v_ij, w_ij and the history: the fast kernels rely on this to be independent
  // of which particle owns the pair
  Material m;
  const ContactLaw law = make_contact_law(m, m, m);
  ContactGeometry g;
  g.normal = Vec3{0.3, -0.4, 0.5} * (1.0 / std::sqrt(0.5));
  g.overlap_m = 3e-5;
  g.radius_i_m = g.radius_j_m = 6e-3;
  g.effective_radius_m = 3e-3;
  g.effective_mass_kg = 4e-3;
  g.relative_velocity_m_s = {0.7, 0.1, -0.3};
  g.lever_angular_m_s = {0.01, 0.02, -0.03};
  g.relative_angular_rad_s = {1.0, -2.0, 0.5};
  Vec3 h{1e-6, 2e-6, -1e-6};
  ContactGeometry s = g;
  s.normal = -g.normal;
  s.relative_velocity_m_s = -g.relative_velocity_m_s;
  s.relative_angular_rad_s = -g.relative_angular_rad_s;
  Vec3 hs = -h;
  const ContactResult a = hertz_mindlin_contact<true, true, true>(law, g, h, 1e-6);
  const ContactResult b = hertz_mindlin_contact<true, true, true>(law, s, hs, 1e-6);
  EXPECT_EQ(a.force_i_n, -b.force_i_n);
  EXPECT_EQ(h, -hs);
  EXPECT_EQ(a.torque_i_n_m, b.torque_j_n_m);
}
