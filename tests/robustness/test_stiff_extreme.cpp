// Stiff and extreme cases at engine level (issue 6): each either runs stably (energy and overlap within the
// stated bounds, no NaN) or stops at once with a message naming the limit and the fix. Small scenes: one
// ball on a plane, two balls, one ball in a cylinder; each test runs well under a second.
#include <cmath>
#include <cstdio>
#include <limits>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"

namespace {

using namespace millsound::kernels;

constexpr double kRadius = 6.35e-3;  // 12.7 mm ball (paper Table 2)

Material steel(double youngs_pa, double restitution, double friction) {
  Material m;
  m.youngs_modulus_pa = youngs_pa;
  m.restitution = restitution;
  m.friction = friction;
  m.rolling_friction = 0.0;
  return m;
}

/// One ball above the plane y = 0 (normal +y), no gravity, approaching at (vt, -vn).
EngineConfig plane_config(const Material& m, double dt_rayleigh_fraction) {
  EngineConfig c;
  c.particle_material = m;
  c.wall_material = m;
  c.particle_radius_m = kRadius;
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  c.dt_s = 0.0;
  c.dt_rayleigh_fraction = dt_rayleigh_fraction;
  c.domain.lo = {-1.0, -0.05, -0.05};
  c.domain.hi = {1.0, 1.0, 0.05};
  c.planes.push_back(PlaneWall{});
  return c;
}

struct ImpactResult {
  double peak_force_n = 0.0;
  double duration_s = 0.0;
  double max_overlap_ratio = 0.0;
  Vec3 v_out{};
  Vec3 w_out{};
  double tangential_impulse = 0.0, normal_impulse = 0.0;
  bool finite = true;
};

/// Runs the plane impact until the ball has left the contact (bounded: 20 Hertz durations).
ImpactResult plane_impact(const EngineConfig& c, double vn, double vt = 0.0) {
  const double gap = 0.2 * vn * c.dt_s + 1e-9;  // contact starts within the first step or so
  ParticleInit p{{0.0, kRadius + gap, 0.0}, {vt, -vn, 0.0}, {}, 0.0};
  Engine e(c, {&p, 1});
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double tc = hertz_contact_duration(effective_modulus(c.particle_material, c.wall_material), kRadius, m, vn);
  const auto max_steps = static_cast<StepCount>(20.0 * tc / e.dt_s()) + 50;
  ImpactResult r;
  bool touched = false;
  for (StepCount s = 0; s < max_steps; ++s) {
    e.step();
    const auto v = e.particles();
    const double fy = v.fy[0], fx = v.fx[0];
    r.finite = r.finite && std::isfinite(fy) && std::isfinite(v.y[0]) && std::isfinite(v.vy[0]);
    r.max_overlap_ratio = std::max(r.max_overlap_ratio, e.monitors().max_overlap_ratio);
    // In contact while the ball overlaps the plane (y < R). The force alone is no test: the unclamped
    // Tsuji damping turns it attractive (fy < 0) late in the contact, and stopping there overstates e.
    if (v.y[0] < kRadius) {
      touched = true;
      r.peak_force_n = std::max(r.peak_force_n, fy);
      r.duration_s += e.dt_s();
      r.normal_impulse += fy * e.dt_s();
      r.tangential_impulse += std::fabs(fx) * e.dt_s();
    } else if (touched) {
      break;
    }
  }
  const auto v = e.particles();
  r.v_out = v.velocity(0);
  r.w_out = v.angular_velocity(0);
  return r;
}

double steps_per_contact(const EngineConfig& c, double vn) {
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  return hertz_contact_duration(effective_modulus(c.particle_material, c.wall_material), kRadius, m, vn) /
         (c.dt_rayleigh_fraction * rayleigh_time(kRadius, c.particle_material));
}

TEST(StiffExtreme, RealSteelStiffnessRunsStablyAndMatchesHertz) {
  // E = 2.1e11 Pa: the Rayleigh time drops to 6.6 us and the default dt = 0.2 T_R follows it; the 1.2 m/s
  // impact spans ~32 steps, so sampling the peak misses at most 1 - cos(pi/32) = 0.5 %: tolerance 2 %.
  const EngineConfig c = plane_config(steel(2.1e11, 1.0, 0.0), 0.2);
  ASSERT_GT(steps_per_contact(c, 1.2), 25.0);
  const ImpactResult r = plane_impact(c, 1.2);
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double es = effective_modulus(c.particle_material, c.wall_material);
  EXPECT_TRUE(r.finite);
  EXPECT_NEAR(r.peak_force_n / hertz_peak_force(es, kRadius, m, 1.2), 1.0, 0.02);
  EXPECT_NEAR(r.duration_s / hertz_contact_duration(es, kRadius, m, 1.2), 1.0, 0.05);  // +-1 step of 32 = 3 %
  EXPECT_NEAR(r.v_out.y / 1.2, 1.0, 0.01);  // elastic: symplectic Verlet returns the energy to < 1 %
  EXPECT_LT(r.max_overlap_ratio, 0.01);
}

TEST(StiffExtreme, TenMetrePerSecondImpactRunsStably) {
  // Table 2 steel (E = 1.5e10) at 10 m/s: delta_max/R = 0.043, below the 0.05 guard; ~16 steps per contact
  // at dt = 0.2 T_R (peak sampling error <= 1 - cos(pi/16) = 1.9 %, integration error comparable): 5 %.
  const EngineConfig c = plane_config(steel(1.5e10, 1.0, 0.0), 0.2);
  const ImpactResult r = plane_impact(c, 10.0);
  const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double es = effective_modulus(c.particle_material, c.wall_material);
  EXPECT_TRUE(r.finite);
  EXPECT_NEAR(r.peak_force_n / hertz_peak_force(es, kRadius, m, 10.0), 1.0, 0.05);
  EXPECT_NEAR(r.v_out.y / 10.0, 1.0, 0.02);
  EXPECT_LT(r.max_overlap_ratio, 0.05);
  EXPECT_NEAR(r.max_overlap_ratio, hertz_max_overlap(es, kRadius, m, 10.0) / kRadius, 0.004);
}

TEST(StiffExtreme, TenMetrePerSecondRefusedWhenDeclaredAndTooFewStepsPerContact) {
  // Declaring the impact speed makes the engine check the steps per contact: at 0.2 T_R a 10 m/s
  // ball-ball contact has 14 steps, so asking for >= 20 refuses construction with the dt to use.
  EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.3), 0.2);
  c.max_impact_speed_m_s = 10.0;
  c.min_steps_per_contact = 20.0;
  try {
    Engine e(c);
    FAIL() << "a dt giving < 20 steps per 10 m/s contact was accepted";
  } catch (const std::invalid_argument& ex) {
    const std::string what = ex.what();
    EXPECT_NE(what.find("max_impact_speed_m_s"), std::string::npos) << what;
    EXPECT_NE(what.find("use dt_s <="), std::string::npos) << what;
  }
}

