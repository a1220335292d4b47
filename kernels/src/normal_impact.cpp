// normal_impact(): m* d^2(delta)/dt^2 = -F_n(delta, d delta/dt) with the kernels' normal law, classical RK4.
#include "millsound/kernels/normal_impact.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace millsound::kernels {
namespace {

/// F_n of hertz_mindlin_contact for overlap delta and approach rate u = d delta/dt (the relative velocity of
/// i against the normal from j to i is -u).
double normal_force(const ContactLaw& law, double r_star, double m_star, double delta, double u) {
  if (delta <= 0.0) return 0.0;
  ContactGeometry g;
  g.normal = {0.0, 0.0, 1.0};
  g.overlap_m = delta;
  g.effective_radius_m = r_star;
  g.effective_mass_kg = m_star;
  g.relative_velocity_m_s = {0.0, 0.0, -u};
  Vec3 unused_history;
  return hertz_mindlin_contact<false, false, true>(law, g, unused_history, 0.0).normal_force_n;
}

}  // namespace

NormalImpact normal_impact(const ContactLaw& law, double effective_radius_m, double effective_mass_kg,
                           double impact_speed_m_s) {
  if (!(effective_radius_m > 0.0) || !(effective_mass_kg > 0.0) || !(impact_speed_m_s > 0.0))
    throw std::invalid_argument("normal_impact: effective radius (" + std::to_string(effective_radius_m) + " m), mass (" +
                                std::to_string(effective_mass_kg) + " kg) and impact speed (" +
                                std::to_string(impact_speed_m_s) + " m/s) must be > 0");
  const double r = effective_radius_m, m = effective_mass_kg;
  const double t_hertz = hertz_contact_duration(law.effective_modulus_pa, r, m, impact_speed_m_s);
  const double h = t_hertz / kNormalImpactSteps;
  // state (delta, u); d delta/dt = u, du/dt = -F/m*
  auto accel = [&](double delta, double u) { return -normal_force(law, r, m, delta, u) / m; };
  NormalImpact out;
  double delta = 0.0, u = impact_speed_m_s, t = 0.0;
  // damping only lengthens the contact at the restitutions the scenes allow (e >= 0.01: < 2.5 Hertz durations)
  const long max_steps = 100L * kNormalImpactSteps;
  for (long step = 0; step < max_steps; ++step) {
    const double k1d = u, k1u = accel(delta, u);
    const double k2d = u + 0.5 * h * k1u, k2u = accel(delta + 0.5 * h * k1d, u + 0.5 * h * k1u);
    const double k3d = u + 0.5 * h * k2u, k3u = accel(delta + 0.5 * h * k2d, u + 0.5 * h * k2u);
    const double k4d = u + h * k3u, k4u = accel(delta + h * k3d, u + h * k3u);
    const double next_delta = delta + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
    const double next_u = u + h / 6.0 * (k1u + 2.0 * k2u + 2.0 * k3u + k4u);
    if (next_delta <= 0.0 && step > 0) {  // separation within this step: interpolate delta linearly to 0
      const double f = delta / (delta - next_delta);
      out.duration_s = t + f * h;
      out.restitution = -(u + f * (next_u - u)) / impact_speed_m_s;
      return out;
    }
    delta = next_delta;
    u = next_u;
    t += h;
    out.max_overlap_m = std::max(out.max_overlap_m, delta);
    out.peak_force_n = std::max(out.peak_force_n, normal_force(law, r, m, delta, u));
  }
  throw std::invalid_argument("normal_impact: the contact did not end within 100 Hertz durations (restitution " +
                              std::to_string(law.damping_ratio) + " as damping ratio; raw damping " +
                              std::to_string(law.raw_normal_damping) + " N s/m): the damping is too strong for a rebound");
}

}  // namespace millsound::kernels
