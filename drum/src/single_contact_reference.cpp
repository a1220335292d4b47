// run_single_contact_reference(): one planar sphere-plane or sphere-sphere contact integrated outside the engine,
// with the engine's normal law and a selectable tangential law (the no-slip spring or Mindlin-Deresiewicz).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "millsound/drum/api.hpp"
#include "millsound/drum/single_contact.hpp"
#include "single_contact_scene.hpp"
#include "millsound/kernels/config.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/mindlin_deresiewicz.hpp"
#include "millsound/kernels/normal_impact.hpp"
#include "millsound/kernels/time_step.hpp"

namespace millsound::drum {
namespace {

using kernels::Vec3;

void require(bool ok, const std::string& what) {
  if (!ok) throw std::invalid_argument("single contact (reference integrator): " + what);
}

/// One body's planar state: centre y and velocity (x, y), spin about z.
struct Body {
  double y = 0.0, vx = 0.0, vy = 0.0, wz = 0.0;
  double inv_mass = 0.0, inv_inertia = 0.0, radius = 0.0;  // 0 inverse mass: the resting plane
};

}  // namespace

SingleContactResult run_single_contact_reference(const SingleContactSpec& spec, const ReferenceContactOptions& options) {
  const bool pair = spec.two_spheres;
  const double r1 = spec.radius_m, r2 = spec.radius_2_m > 0.0 ? spec.radius_2_m : spec.radius_m;
  require(r1 > 0.0 && std::isfinite(r1), "radius_m = " + std::to_string(r1) + " must be > 0");
  require(spec.steps_per_contact >= 10.0, "steps_per_contact = " + std::to_string(spec.steps_per_contact) + " must be >= 10");
  require(kernels::dot(spec.gravity_m_s2, spec.gravity_m_s2) == 0.0,
          "gravity_m_s2 must be 0: the reference integrator has no gravity (run_single_contact has)");
  require(options.tangential_stiffness_scale > 0.0 && std::isfinite(options.tangential_stiffness_scale),
          "tangential_stiffness_scale = " + std::to_string(options.tangential_stiffness_scale) + " must be > 0 (1 = the law's own)");
  if (spec.material_2 && !pair)
    throw std::invalid_argument("single contact: material_2 is sphere 2's, and this contact has no sphere 2 (two_spheres = false)");
  const auto planar = [&](const SphereMotion& m, const char* which) {
    require(m.velocity_m_s.z == 0.0 && m.angular_velocity_rad_s.x == 0.0 && m.angular_velocity_rad_s.y == 0.0,
            std::string(which) + ": the reference integrator is planar (velocity in x-y, spin about z); use run_single_contact");
  };
  planar(spec.sphere_1, "sphere_1");
  if (pair) planar(spec.sphere_2, "sphere_2");
  const double v_n = -(spec.sphere_1.velocity_m_s.y - (pair ? spec.sphere_2.velocity_m_s.y : 0.0));
  require(v_n > 0.0, "incident normal speed " + std::to_string(v_n) + " must be > 0: sphere 1 must move towards the plane / sphere 2");

  const kernels::Material& material_2 = spec.material_2 ? *spec.material_2 : spec.material;
  const double m1 = kernels::sphere_mass(r1, spec.material.density_kg_m3);
  const double m2 = kernels::sphere_mass(r2, material_2.density_kg_m3);
  SingleContactResult out;
  kernels::ContactLaw law = single_contact_theory(spec, pair, r1, r2, v_n, out);  // the same references as the engine's run
  law.effective_shear_modulus_pa *= options.tangential_stiffness_scale;  // the damping ratio stays the law's
  if (!options.tangential_damping) law.tangential_damping_ratio = 0.0;

  // the engine's dt (single_contact.cpp): the Hertz duration / steps_per_contact, at most its stable step
  kernels::EngineConfig c;
  c.particle_material = spec.material;
  c.wall_material = spec.plane_material;
  if (spec.material_2) c.extra_particle_materials = {*spec.material_2};
  const double dt = spec.dt_s > 0.0 ? spec.dt_s : std::min(out.hertz_duration_s / spec.steps_per_contact, kernels::stable_dt(c, std::min(r1, r2)));
  out.dt_s = dt;

  Body b1, b2;
  b1 = {r1 + 0.5 * v_n * dt, spec.sphere_1.velocity_m_s.x, spec.sphere_1.velocity_m_s.y, spec.sphere_1.angular_velocity_rad_s.z,
        1.0 / m1, 1.0 / (0.4 * m1 * r1 * r1), r1};
  if (pair)
    b2 = {-r2, spec.sphere_2.velocity_m_s.x, spec.sphere_2.velocity_m_s.y, spec.sphere_2.angular_velocity_rad_s.z, 1.0 / m2,
          1.0 / (0.4 * m2 * r2 * r2), r2};
  // b2 of the plane: at rest, infinite mass (all inverse quantities 0)
  const auto overlap = [&] { return r1 + (pair ? r2 : 0.0) - (b1.y - b2.y); };
  // slip of sphere 1's contact point against sphere 2's / the plane's along +x (single_contact.cpp contact_slip)
  const auto slip = [&] { return b1.vx + r1 * b1.wz - b2.vx + (pair ? r2 * b2.wz : 0.0); };
  Vec3 history{};  // the no-slip spring
  kernels::MindlinDeresiewiczState md;
  double fx = 0.0, fy = 0.0, torque_1 = 0.0, torque_2 = 0.0, normal_force = 0.0;
  const auto forces = [&] {
    fx = fy = torque_1 = torque_2 = normal_force = 0.0;
    const double delta = overlap();
    if (delta <= 0.0) {
      history = {};
      md = {};
      return;
    }
    kernels::ContactGeometry g;
    g.normal = {0.0, 1.0, 0.0};
    g.overlap_m = delta;
    g.radius_i_m = r1;
    g.radius_j_m = pair ? r2 : 0.0;
    g.effective_radius_m = out.effective_radius_m;
    g.effective_mass_kg = out.effective_mass_kg;
    g.relative_velocity_m_s = {b1.vx - b2.vx, b1.vy - b2.vy, 0.0};
    g.lever_angular_m_s = {0.0, 0.0, r1 * b1.wz + (pair ? r2 * b2.wz : 0.0)};
    g.relative_angular_rad_s = {0.0, 0.0, b1.wz - b2.wz};
    if (options.law == TangentialLaw::no_slip) {
      const kernels::ContactResult r = kernels::hertz_mindlin_contact<false, true, true>(law, g, history, dt);
      fx = r.force_i_n.x;
      fy = r.force_i_n.y;
      torque_1 = r.torque_i_n_m.z;
      torque_2 = r.torque_j_n_m.z;
      normal_force = r.normal_force_n;
    } else {
      const kernels::ContactResult r = kernels::hertz_mindlin_contact<false, false, true>(law, g, history, dt);
      normal_force = r.normal_force_n;
      fy = r.force_i_n.y;
      const double a = std::sqrt(out.effective_radius_m * delta);
      const double q = kernels::mindlin_deresiewicz_step(md, law.effective_shear_modulus_pa, law.friction, a, normal_force, slip() * dt);
      fx = -q;  // on sphere 1, against its contact point's displacement
      // torques about z: (-R_1 n) x (F_x t) = R_1 F_x z on sphere 1; (R_2 n) x (-F_x t) = R_2 F_x z on sphere 2
      torque_1 = r1 * fx;
      torque_2 = pair ? r2 * fx : 0.0;
    }
  };
  const auto kick = [&](double h) {
    b1.vx += h * fx * b1.inv_mass;
    b1.vy += h * fy * b1.inv_mass;
    b1.wz += h * torque_1 * b1.inv_inertia;
    b2.vx -= h * fx * b2.inv_mass;
    b2.vy -= h * fy * b2.inv_mass;
    b2.wz += h * torque_2 * b2.inv_inertia;
  };

  out.normal_speed_m_s = v_n;
  out.tangential_speed_m_s = b1.vx - b2.vx;
  out.contact_tangential_speed_m_s = slip();
  const auto max_steps = static_cast<std::uint64_t>(50.0 * out.hertz_duration_s / dt) + 10;
  double prev_overlap = overlap(), t = 0.0;
  bool touched = false;
  for (std::uint64_t k = 1;; ++k) {
    if (k > max_steps)
      throw NumericalFailure("single contact (reference integrator): the contact did not end within 50 elastic Hertz durations");
    kick(0.5 * dt);  // velocity Verlet, LAMMPS order: half kick, drift, forces at the half-step velocities, half kick
    b1.y += dt * b1.vy;
    b2.y += dt * b2.vy;
    forces();
    kick(0.5 * dt);
    const double t_prev = t;
    t += dt;
    const double now = overlap();
    if (!touched && now > 0.0) {
      touched = true;
      out.touch_time_s = t_prev + dt * (-prev_overlap) / (now - prev_overlap);
    }
    if (touched) {
      out.max_overlap_m = std::max(out.max_overlap_m, now);
      if (now > 0.0) out.peak_normal_force_n = std::max(out.peak_normal_force_n, normal_force);
    }
    if (touched && now <= 0.0) {
      out.contact_duration_s = t_prev + dt * prev_overlap / (prev_overlap - now) - out.touch_time_s;
      out.steps = k;
      break;
    }
    prev_overlap = now;
  }
  out.simulated_s = t;
  out.final_1 = {{b1.vx, b1.vy, 0.0}, {0.0, 0.0, b1.wz}};
  out.final_2 = {{b2.vx, b2.vy, 0.0}, {0.0, 0.0, b2.wz}};
  out.rebound_normal_speed_m_s = b1.vy - b2.vy;
  out.rebound_tangential_speed_m_s = b1.vx - b2.vx;
  out.rebound_contact_tangential_speed_m_s = slip();
  out.normal_restitution = out.rebound_normal_speed_m_s / out.normal_speed_m_s;
  out.tangential_restitution = out.tangential_speed_m_s != 0.0 ? out.rebound_tangential_speed_m_s / out.tangential_speed_m_s
                                                              : std::numeric_limits<double>::quiet_NaN();
  const double deg = 180.0 / std::numbers::pi;
  out.rebound_angle_centre_deg = deg * std::atan2(out.rebound_tangential_speed_m_s, out.rebound_normal_speed_m_s);
  out.rebound_angle_contact_deg = deg * std::atan2(out.rebound_contact_tangential_speed_m_s, out.rebound_normal_speed_m_s);
  return out;
}

}  // namespace millsound::drum