TEST(StiffExtreme, RestitutionExtremes) {
  // e = 1.0: no damping term at all (the undamped variant); the rebound returns the speed to 1 %.
  {
    const ImpactResult r = plane_impact(plane_config(steel(1.5e10, 1.0, 0.0), 0.1), 1.2);
    EXPECT_TRUE(r.finite);
    EXPECT_NEAR(r.v_out.y / 1.2, 1.0, 0.01);
  }
  // e = 0.1 and 0.3: heavy damping runs stably and gives the requested restitution. The Tsuji/LIGGGHTS
  // damping gamma ~ delta^{1/4} makes e exact in the continuous Hertz model; tolerance 2 % (issue 2) for
  // the time discretisation at ~48 steps per contact (dt = 0.1 T_R), 5 % at e = 0.1.
  const ImpactResult low = plane_impact(plane_config(steel(1.5e10, 0.1, 0.0), 0.1), 1.2);
  const ImpactResult mid = plane_impact(plane_config(steel(1.5e10, 0.3, 0.0), 0.1), 1.2);
  EXPECT_TRUE(low.finite);
  EXPECT_GT(low.v_out.y, 0.0) << "ball must leave the plane";
  EXPECT_NEAR(low.v_out.y / 1.2 / 0.1, 1.0, 0.05);  // e = 0.1: the heavily damped pulse is sharper, 3.2 % measured
  EXPECT_NEAR(mid.v_out.y / 1.2 / 0.3, 1.0, 0.02);
  EXPECT_LT(low.max_overlap_ratio, 0.01);
  std::printf("[ measured ] restitution requested 0.1 -> %.4f, 0.3 -> %.4f\n", low.v_out.y / 1.2, mid.v_out.y / 1.2);
}

