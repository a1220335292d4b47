// run_single_contact(): one sphere-plane or sphere-sphere contact on the production engine, measured step by step.
#include "millsound/drum/single_contact.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <span>
#include <stdexcept>
#include <string>

#include "millsound/drum/api.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/normal_impact.hpp"
#include "millsound/kernels/time_step.hpp"
#include "single_contact_scene.hpp"

namespace millsound::drum {
namespace {

using kernels::Vec3;
constexpr Vec3 kNormal{0.0, 1.0, 0.0};
constexpr Vec3 kTangent{1.0, 0.0, 0.0};

double degrees(double rad) { return rad * 180.0 / std::numbers::pi; }

/// Slip velocity of sphere 1's contact point against sphere 2's (or the resting plane's), normal n from 2 to 1:
/// (v_1 + w_1 x (-R_1 n)) - (v_2 + w_2 x (R_2 n)).
Vec3 contact_slip(const SphereMotion& a, double radius_a, const SphereMotion* b, double radius_b, const Vec3& n) {
  Vec3 slip = a.velocity_m_s + kernels::cross(a.angular_velocity_rad_s, n * (-radius_a));
  if (b) slip -= b->velocity_m_s + kernels::cross(b->angular_velocity_rad_s, n * radius_b);
  return slip;
}

void require(bool ok, const std::string& field, double value, const std::string& fix) {
  if (!ok) throw std::invalid_argument("single contact: " + field + " = " + std::to_string(value) + " " + fix);
}

/// The contact, with the engine's wall-contact events on and `observe` called after every step when given.
SingleContactResult contact_run(const SingleContactSpec& spec, const EngineObserver* observe) {
  const bool pair = spec.two_spheres;
  const double r1 = spec.radius_m, r2 = spec.radius_2_m > 0.0 ? spec.radius_2_m : spec.radius_m;
  require(r1 > 0.0 && std::isfinite(r1), "radius_m", r1, "must be > 0");
  require(spec.steps_per_contact >= 10.0, "steps_per_contact", spec.steps_per_contact, "must be >= 10 (the engine's minimum)");
  const Vec3 v_rel = spec.sphere_1.velocity_m_s - (pair ? spec.sphere_2.velocity_m_s : Vec3{});
  const double v_n = -kernels::dot(v_rel, kNormal);
  require(v_n > 0.0, "incident normal speed", v_n, "must be > 0: sphere 1 must move towards the plane / sphere 2 (velocity y < 0)");

  if (spec.material_2 && !pair)
    throw std::invalid_argument("single contact: material_2 is sphere 2's, and this contact has no sphere 2 (two_spheres = false)");
  SingleContactResult out;
  (void)single_contact_theory(spec, pair, r1, r2, v_n, out);
  const double m1 = kernels::sphere_mass(r1, spec.material.density_kg_m3);

  // Engine: dt from the Hertz duration, at most the engine's stable step (kernels::stable_dt: 0.2 x the Rayleigh
  // time of any material; a plane 1000x stiffer than the ball: 32x shorter); a box around the contact that
  // the spheres cannot leave before they part
  kernels::EngineConfig c;
  c.particle_material = spec.material;
  c.wall_material = spec.plane_material;
  if (spec.material_2) {  // sphere 2 is material 1; the pair's e, mu, mu_r (and raw damping) are sphere 1's
    c.extra_particle_materials = {*spec.material_2};
    c.pair_contacts = {{0, 1, spec.material.restitution, spec.material.friction, spec.material.rolling_friction,
                        spec.material.normal_damping_coefficient}};
  }
  const double dt = spec.dt_s > 0.0 ? spec.dt_s : std::min(out.hertz_duration_s / spec.steps_per_contact, kernels::stable_dt(c, std::min(r1, r2)));
  require(spec.gap_m >= 0.0 && std::isfinite(spec.gap_m), "gap_m", spec.gap_m, "must be >= 0");
  require(spec.after_s >= 0.0 && std::isfinite(spec.after_s), "after_s", spec.after_s, "must be >= 0");
  // Flight time back from touch to the start gap: the gap closes at the relative normal speed, and for a sphere on
  // the plane gravity's normal component speeds it up on the way: gap = v_n T + (1/2) g_n T^2 with g_n = g.y (the
  // pair's relative motion feels no gravity).
  const double gap = spec.gap_m > 0.0 ? spec.gap_m : 0.5 * v_n * dt;
  const double g_n = pair ? 0.0 : spec.gravity_m_s2.y;
  double flight = gap / v_n;
  if (g_n != 0.0) {
    const double disc = v_n * v_n + 2.0 * g_n * gap;  // (v_n at the start)^2, must stay >= 0
    require(disc > 0.0, "gap_m", gap,
            "is too large: sphere 1 would reach " + std::to_string(v_n) + " m/s only by falling; lower the gap below v_n^2 / 2g = " +
                std::to_string(v_n * v_n / (-2.0 * g_n)) + " m");
    flight = (v_n - std::sqrt(disc)) / -g_n;  // root of (1/2) g_n T^2 + v_n T - gap = 0 with the start speed > 0
  }
  const auto fly_back = [&](const SphereMotion& m, Vec3 touch) {
    kernels::ParticleInit p;
    p.position_m = touch - m.velocity_m_s * flight + spec.gravity_m_s2 * (0.5 * flight * flight);
    p.velocity_m_s = m.velocity_m_s - spec.gravity_m_s2 * flight;
    p.angular_velocity_rad_s = m.angular_velocity_rad_s;  // no torque in free flight
    return p;
  };
  const double max_speed = std::max(kernels::norm(spec.sphere_1.velocity_m_s), pair ? kernels::norm(spec.sphere_2.velocity_m_s) : 0.0);
  const double span_s = flight + 60.0 * out.hertz_duration_s + spec.after_s;
  const double travel = (max_speed + 1.0) * span_s + 0.5 * kernels::norm(spec.gravity_m_s2) * span_s * span_s;
  const double half = 2.0 * (r1 + r2) + gap + travel;
  c.polydisperse = pair && (r2 != r1 || spec.material_2);  // per-ball radii and masses
  c.particle_radius_m = r1;
  c.gravity_m_s2 = spec.gravity_m_s2;
  c.dt_s = dt;
  c.max_impact_speed_m_s = v_n;
  c.skin_m = 0.1 * std::min(r1, r2);
  c.record_wall_events = observe != nullptr;
  c.domain.lo = {-half, -half, -half};
  c.domain.hi = {half, half, half};
  if (!pair) c.planes.push_back(kernels::PlaneWall{{0.0, 0.0, 0.0}, kNormal, {0.0, 0.0, 0.0}});
  kernels::ParticleInit init[2] = {fly_back(spec.sphere_1, {0.0, r1, 0.0}), fly_back(spec.sphere_2, {0.0, -r2, 0.0})};
  init[0].radius_m = c.polydisperse ? r1 : 0.0;
  init[1].radius_m = c.polydisperse ? r2 : 0.0;
  init[1].material = spec.material_2 ? 1 : 0;
  kernels::Engine engine(c, std::span<const kernels::ParticleInit>(init, pair ? 2 : 1));
  out.dt_s = engine.dt_s();

  struct State {
    SphereMotion s1, s2;
    Vec3 p1, p2;
    double overlap;
    Vec3 normal;
    double normal_force;
  };
  auto read = [&]() {
    const kernels::ParticleView p = engine.particles();
    const kernels::ParticleIndex i = engine.index_of(0);
    State s;
    s.s1 = {p.velocity(i), p.angular_velocity(i)};
    s.p1 = p.position(i);
    Vec3 force = Vec3{p.fx[i], p.fy[i], p.fz[i]} - spec.gravity_m_s2 * m1;  // the contact's share of the total
    if (pair) {
      const kernels::ParticleIndex j = engine.index_of(1);
      s.s2 = {p.velocity(j), p.angular_velocity(j)};
      s.p2 = p.position(j);
      const Vec3 d = s.p1 - s.p2;
      const double dist = kernels::norm(d);
      s.normal = d * (1.0 / dist);
      s.overlap = r1 + r2 - dist;
    } else {
      s.normal = kNormal;
      s.overlap = r1 - s.p1.y;
    }
    s.normal_force = kernels::dot(force, s.normal);
    return s;
  };

  const auto step = [&engine] {  // the engine's guards as the mill's error (api.hpp)
    try {
      engine.step(1);
    } catch (const kernels::NumericalError& e) {
      throw NumericalFailure(e.what());
    }
  };
  State prev = read();
  const auto max_steps = static_cast<std::uint64_t>((flight + 50.0 * out.hertz_duration_s) / dt) + 10;
  bool touched = false;
  double t_touch = 0.0;
  for (std::uint64_t k = 1;; ++k) {
    if (k > max_steps)
      throw NumericalFailure("single contact: the contact did not end within 50 elastic Hertz durations of touch (" +
                             std::to_string(max_steps) + " steps of " + std::to_string(dt) + " s)");
    const double t_prev = engine.time_s();
    step();
    if (observe) (*observe)(engine);
    const State now = read();
    if (!touched && now.overlap > 0.0) {
      touched = true;
      t_touch = t_prev + dt * (-prev.overlap) / (now.overlap - prev.overlap);
      out.touch_time_s = t_touch;
      const SphereMotion* b = pair ? &prev.s2 : nullptr;
      const Vec3 rel = prev.s1.velocity_m_s - (pair ? prev.s2.velocity_m_s : Vec3{});
      out.normal_speed_m_s = -kernels::dot(rel, kNormal);
      out.tangential_speed_m_s = kernels::dot(rel, kTangent);
      out.contact_tangential_speed_m_s = kernels::dot(contact_slip(prev.s1, r1, b, r2, kNormal), kTangent);
    }
    if (touched) {
      out.max_overlap_m = std::max(out.max_overlap_m, now.overlap);
      if (now.overlap > 0.0) out.peak_normal_force_n = std::max(out.peak_normal_force_n, now.normal_force);
    }
    if (touched && now.overlap <= 0.0) {
      out.contact_duration_s = t_prev + dt * prev.overlap / (prev.overlap - now.overlap) - t_touch;
      out.final_1 = now.s1;
      out.final_2 = now.s2;
      const Vec3 rel = now.s1.velocity_m_s - (pair ? now.s2.velocity_m_s : Vec3{});
      out.rebound_normal_speed_m_s = kernels::dot(rel, now.normal);
      out.rebound_tangential_speed_m_s = kernels::dot(rel, kTangent);
      out.rebound_contact_tangential_speed_m_s =
          kernels::dot(contact_slip(now.s1, r1, pair ? &now.s2 : nullptr, r2, now.normal), kTangent);
      out.steps = k;
      break;
    }
    prev = now;
  }
  if (spec.after_s > 0.0) {
    const auto after = static_cast<std::uint64_t>(std::llround(spec.after_s / dt));
    for (std::uint64_t k = 0; k < after; ++k) {
      step();
      if (observe) (*observe)(engine);
    }
    out.steps += after;
  }
  out.simulated_s = engine.time_s();
  out.normal_restitution = out.rebound_normal_speed_m_s / out.normal_speed_m_s;
  out.tangential_restitution = out.tangential_speed_m_s != 0.0 ? out.rebound_tangential_speed_m_s / out.tangential_speed_m_s
                                                              : std::numeric_limits<double>::quiet_NaN();
  out.rebound_angle_centre_deg = degrees(std::atan2(out.rebound_tangential_speed_m_s, out.rebound_normal_speed_m_s));
  out.rebound_angle_contact_deg = degrees(std::atan2(out.rebound_contact_tangential_speed_m_s, out.rebound_normal_speed_m_s));
  return out;
}

}  // namespace

SingleContactResult run_single_contact(const SingleContactSpec& spec) { return contact_run(spec, nullptr); }

kernels::ContactLaw single_contact_theory(const SingleContactSpec& spec, bool pair, double r1, double r2, double v_n,
                                          SingleContactResult& out) {
  const kernels::Material& material_2 = spec.material_2 ? *spec.material_2 : spec.material;
  const kernels::Material& other = pair ? material_2 : spec.plane_material;  // what sphere 1 touches
  const double m1 = kernels::sphere_mass(r1, spec.material.density_kg_m3);
  const double m2 = kernels::sphere_mass(r2, material_2.density_kg_m3);
  out.effective_modulus_pa = kernels::effective_modulus(spec.material, other);  // Eq. 4's E*
  out.effective_radius_m = pair ? kernels::effective_radius(r1, r2) : r1;
  out.effective_mass_kg = pair ? kernels::effective_mass(m1, m2) : m1;
  out.hertz_peak_force_n = kernels::hertz_peak_force(out.effective_modulus_pa, out.effective_radius_m, out.effective_mass_kg, v_n);
  out.hertz_duration_s = kernels::hertz_contact_duration(out.effective_modulus_pa, out.effective_radius_m, out.effective_mass_kg, v_n);
  out.hertz_max_overlap_m = kernels::hertz_max_overlap(out.effective_modulus_pa, out.effective_radius_m, out.effective_mass_kg, v_n);
  const kernels::Material& contact = pair ? spec.material : spec.plane_material;  // restitution, mu of the contact
  const kernels::ContactLaw law = kernels::make_contact_law(spec.material, other, contact);
  const kernels::NormalImpact normal = kernels::normal_impact(law, out.effective_radius_m, out.effective_mass_kg, v_n);
  out.law_peak_force_n = normal.peak_force_n;
  out.law_duration_s = normal.duration_s;
  out.law_max_overlap_m = normal.max_overlap_m;
  out.law_restitution = normal.restitution;
  return law;
}

SingleContactResult run_single_contact(const SingleContactSpec& spec, const EngineObserver& observe) { return contact_run(spec, &observe); }

}  // namespace millsound::drum
