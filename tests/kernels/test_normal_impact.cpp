// normal_impact() (the finely integrated head-on impact of the kernels' law) against closed forms.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/normal_impact.hpp"

using namespace millsound::kernels;

namespace {
ContactLaw law_with_restitution(double e) {
  Material m;  // Table 2 steel
  m.restitution = e;
  return make_contact_law(m, m, m);
}
}  // namespace

TEST(NormalImpact, ElasticImpactIsTheAnalyticHertzSolution) {
  // e = 1: no damping, so peak force, max overlap and duration are Hertz's closed forms; RK4 at 20000 steps
  // per contact leaves < 1e-7 (the start, where F ~ delta^{3/2} is not smooth, limits the order)
  const ContactLaw law = law_with_restitution(1.0);
  const double r = 6.35e-3, m = sphere_mass(r, 7800.0), v = 1.2;
  const NormalImpact n = normal_impact(law, r, m, v);
  EXPECT_NEAR(n.peak_force_n / hertz_peak_force(law.effective_modulus_pa, r, m, v), 1.0, 1e-7);
  EXPECT_NEAR(n.max_overlap_m / hertz_max_overlap(law.effective_modulus_pa, r, m, v), 1.0, 1e-7);
  EXPECT_NEAR(n.duration_s / hertz_contact_duration(law.effective_modulus_pa, r, m, v), 1.0, 1e-6);
  EXPECT_NEAR(n.restitution, 1.0, 1e-7);
}

TEST(NormalImpact, RestitutionIsTheRequestedOneAtAnySpeed) {
  // the Tsuji/LIGGGHTS damping (gamma = -2 sqrt(5/6) beta sqrt(S_n m*), S_n ~ delta^{1/2}) with
  // beta = ln e / sqrt(ln^2 e + pi^2), not clamped at separation, gives the requested e at any speed: measured
  // |e_out - e| < 1.5e-6 for e = 0.2..0.98; 1e-5 leaves room for the RK4 and the linear end interpolation
  for (double e : {0.3, 0.5, 0.9}) {
    const ContactLaw law = law_with_restitution(e);
    for (double v : {0.1, 1.2, 10.0}) {
      const NormalImpact n = normal_impact(law, 6.35e-3, sphere_mass(6.35e-3, 7800.0), v);
      EXPECT_NEAR(n.restitution, e, 1e-5) << "e = " << e << ", v = " << v;
    }
  }
}

TEST(NormalImpact, DampingLowersThePeakForceBelowHertz) {
  // at e = 0.9 the damping force opposes the approach before the peak and lowers it below the elastic Hertz
  // peak; the ratio is speed-independent (the law is self-similar in v), so it is the same at 0.1 and 10 m/s
  const ContactLaw law = law_with_restitution(0.9);
  const double r = 6.35e-3, m = sphere_mass(r, 7800.0);
  const double ratio_slow = normal_impact(law, r, m, 0.1).peak_force_n / hertz_peak_force(law.effective_modulus_pa, r, m, 0.1);
  const double ratio_fast = normal_impact(law, r, m, 10.0).peak_force_n / hertz_peak_force(law.effective_modulus_pa, r, m, 10.0);
  EXPECT_LT(ratio_slow, 0.99);
  EXPECT_GT(ratio_slow, 0.9);
  EXPECT_NEAR(ratio_slow / ratio_fast, 1.0, 1e-6);
}

TEST(NormalImpact, RefusesNonPositiveInputs) {
  const ContactLaw law = law_with_restitution(0.9);
  EXPECT_THROW(normal_impact(law, 0.0, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(normal_impact(law, 1e-3, -1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(normal_impact(law, 1e-3, 1.0, 0.0), std::invalid_argument);
}