TEST(StiffExtreme, HugeCoordinateOnAPeriodicAxisIsAGuardErrorNotAHang) {
  // found by fuzzing: z = 1e20 on a periodic axis used to loop forever in the wrap (one period per pass)
  EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.0), 0.1);
  c.domain.periodic = {false, false, true};
  ParticleInit p{{0.0, 0.5, 1e20}, {}, {}, 0.0};
  EXPECT_THROW(Engine(c, {&p, 1}), NumericalError);
}

TEST(StiffExtreme, FrictionExtremes) {
  // mu = 0: the oblique impact leaves the tangential velocity and spin untouched (no tangential force at all).
  // mu = 1: the tangential impulse never exceeds mu x normal impulse (Coulomb), and no energy is gained.
  const double vn = 1.0, vt = 1.0;
  {
    const EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.0), 0.1);
    const ImpactResult r = plane_impact(c, vn, vt);
    EXPECT_TRUE(r.finite);
    EXPECT_EQ(r.v_out.x, vt);
    EXPECT_EQ(r.w_out.z, 0.0);
  }
  {
    const EngineConfig c = plane_config(steel(1.5e10, 0.9, 1.0), 0.1);
    const ImpactResult r = plane_impact(c, vn, vt);
    EXPECT_TRUE(r.finite);
    EXPECT_LE(r.tangential_impulse, 1.0 * r.normal_impulse * (1.0 + 1e-9));
    const double m = sphere_mass(kRadius, c.particle_material.density_kg_m3);
    const double inertia = sphere_inertia(m, kRadius);
    const double ke_in = 0.5 * m * (vn * vn + vt * vt);
    const double ke_out = 0.5 * m * (r.v_out.x * r.v_out.x + r.v_out.y * r.v_out.y) +
                          0.5 * inertia * r.w_out.z * r.w_out.z;
    EXPECT_LT(ke_out, ke_in);
    EXPECT_LT(r.v_out.x, vt);  // friction slowed the sliding
  }
}

TEST(StiffExtreme, TimeStepAtTheLimitIsAcceptedAndBeyondIsRefusedWithTheFix) {
  const Material m = steel(2.1e11, 0.9, 0.3);
  EngineConfig c = plane_config(m, 0.25);  // exactly max_dt_rayleigh_fraction
  EXPECT_NO_THROW(Engine{c});
  const ImpactResult r = plane_impact(c, 1.2);
  EXPECT_TRUE(r.finite);
  EXPECT_GT(r.v_out.y, 0.0);
  EXPECT_LT(r.max_overlap_ratio, 0.01);

  c.dt_s = 0.2501 * rayleigh_time(kRadius, m);
  try {
    Engine e(c);
    FAIL() << "dt beyond the Rayleigh limit was accepted";
  } catch (const std::invalid_argument& ex) {
    const std::string what = ex.what();
    EXPECT_NE(what.find("too large"), std::string::npos) << what;
    EXPECT_NE(what.find("Rayleigh"), std::string::npos) << what;
    EXPECT_NE(what.find("dt_s = "), std::string::npos) << "a value to use is suggested: " << what;
  }
}

TEST(StiffExtreme, BallCrossingTheShellInOneStepIsCaught) {
  // A ball inside a cylinder moving outward so fast that one step carries it through the shell: the escape
  // or overlap guard must stop the run at that step, naming the particle and the quantity.
  EngineConfig c;
  c.particle_material = steel(1.5e10, 0.9, 0.3);
  c.wall_material = c.particle_material;
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  c.cylinder = CylinderWall{};
  c.cylinder->radius_m = 0.1;
  c.domain.lo = {-0.12, -0.12, 0.0};
  c.domain.hi = {0.12, 0.12, 0.0508};
  c.domain.periodic = {false, false, true};
  Engine probe(c);
  const double dt = probe.dt_s();
  const double speed = 4.0 * kRadius / dt;  // two diameters per step
  ParticleInit p{{0.1 - 2.0 * kRadius, 0.0, 0.025}, {speed, 0.0, 0.0}, {}, 0.0};
  Engine e(c, {&p, 1});
  try {
    e.step(3);
    FAIL() << "a ball through the shell in one step went unnoticed; x = " << e.particles().x[0];
  } catch (const NumericalError& ex) {
    EXPECT_EQ(ex.particle, 0u);
    EXPECT_LE(ex.step, 2u);
    EXPECT_FALSE(ex.quantity.empty());
    EXPECT_NE(std::string(ex.what()).find("dt_s"), std::string::npos) << "the fix is named: " << ex.what();
  }
}

