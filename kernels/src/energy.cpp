// Mechanical energy of an engine state and the energy-growth guard (issue 6 run-time guards).
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/energy.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/time_step.hpp"
#include "number_text.hpp"

namespace millsound::kernels {

namespace {

/// Hertz elastic energy U = ∫F_n dδ = (8/15) E* √R* δ^{5/2} (integral of Eq. 4's elastic normal term).
double hertz_elastic_energy(double effective_modulus_pa, double effective_radius_m, double overlap_m) {
  return overlap_m > 0.0 ? 8.0 / 15.0 * effective_modulus_pa * std::sqrt(effective_radius_m) * std::pow(overlap_m, 2.5) : 0.0;
}

std::string fmt(double v) { return number_text(v, 4); }

}  // namespace

double mechanical_energy(const Engine& engine) {
  const EngineConfig& c = engine.config();
  const ParticleView p = engine.particles();
  double kinetic = 0.0, potential = 0.0, elastic = 0.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto idx = static_cast<ParticleIndex>(i);
    const double m = p.mass(idx), r = p.radius(idx);
    const Vec3 v = p.velocity(idx), w = p.angular_velocity(idx);
    kinetic += 0.5 * m * dot(v, v) + 0.5 * sphere_inertia(m, r) * dot(w, w);
    potential -= m * dot(c.gravity_m_s2, p.position(idx));  // U_g = −m g·x
  }
  // pair contacts: every touching pair is in the Verlet list (cutoff r_i + r_j + skin)
  // E* of each pair of particle materials (one material: the one pair)
  const int materials = 1 + static_cast<int>(c.extra_particle_materials.size());
  std::vector<double> pair_modulus;
  for (int a = 0; a < materials; ++a)
    for (int b = 0; b < materials; ++b) pair_modulus.push_back(effective_modulus(particle_material(c, a), particle_material(c, b)));
  const double box[3] = {c.domain.hi.x - c.domain.lo.x, c.domain.hi.y - c.domain.lo.y, c.domain.hi.z - c.domain.lo.z};
  for (const auto& [a, b] : engine.neighbour_pairs()) {
    const auto i = engine.index_of(a), j = engine.index_of(b);
    double d[3] = {p.x[i] - p.x[j], p.y[i] - p.y[j], p.z[i] - p.z[j]};
    for (int k = 0; k < 3; ++k)
      if (c.domain.periodic[k]) d[k] -= box[k] * std::round(d[k] / box[k]);  // minimum image
    const double dist = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double ri = p.radius(i), rj = p.radius(j);
    const double modulus = pair_modulus[static_cast<std::size_t>(p.material(i) * materials + p.material(j))];
    elastic += hertz_elastic_energy(modulus, effective_radius(ri, rj), ri + rj - dist);
  }
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto idx = static_cast<ParticleIndex>(i);
    const double r = p.radius(idx);
    const double wall_modulus = effective_modulus(particle_material(c, p.material(idx)), c.wall_material);
    if (c.cylinder) {
      const double radial = std::hypot(p.x[i] - c.cylinder->centre_x_m, p.y[i] - c.cylinder->centre_y_m);
      elastic += hertz_elastic_energy(wall_modulus, r, radial + r - c.cylinder->radius_m);
    }
    for (const auto& plane : c.planes) {
      const double n = norm(plane.normal);
      const double height = dot(p.position(idx) - plane.point_m, plane.normal) / n;
      elastic += hertz_elastic_energy(wall_modulus, r, r - height);
    }
  }
  return kinetic + potential + elastic;
}

EnergyGrowthGuard::EnergyGrowthGuard(const Engine& engine, double relative_tolerance, double absolute_tolerance_j)
    : initial_j_(mechanical_energy(engine)), relative_(relative_tolerance), absolute_j_(absolute_tolerance_j) {
  if (engine.cylinder_angular_velocity() != 0.0)
    throw std::invalid_argument("EnergyGrowthGuard: the cylinder turns (omega = " + fmt(engine.cylinder_angular_velocity()) +
                                " rad/s), so the scene can gain energy from the drive; use it on still walls only");
  for (const auto& plane : engine.config().planes)
    if (dot(plane.velocity_m_s, plane.velocity_m_s) != 0.0)
      throw std::invalid_argument("EnergyGrowthGuard: a plane wall moves, so the scene can gain energy; use it on still walls only");
  if (!(relative_tolerance >= 0.0) || !(absolute_tolerance_j >= 0.0))
    throw std::invalid_argument("EnergyGrowthGuard: tolerances must be >= 0");
}

void EnergyGrowthGuard::check(const Engine& engine) const {
  const double energy = mechanical_energy(engine);
  const double allowed = initial_j_ + relative_ * std::fabs(initial_j_) + absolute_j_;
  if (energy <= allowed && std::isfinite(energy)) return;
  const ParticleView p = engine.particles();
  ParticleId worst = 0;
  double worst_ke = -1.0;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const auto idx = static_cast<ParticleIndex>(i);
    const Vec3 v = p.velocity(idx);
    const double ke = 0.5 * p.mass(idx) * dot(v, v);
    if (ke > worst_ke) worst_ke = ke, worst = p.id[i];
  }
  const EngineConfig& c = engine.config();
  const double rayleigh = contact_rayleigh_time(c, c.particle_radius_m);
  throw NumericalError(
      engine.step_count(), worst, "mechanical energy growth in a scene that cannot gain energy, J", energy - initial_j_,
      "The energy rose from " + fmt(initial_j_) + " J to " + fmt(energy) + " J (allowed " + fmt(allowed) +
          " J); the particle named has the largest kinetic energy. The time step dt = " + fmt(engine.dt_s()) +
          " s = " + fmt(engine.dt_s() / rayleigh) + " Rayleigh times is too large for these contacts: use dt_s <= " +
          fmt(0.2 * rayleigh) + " s (0.2 T_R).");
}

}  // namespace millsound::kernels
