#pragma once
// Small scene builders shared by the kernels tests.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound::kernels::test {

/// Table 2 steel, elastic and frictionless unless changed; no gravity; 1 m box.
inline EngineConfig elastic_config() {
  EngineConfig c;
  c.particle_material.restitution = 1.0;
  c.particle_material.friction = 0.0;
  c.particle_material.rolling_friction = 0.0;
  c.wall_material = c.particle_material;
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  c.domain.lo = {-0.5, -0.5, -0.5};
  c.domain.hi = {0.5, 0.5, 0.5};
  return c;
}

/// The drum anchor scene (paper Table 2, LIGGGHTS anchor): D = 635 mm, periodic 4d along z, dt 5e-6 s.
inline EngineConfig drum_config(double omega_rad_s = 0.0) {
  EngineConfig c;
  c.particle_radius_m = 6.35e-3;
  c.dt_s = 5e-6;
  c.skin_m = 2e-3;
  c.gravity_m_s2 = {0.0, -9.81, 0.0};
  CylinderWall cy;
  cy.radius_m = 0.3175;
  cy.angular_velocity_rad_s = omega_rad_s;
  c.cylinder = cy;
  c.domain.lo = {-0.33, -0.33, 0.0};
  c.domain.hi = {0.33, 0.33, 4 * 12.7e-3};
  c.domain.periodic = {false, false, true};
  return c;
}

/// Bed of n balls in the lower drum: rings of spacing 1.0005 d inside the shell (outer ring 0.005 R off the
/// wall), the lowest points taken first, so the balls touch within ~0.1 ms; random velocities up to
/// +-speed; points that would touch a lifter bar are skipped.
inline std::vector<ParticleInit> drum_lattice(const EngineConfig& c, std::size_t n, unsigned seed = 1,
                                              double speed = 0.05) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-speed, speed);
  const double r = c.particle_radius_m, a = 1.0005 * 2.0 * r;
  const CylinderWall& cy = *c.cylinder;
  const Lifters& l = cy.lifters;
  auto clear_of_lifters = [&](double x, double y) {
    if (l.count == 0 || std::hypot(x, y) < cy.radius_m - l.height_m - 1.01 * r) return true;
    const double pitch = 2.0 * std::numbers::pi / l.count;
    const double rel = std::remainder(std::atan2(y, x) - l.phase_rad, pitch);
    return std::fabs(rel) * std::hypot(x, y) > 0.5 * l.width_m + 1.5 * r;
  };
  std::vector<Vec3> points;
  const int nz = static_cast<int>((c.domain.hi.z - c.domain.lo.z) / a);
  for (double rho = cy.radius_m - 1.005 * r; rho > a; rho -= a) {
    const int per_ring = static_cast<int>(2.0 * std::numbers::pi / (2.0 * std::asin(a / (2.0 * rho))));
    for (int k = 0; k < per_ring; ++k) {
      const double phi = -0.5 * std::numbers::pi + 2.0 * std::numbers::pi * k / per_ring;
      const double x = rho * std::cos(phi), y = rho * std::sin(phi);
      if (!clear_of_lifters(x, y)) continue;
      for (int j = 0; j < nz; ++j) points.push_back({x, y, c.domain.lo.z + (j + 0.5) * a});
    }
  }
  std::stable_sort(points.begin(), points.end(), [](const Vec3& p, const Vec3& q) { return p.y < q.y; });
  std::vector<ParticleInit> out;
  for (std::size_t k = 0; k < std::min(n, points.size()); ++k) out.push_back({points[k], {u(rng), u(rng), u(rng)}, {}, 0.0});
  return out;
}

}  // namespace millsound::kernels::test
