// The energy-growth guard and the Hertz dt-convergence study (kernels/energy.hpp, drum/plate.hpp).
#include <cmath>

#include <gtest/gtest.h>

#include "millsound/drum/plate.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/energy.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"

namespace {

using namespace millsound;
using kernels::EngineConfig;
using kernels::ParticleInit;

constexpr double kRadius = 6.35e-3;

/// Elastic, frictionless balls in a closed box (planes on all six sides), gravity on.
EngineConfig closed_box(double dt_fraction, double max_fraction) {
  EngineConfig c;
  c.particle_material.restitution = 1.0;
  c.particle_material.friction = 0.0;
  c.particle_material.rolling_friction = 0.0;
  c.wall_material = c.particle_material;
  c.particle_radius_m = kRadius;
  c.dt_rayleigh_fraction = dt_fraction;
  c.max_dt_rayleigh_fraction = max_fraction;
  c.max_overlap_ratio = 0.5;
  const double h = 0.05;
  c.domain.lo = {-h - 0.01, -h - 0.01, -h - 0.01};
  c.domain.hi = {h + 0.01, h + 0.01, h + 0.01};
  for (int a = 0; a < 3; ++a)
    for (double sign : {-1.0, 1.0}) {
      kernels::PlaneWall p;
      double pt[3] = {0, 0, 0}, n[3] = {0, 0, 0};
      pt[a] = sign * h;
      n[a] = -sign;
      p.point_m = {pt[0], pt[1], pt[2]};
      p.normal = {n[0], n[1], n[2]};
      c.planes.push_back(p);
    }
  return c;
}

std::vector<ParticleInit> gas(int per_axis, double speed) {
  std::vector<ParticleInit> out;
  const double a = 0.09 / per_axis;
  unsigned k = 0;
  for (int i = 0; i < per_axis; ++i)
    for (int j = 0; j < per_axis; ++j)
      for (int l = 0; l < per_axis; ++l, ++k) {
        const double s = speed * (1.0 + 0.1 * std::sin(1.7 * k));
        out.push_back({{-0.045 + (i + 0.5) * a, -0.045 + (j + 0.5) * a, -0.045 + (l + 0.5) * a},
                       {s * std::sin(0.9 * k), s * std::cos(1.3 * k), s * std::sin(2.1 * k + 0.4)}, {}, 0.0});
      }
  return out;
}

TEST(EnergyGuard, MechanicalEnergyCountsKineticPotentialAndElastic) {
  // one ball resting with overlap delta on the floor plane: E = m g y (y measured from 0) + (8/15) E* sqrt(R) delta^2.5
  EngineConfig c = closed_box(0.2, 0.25);
  const double delta = 1e-4;
  const ParticleInit p{{0.0, -0.05 + kRadius - delta, 0.0}, {0.3, 0.0, 0.0}, {}, 0.0};
  kernels::Engine e(c, {&p, 1});
  const double m = kernels::sphere_mass(kRadius, c.particle_material.density_kg_m3);
  const double es = kernels::effective_modulus(c.particle_material, c.wall_material);
  const double expect = 0.5 * m * 0.09 + m * 9.81 * (-0.05 + kRadius - delta) +
                        8.0 / 15.0 * es * std::sqrt(kRadius) * std::pow(delta, 2.5);
  EXPECT_NEAR(kernels::mechanical_energy(e) / expect, 1.0, 1e-12);  // same formula, rounding only
}

TEST(EnergyGuard, SilentOnAnElasticGasAtAStableStep) {
  // 27 elastic frictionless balls in a closed box at 0.5 m/s, dt = 0.1 T_R: velocity Verlet keeps the energy
  // to well under 1 % over 4000 steps (Hertz contacts span ~60 steps); the guard at 1 % must stay silent.
  const EngineConfig c = closed_box(0.1, 0.25);
  const auto init = gas(3, 0.5);
  kernels::Engine e(c, init);
  const kernels::EnergyGrowthGuard guard(e, 0.01, 1e-6);
  for (int k = 0; k < 40; ++k) {
    e.step(100);
    EXPECT_NO_THROW(guard.check(e)) << "block " << k;
  }
}

TEST(EnergyGuard, FiresOnEnergyGrowthNamingStepParticleAndQuantity) {
  // The same gas with the Rayleigh limit lifted and dt = 1.2 T_R (contacts span a few steps): the explicit
  // integrator pumps energy into the contacts and the guard reports it with the step and the fix.
  const EngineConfig c = closed_box(1.2, 2.0);
  kernels::Engine e(c, gas(3, 2.0));
  const kernels::EnergyGrowthGuard guard(e, 0.01, 1e-6);
  bool fired = false;
  for (int k = 0; k < 400 && !fired; ++k) {
    try {
      e.step(10);
      guard.check(e);
    } catch (const kernels::NumericalError& ex) {
      fired = true;
      EXPECT_GT(ex.step, 0u);
      EXPECT_LT(ex.particle, 27u);
      if (ex.quantity.find("energy") != std::string::npos) {
        EXPECT_GT(ex.value, 0.0);
        EXPECT_NE(std::string(ex.what()).find("use dt_s <="), std::string::npos) << ex.what();
      }
    }
  }
  EXPECT_TRUE(fired) << "dt = 1.2 T_R ran 4000 steps without any guard noticing";
}

TEST(EnergyGuard, RefusesDrivenWalls) {
  EngineConfig c = closed_box(0.2, 0.25);
  c.planes[0].velocity_m_s = {0.0, 0.1, 0.0};
  kernels::Engine e(c);
  EXPECT_THROW(kernels::EnergyGrowthGuard(e, 0.01), std::invalid_argument);
}

TEST(Convergence, HertzImpactErrorFallsWithTheStep) {
  // Table 2 ball on a Table 2 plate at 1.2 m/s: at 0.02 T_R (~200 steps per contact) the peak force and
  // duration agree with Hertz to < 0.5 % (peak sampling 1 - cos(pi/200) ~ 1e-4, duration +-1 step of 200);
  // errors grow with dt, and at 0.5 T_R (~10 steps) the peak force is off by more than at 0.02 T_R.
  const drum::Scene s = drum::parse_scene("", "defaults");
  const auto pts = drum::hertz_impact_convergence(s, {0.02, 0.2, 0.5});
  ASSERT_EQ(pts.size(), 3u);
  EXPECT_LT(pts[0].peak_force_error, 0.005);
  EXPECT_LT(pts[0].duration_error, 0.01);
  EXPECT_LT(pts[0].max_overlap_error, 0.005);
  EXPECT_LT(pts[0].restitution_error, 0.03);
  EXPECT_GT(pts[0].steps_per_contact, 10.0 * pts[2].steps_per_contact * 0.99);
  EXPECT_GT(pts[2].peak_force_error + pts[2].duration_error, pts[0].peak_force_error + pts[0].duration_error);
  for (const auto& p : pts) EXPECT_GT(p.wall_s, 0.0);
}

}  // namespace
