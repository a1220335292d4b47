// Reference implementation (see reference.hpp): simple loops, no neighbour list, no specialisation.
#include "millsound/kernels/reference.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

#include "millsound/kernels/time_step.hpp"

namespace millsound::kernels {

ReferenceEngine::ReferenceEngine(const EngineConfig& config, std::span<const ParticleInit> initial)
    : config_(config) {
  material_count_ = 1 + static_cast<int>(config.extra_particle_materials.size());
  for (int a = 0; a < material_count_; ++a) {
    for (int b = 0; b < material_count_; ++b) pair_laws_.push_back(particle_pair_law(config, a, b));
    wall_laws_.push_back(make_contact_law(particle_material(config, a), config.wall_material, config.wall_material));
  }
  double min_radius = config.particle_radius_m;
  ParticleId id = 0;
  for (const ParticleInit& in : initial) {
    Particle p{};
    p.id = id++;
    p.x = in.position_m;
    p.v = in.velocity_m_s;
    p.w = in.angular_velocity_rad_s;
    p.radius = in.radius_m > 0.0 ? in.radius_m : config.particle_radius_m;
    p.material = in.material;
    p.mass = sphere_mass(p.radius, particle_material(config, in.material).density_kg_m3);
    p.inertia = sphere_inertia(p.mass, p.radius);
    min_radius = std::min(min_radius, p.radius);
    particles_.push_back(p);
  }
  dt_ = config.dt_s > 0.0 ? config.dt_s : stable_dt(config, min_radius);  // particles and walls, as Engine
  for (PlaneWall pl : config.planes) {
    pl.normal = pl.normal * (1.0 / norm(pl.normal));
    planes_.push_back(pl);
  }
  if (config.cylinder) omega_ = config.cylinder->angular_velocity_rad_s;
  auto pair_copy = pair_history_;
  auto wall_copy = wall_history_;
  compute_forces(pair_copy, wall_copy);  // initial forces; histories untouched
}

void ReferenceEngine::compute_forces(std::map<PairKey, Vec3>& pair_history, std::map<WallKey, Vec3>& wall_history) {
  const DomainBox& box = config_.domain;
  const double length[3] = {box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z};
  auto wrap = [&](double d, int a) {
    if (!box.periodic[a]) return d;
    if (d > 0.5 * length[a]) return d - length[a];
    if (d < -0.5 * length[a]) return d + length[a];
    return d;
  };
  for (Particle& p : particles_) {
    p.f = {};
    p.t = {};
  }
  // all pairs; springs of pairs not in contact are dropped by building the map afresh
  std::map<PairKey, Vec3> next_pairs;
  for (std::size_t a = 0; a < particles_.size(); ++a)
    for (std::size_t b = a + 1; b < particles_.size(); ++b) {
      Particle& i = particles_[a];
      Particle& j = particles_[b];
      const Vec3 d{wrap(i.x.x - j.x.x, 0), wrap(i.x.y - j.x.y, 1), wrap(i.x.z - j.x.z, 2)};
      const double dist = norm(d);
      if (dist >= i.radius + j.radius) continue;
      const PairKey key{i.id, j.id};
      ContactGeometry g;
      g.normal = d * (1.0 / dist);
      g.overlap_m = i.radius + j.radius - dist;
      g.radius_i_m = i.radius;
      g.radius_j_m = j.radius;
      g.effective_radius_m = effective_radius(i.radius, j.radius);
      g.effective_mass_kg = effective_mass(i.mass, j.mass);
      g.relative_velocity_m_s = i.v - j.v;
      g.lever_angular_m_s = i.w * i.radius + j.w * j.radius;
      g.relative_angular_rad_s = i.w - j.w;
      const auto old = pair_history.find(key);
      Vec3 h = old == pair_history.end() ? Vec3{} : old->second;
      const ContactLaw& law = pair_laws_[static_cast<std::size_t>(i.material * material_count_ + j.material)];
      const ContactResult c = hertz_mindlin_contact<true, true, true>(law, g, h, dt_);
      next_pairs[key] = h;
      i.f += c.force_i_n;
      j.f -= c.force_i_n;
      i.t += c.torque_i_n_m;
      j.t += c.torque_j_n_m;
    }
  pair_history.swap(next_pairs);
  // walls
  auto wall = [&](Particle& p, int slot, double overlap, const Vec3& normal, const Vec3& wall_velocity,
                  const Vec3& wall_omega) {
    const WallKey key{p.id, slot};
    if (overlap <= 0.0) {
      wall_history.erase(key);
      return;
    }
    ContactGeometry g;
    g.normal = normal;
    g.overlap_m = overlap;
    g.radius_i_m = p.radius;
    g.effective_radius_m = p.radius;
    g.effective_mass_kg = p.mass;
    g.relative_velocity_m_s = p.v - wall_velocity;
    g.lever_angular_m_s = p.w * p.radius;
    g.relative_angular_rad_s = p.w - wall_omega;
    Vec3& h = wall_history[key];
    const ContactResult c = hertz_mindlin_contact<true, true, true>(wall_laws_[static_cast<std::size_t>(p.material)], g, h, dt_);
    p.f += c.force_i_n;
    p.t += c.torque_i_n_m;
  };
  const Vec3 omega{0.0, 0.0, omega_};
  for (Particle& p : particles_) {
    if (config_.cylinder) {
      const CylinderWall& cy = *config_.cylinder;
      const Vec3 radial{p.x.x - cy.centre_x_m, p.x.y - cy.centre_y_m, 0.0};
      const double r = norm(radial);
      const Vec3 outward = radial * (1.0 / r);
      wall(p, 0, r + p.radius - cy.radius_m, -outward, cross(omega, outward * cy.radius_m), omega);
      const Lifters& l = cy.lifters;
      for (int k = 0; k < l.count; ++k) {
        // lifter k as a rectangle in its own (radial, tangential) frame; closest point by clamping
        const double phi = l.phase_rad + angle_ + 2.0 * std::numbers::pi * k / l.count;
        const Vec3 er{std::cos(phi), std::sin(phi), 0.0}, et{-std::sin(phi), std::cos(phi), 0.0};
        const double u = dot(radial, er), v = dot(radial, et);
        const double inner = cy.radius_m - l.height_m, half = 0.5 * l.width_m;
        const double cu = std::clamp(u, inner, cy.radius_m), cv = std::clamp(v, -half, half);
        const double dist = std::hypot(u - cu, v - cv);
        double overlap;
        Vec3 normal;
        if (dist > 0.0) {
          overlap = p.radius - dist;
          normal = (er * (u - cu) + et * (v - cv)) * (1.0 / dist);
        } else {
          const double to_inner = u - inner, to_plus = half - v, to_minus = v + half;
          const double m = std::min({to_inner, to_plus, to_minus});
          overlap = p.radius + m;
          normal = m == to_inner ? -er : (m == to_plus ? et : -et);
        }
        wall(p, 100 + k, overlap, normal, cross(omega, er * cu + et * cv), omega);
      }
    }
    for (std::size_t k = 0; k < planes_.size(); ++k) {
      const PlaneWall& pl = planes_[k];
      wall(p, 1 + static_cast<int>(k), p.radius - dot(p.x - pl.point_m, pl.normal), pl.normal, pl.velocity_m_s, Vec3{});
    }
    p.f += config_.gravity_m_s2 * p.mass;
  }
}

void ReferenceEngine::step(StepCount n) {
  for (StepCount s = 0; s < n; ++s) {
    for (Particle& p : particles_) {
      p.v += p.f * (0.5 * dt_ / p.mass);
      p.w += p.t * (0.5 * dt_ / p.inertia);
      p.x += p.v * dt_;
    }
    ++step_;
    angle_ += omega_ * dt_;
    compute_forces(pair_history_, wall_history_);
    for (Particle& p : particles_) {
      p.v += p.f * (0.5 * dt_ / p.mass);
      p.w += p.t * (0.5 * dt_ / p.inertia);
    }
  }
}

}  // namespace millsound::kernels