TEST(StiffExtreme, BallThroughAPlaneInOneStepIsCaught) {
  EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.0), 0.2);
  Engine probe(c);
  const double speed = 4.0 * kRadius / probe.dt_s();
  ParticleInit p{{0.0, 1.5 * kRadius, 0.0}, {0.0, -speed, 0.0}, {}, 0.0};
  Engine e(c, {&p, 1});
  try {
    e.step(3);
    FAIL() << "a ball through the plane in one step went unnoticed; y = " << e.particles().y[0];
  } catch (const NumericalError& ex) {
    EXPECT_EQ(ex.particle, 0u);
    EXPECT_LE(ex.step, 2u);
  }
}

// ---- run-time guards: step, particle, quantity --------------------------------------------------------

TEST(RuntimeGuards, OverlappingInitialPositionsAreReported) {
  // Two balls placed with delta/R = 0.2 (4x the guard's 0.05): refused at insertion or stopped at step 1.
  EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.3), 0.2);
  c.planes.clear();
  const ParticleInit p[2] = {{{0.0, 0.5, 0.0}, {}, {}, 0.0}, {{1.8 * kRadius, 0.5, 0.0}, {}, {}, 0.0}};
  try {
    Engine e(c, p);
    e.step(1);
    FAIL() << "overlapping initial positions went unnoticed";
  } catch (const NumericalError& ex) {
    EXPECT_LE(ex.step, 1u);
    EXPECT_TRUE(ex.particle == 0u || ex.particle == 1u);
    EXPECT_NE(ex.quantity.find("overlap"), std::string::npos) << ex.quantity;
    EXPECT_NEAR(ex.value, 0.2, 1e-9);
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("overlap"), std::string::npos) << ex.what();
  }
}

TEST(RuntimeGuards, NonFiniteInputIsRefusedOrStoppedAtOnce) {
  EngineConfig c = plane_config(steel(1.5e10, 0.9, 0.3), 0.2);
  const ParticleInit bad{{0.0, std::numeric_limits<double>::quiet_NaN(), 0.0}, {}, {}, 0.0};
  EXPECT_THROW(Engine(c, {&bad, 1}), std::invalid_argument);
  const ParticleInit fast{{0.0, 0.5, 0.0}, {std::numeric_limits<double>::infinity(), 0.0, 0.0}, {}, 0.0};
  EXPECT_THROW(Engine(c, {&fast, 1}), std::invalid_argument);
  // NaN gravity: refused by validation, or the first step stops with the NaN guard
  c.gravity_m_s2.y = std::numeric_limits<double>::quiet_NaN();
  const ParticleInit ok{{0.0, 0.5, 0.0}, {}, {}, 0.0};
  try {
    Engine e(c, {&ok, 1});
    e.step(1);
    FAIL() << "NaN gravity produced no error; y = " << e.particles().y[0];
  } catch (const NumericalError& ex) {
    EXPECT_EQ(ex.particle, 0u);
    EXPECT_LE(ex.step, 1u);
    EXPECT_NE(ex.quantity.find("NaN"), std::string::npos) << ex.quantity;
  } catch (const std::invalid_argument& ex) {
    EXPECT_NE(std::string(ex.what()).find("gravity"), std::string::npos) << ex.what();
  }
}

TEST(RuntimeGuards, ParticleOutsideTheShellIsReportedAsEscaped) {
  EngineConfig c;
  c.gravity_m_s2 = {0.0, -9.81, 0.0};
  c.cylinder = CylinderWall{};
  c.cylinder->radius_m = 0.1;
  c.domain.lo = {-0.2, -0.2, 0.0};
  c.domain.hi = {0.2, 0.2, 0.0508};
  c.domain.periodic = {false, false, true};
  const ParticleInit p[2] = {{{0.0, 0.0, 0.02}, {}, {}, 0.0}, {{0.0, -0.15, 0.02}, {}, {}, 0.0}};
  try {
    Engine e(c, p);
    e.step(2);
    FAIL() << "a particle 5 cm outside the shell went unnoticed";
  } catch (const NumericalError& ex) {
    EXPECT_EQ(ex.particle, 1u);
    EXPECT_LE(ex.step, 1u);
    EXPECT_NE(ex.quantity.find("escaped"), std::string::npos) << ex.quantity;
  }
}

}  // namespace
