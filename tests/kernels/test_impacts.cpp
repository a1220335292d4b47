// Single impacts against the analytic Hertz solution, restitution, oblique impacts (paper section 2.2 test).
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "scenes.hpp"

using namespace millsound::kernels;
using millsound::kernels::test::elastic_config;

namespace {

constexpr double kRadius = 6.35e-3;
constexpr double kSpeed = 1.0;  // impact speed, m/s

struct ImpactResult {
  double peak_force = 0.0, max_overlap = 0.0, duration = 0.0, speed_out = 0.0;
  double t_start = -1.0, t_end = -1.0;
  Vec3 v_out, w_out;
  double max_friction_ratio = 0.0;  // max |F_t| / (mu |F_n|) during contact
  double peak_tangential_force = 0.0;
};

/// Crossing time of gap(t) through 0 between two steps, linear interpolation (O(dt^2) near a crossing where
/// the gap changes linearly at the impact speed).
double crossing(double t0, double g0, double t1, double g1) { return t0 + (t1 - t0) * g0 / (g0 - g1); }

/// Steps `e` through one contact whose signed gap is gap_of(particles) (gap0 before the first step): start
/// and end times interpolated at the gap's zero crossings, the largest overlap, `in_contact(particles)` on
/// every step in contact; at most 20 contact durations, then two more steps so the ball is clear.
template <class GapOf, class InContact>
void track_contact(Engine& e, double steps_per_contact, double gap0, ImpactResult& r, GapOf&& gap_of,
                   InContact&& in_contact) {
  double t_prev = 0.0, g_prev = gap0;
  bool in = false;
  for (int s = 0; s < 20 * static_cast<int>(steps_per_contact); ++s) {
    e.step(1);
    const ParticleView v = e.particles();
    const double gap = gap_of(v);
    if (gap < 0.0) {
      if (!in) r.t_start = crossing(t_prev, g_prev, e.time_s(), gap);
      in = true;
      r.max_overlap = std::max(r.max_overlap, -gap);
      in_contact(v);
    } else if (in) {
      r.t_end = crossing(t_prev, g_prev, e.time_s(), gap);
      break;
    }
    t_prev = e.time_s();
    g_prev = gap;
  }
  e.step(2);
  r.duration = r.t_end - r.t_start;
}

/// Sphere onto the plane y = 0 with normal speed v_n (and tangential v_t along x), dt = t_c / steps.
ImpactResult plane_impact(EngineConfig c, double v_n, double v_t, double steps_per_contact) {
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  c.dt_s = hertz_contact_duration(e_star, kRadius, m, v_n) / steps_per_contact;
  c.planes = {PlaneWall{{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {}}};
  const double gap0 = 2.0 * v_n * c.dt_s;
  std::vector<ParticleInit> p = {{{0.0, kRadius + gap0, 0.0}, {v_t, -v_n, 0.0}, {}, 0.0}};
  Engine e(c, p);
  ImpactResult r;
  track_contact(
      e, steps_per_contact, gap0, r, [](const ParticleView& v) { return v.y[0] - kRadius; },
      [&](const ParticleView& v) {
        r.peak_force = std::max(r.peak_force, v.fy[0]);
        r.peak_tangential_force = std::max(r.peak_tangential_force, std::fabs(v.fx[0]));
        if (c.particle_material.friction > 0.0)
          r.max_friction_ratio = std::max(r.max_friction_ratio, std::fabs(v.fx[0]) / (c.wall_material.friction * std::fabs(v.fy[0])));
      });
  const ParticleView v = e.particles();
  r.v_out = v.velocity(0);
  r.w_out = v.angular_velocity(0);
  r.speed_out = v.vy[0];
  return r;
}

/// Two spheres approaching along x at relative speed v.
ImpactResult pair_impact(EngineConfig c, double v, double steps_per_contact) {
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double e_star = effective_modulus(c.particle_material, c.particle_material);
  c.dt_s = hertz_contact_duration(e_star, 0.5 * kRadius, 0.5 * m, v) / steps_per_contact;
  const double gap0 = 2.0 * v * c.dt_s;
  std::vector<ParticleInit> p = {{{-kRadius - 0.5 * gap0, 0.0, 0.0}, {0.5 * v, 0.0, 0.0}, {}, 0.0},
                                 {{kRadius + 0.5 * gap0, 0.0, 0.0}, {-0.5 * v, 0.0, 0.0}, {}, 0.0}};
  Engine e(c, p);
  ImpactResult r;
  track_contact(
      e, steps_per_contact, gap0, r,
      [&](const ParticleView& pv) { return pv.x[e.index_of(1)] - pv.x[e.index_of(0)] - 2.0 * kRadius; },
      [&](const ParticleView& pv) { r.peak_force = std::max(r.peak_force, std::fabs(pv.fx[e.index_of(0)])); });
  const ParticleView pv = e.particles();
  r.speed_out = pv.vx[e.index_of(1)] - pv.vx[e.index_of(0)];  // separating relative speed
  return r;
}

}  // namespace

// Tolerance 1 % (issue 2): at 50 steps per contact velocity Verlet's error in a smooth Hertz pulse is
// O((pi dt / t_c)^2) ~ 0.4 %; the peak is sampled within dt/2 of the maximum (relative error ~ 5e-4).
TEST(HertzImpact, ElasticSpherePlaneMatchesAnalytic) {
  const EngineConfig c = elastic_config();
  const ImpactResult r = plane_impact(c, kSpeed, 0.0, 50.0);
  const double m = sphere_mass(kRadius, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  EXPECT_NEAR(r.peak_force / hertz_peak_force(e_star, kRadius, m, kSpeed), 1.0, 0.01);
  EXPECT_NEAR(r.max_overlap / hertz_max_overlap(e_star, kRadius, m, kSpeed), 1.0, 0.01);
  EXPECT_NEAR(r.duration / hertz_contact_duration(e_star, kRadius, m, kSpeed), 1.0, 0.01);
  EXPECT_NEAR(r.speed_out / kSpeed, 1.0, 0.01);  // elastic: all the energy comes back
}

TEST(HertzImpact, ElasticSphereSphereMatchesAnalytic) {
  const EngineConfig c = elastic_config();
  const ImpactResult r = pair_impact(c, kSpeed, 50.0);
  const double m = sphere_mass(kRadius, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.particle_material);
  const double r_star = 0.5 * kRadius, m_star = 0.5 * m;
  EXPECT_NEAR(r.peak_force / hertz_peak_force(e_star, r_star, m_star, kSpeed), 1.0, 0.01);
  EXPECT_NEAR(r.max_overlap / hertz_max_overlap(e_star, r_star, m_star, kSpeed), 1.0, 0.01);
  EXPECT_NEAR(r.duration / hertz_contact_duration(e_star, r_star, m_star, kSpeed), 1.0, 0.01);
}

// Tolerance 2 % (issue 2). The Tsuji/LIGGGHTS damping gives the requested e exactly in the continuous
// model (gamma ~ delta^{1/4} makes e independent of speed); the remaining error is the time discretisation
// at 50 steps per contact.
class Restitution : public ::testing::TestWithParam<double> {};

TEST_P(Restitution, SpherePlaneAchievesRequestedE) {
  EngineConfig c = elastic_config();
  c.particle_material.restitution = c.wall_material.restitution = GetParam();
  const ImpactResult r = plane_impact(c, kSpeed, 0.0, 50.0);
  EXPECT_NEAR(r.speed_out / kSpeed / GetParam(), 1.0, 0.02);
}

TEST_P(Restitution, SphereSphereAchievesRequestedE) {
  EngineConfig c = elastic_config();
  c.particle_material.restitution = c.wall_material.restitution = GetParam();
  const ImpactResult r = pair_impact(c, kSpeed, 50.0);
  EXPECT_NEAR(r.speed_out / kSpeed / GetParam(), 1.0, 0.02);
}

INSTANTIATE_TEST_SUITE_P(Kernels, Restitution, ::testing::Values(0.3, 0.5, 0.9));

TEST(HertzImpact, RawViscousDampingCoefficientIsReadAsNewtonSecondPerMetre) {
  // normal_damping_coefficient is gamma_n in N s/m: F_n = k delta^{3/2} + gamma_n d(delta)/dt. Check against
  // that ODE integrated with RK4 at t_c/20000 (tolerance 1 %: 50 steps per contact). Table 2's 1e-6 N s/m
  // dissipates ~gamma v^2 t_c = 1.3e-10 J of 4e-3 J: e = 1 to 1e-6.
  EngineConfig c = elastic_config();
  c.particle_material.normal_damping_coefficient = 1e-6;
  c.wall_material.normal_damping_coefficient = 1e-6;
  EXPECT_NEAR(plane_impact(c, kSpeed, 0.0, 50.0).speed_out / kSpeed, 1.0, 1e-4);
  const double gamma = 20.0;
  c.wall_material.normal_damping_coefficient = gamma;
  const double e_engine = plane_impact(c, kSpeed, 0.0, 50.0).speed_out / kSpeed;
  const double m = sphere_mass(kRadius, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  const double h = hertz_contact_duration(e_star, kRadius, m, kSpeed) / 20000.0;
  double d = 0.0, u = kSpeed;  // overlap and approach speed
  auto acc = [&](double dd, double uu) { return -(hertz_normal_force(e_star, kRadius, std::max(dd, 0.0)) + gamma * uu) / m; };
  while (d >= 0.0) {
    const double k1d = u, k1u = acc(d, u);
    const double k2d = u + 0.5 * h * k1u, k2u = acc(d + 0.5 * h * k1d, u + 0.5 * h * k1u);
    const double k3d = u + 0.5 * h * k2u, k3u = acc(d + 0.5 * h * k2d, u + 0.5 * h * k2u);
    const double k4d = u + h * k3u, k4u = acc(d + h * k3d, u + h * k3u);
    d += h / 6 * (k1d + 2 * k2d + 2 * k3d + k4d);
    u += h / 6 * (k1u + 2 * k2u + 2 * k3u + k4u);
  }
  EXPECT_LT(-u / kSpeed, 0.9);  // clearly damped
  EXPECT_NEAR(e_engine / (-u / kSpeed), 1.0, 0.01);
}

TEST(ObliqueImpact, SlidingTangentialImpulseIsMuTimesNormalImpulse) {
  // v_t / v_n = 5 is far beyond the gross-sliding bound (7/2) mu (1 + e) = 2.1 (Maw, Barber & Fawcett),
  // and the Mindlin spring reaches mu F_n in the first step (trial/limit = 6 G* v_t/(mu E* v_n) ~ 40), so
  // the contact slides throughout: J_t = mu J_n. Tolerance 1 %: time discretisation at 50 steps per contact.
  EngineConfig c = elastic_config();
  c.particle_material.friction = c.wall_material.friction = 0.3;
  const ImpactResult r = plane_impact(c, kSpeed, 5.0 * kSpeed, 50.0);
  const double normal_impulse = r.v_out.y + kSpeed;        // per unit mass
  const double tangential_impulse = 5.0 * kSpeed - r.v_out.x;
  EXPECT_NEAR(tangential_impulse / (0.3 * normal_impulse), 1.0, 0.01);
}

TEST(ObliqueImpact, StickingFollowsMindlinNoSlipSpring) {
  // Check: for a small tangential speed (v_t = 0.05 v_n, mu = 0.3) the contact never slides (|F_t| < mu F_n
  // throughout) and the tangential motion is Mindlin's no-slip spring k_t = 8 G* sqrt(R delta) acting on the
  // contact-point slip u_t with reduced mass m/(1 + m R^2/I) = 2m/7. We integrate those continuous equations
  // (normal Hertz + tangential spring) with RK4 at t_c/20000 and compare the peak tangential force and the
  // final contact-point tangential velocity. Why: this isolates the incremental spring, the rotation coupling
  // and the history bookkeeping, which the sliding test (force pinned at mu F_n) cannot see. For steel the
  // tangential oscillation (1.72x the normal frequency) completes about one cycle per contact, so u_t comes
  // back near +v_t. Tolerance 2 % of v_t and of the peak: 50 steps per contact with the spring advanced by
  // the half-step slip velocity.
  EngineConfig c = elastic_config();
  c.particle_material.friction = c.wall_material.friction = 0.3;
  const double v_t = 0.05 * kSpeed;
  const ImpactResult r = plane_impact(c, kSpeed, v_t, 50.0);
  EXPECT_LT(r.max_friction_ratio, 1.0);
  const double u_t_out = r.v_out.x + kRadius * r.w_out.z;  // contact-point tangential velocity

  // continuous model
  const double m = sphere_mass(kRadius, 7800.0), inertia = sphere_inertia(m, kRadius);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  const double g_star = effective_shear_modulus(c.particle_material, c.wall_material);
  struct S { double d, un, xi, ut, vx; };
  auto deriv = [&](const S& s) {
    const double d = std::max(s.d, 0.0);
    const double fn = hertz_normal_force(e_star, kRadius, d);
    const double ft = -tangential_stiffness(g_star, std::sqrt(kRadius * d)) * s.xi;
    return S{s.un, -fn / m, s.ut, ft * (1.0 / m + kRadius * kRadius / inertia), ft / m};
  };
  const double tc = hertz_contact_duration(e_star, kRadius, m, kSpeed);
  const double h = tc / 20000.0;
  S s{0.0, kSpeed, 0.0, v_t, v_t};
  double peak_ft = 0.0;
  auto add = [](const S& a, const S& b, double k) {
    return S{a.d + k * b.d, a.un + k * b.un, a.xi + k * b.xi, a.ut + k * b.ut, a.vx + k * b.vx};
  };
  while (true) {
    const S k1 = deriv(s), k2 = deriv(add(s, k1, 0.5 * h)), k3 = deriv(add(s, k2, 0.5 * h)), k4 = deriv(add(s, k3, h));
    const S next{s.d + h / 6 * (k1.d + 2 * k2.d + 2 * k3.d + k4.d), s.un + h / 6 * (k1.un + 2 * k2.un + 2 * k3.un + k4.un),
                 s.xi + h / 6 * (k1.xi + 2 * k2.xi + 2 * k3.xi + k4.xi), s.ut + h / 6 * (k1.ut + 2 * k2.ut + 2 * k3.ut + k4.ut),
                 s.vx + h / 6 * (k1.vx + 2 * k2.vx + 2 * k3.vx + k4.vx)};
    s = next;
    peak_ft = std::max(peak_ft, tangential_stiffness(g_star, std::sqrt(kRadius * std::max(s.d, 0.0))) * std::fabs(s.xi));
    if (s.d < 0.0) break;
  }
  EXPECT_NEAR((u_t_out - s.ut) / v_t, 0.0, 0.02);
  EXPECT_NEAR(r.peak_tangential_force / peak_ft, 1.0, 0.02);
}

TEST(HertzImpact, WallEventsReportOnsetDurationAndPeak) {
  EngineConfig c = elastic_config();
  c.record_wall_events = true;
  const double m = sphere_mass(kRadius, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  const double tc = hertz_contact_duration(e_star, kRadius, m, kSpeed);
  c.dt_s = tc / 50.0;
  c.planes = {PlaneWall{{0.0, 0.0, 0.0}, {0.0, 1.0, 0.0}, {}}};
  const double gap0 = 2.5 * kSpeed * c.dt_s;  // touches at t = 2.5 dt
  std::vector<ParticleInit> p = {{{0.0, kRadius + gap0, 0.0}, {0.0, -kSpeed, 0.0}, {}, 0.0}};
  Engine e(c, p);
  std::vector<WallContactOnset> onsets;
  std::vector<WallContactEnd> ends;
  for (int s = 0; s < 200; ++s) {
    e.step(1);
    onsets.insert(onsets.end(), e.wall_contact_onsets().begin(), e.wall_contact_onsets().end());
    ends.insert(ends.end(), e.wall_contact_ends().begin(), e.wall_contact_ends().end());
  }
  ASSERT_EQ(onsets.size(), 1u);
  ASSERT_EQ(ends.size(), 1u);
  EXPECT_EQ(onsets[0].wall, 0);
  EXPECT_EQ(e.wall_info(0).kind, WallKind::plane);
  // onset interpolated from overlap / approach speed: exact for a constant approach speed (no gravity), so
  // only rounding (1e-9 of dt) remains
  EXPECT_NEAR(onsets[0].t_onset_s, 2.5 * c.dt_s, 1e-9 * c.dt_s);
  EXPECT_NEAR(onsets[0].normal_speed_m_s, kSpeed, 1e-9);
  EXPECT_NEAR(onsets[0].contact_point_m.y, 0.0, 1e-12);
  // duration and peak force within 1 % of Hertz (same reasoning as the impact tests)
  EXPECT_NEAR(ends[0].duration_s / tc, 1.0, 0.01);
  EXPECT_NEAR(ends[0].peak_normal_force_n / hertz_peak_force(e_star, kRadius, m, kSpeed), 1.0, 0.01);
}
