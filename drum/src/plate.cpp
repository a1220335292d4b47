// The single-contact scenes (paper section 2.2's plate impact at any speed, incident angle and spin; two balls
// colliding) on run_single_contact(), summarised as a SingleContactSummary (single_contact_scene.hpp), and the
// dt convergence of the Hertz impact behind `millsound convergence` (plate.hpp).
#include "millsound/drum/plate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>
#include <span>
#include <stdexcept>

#include "adapters.hpp"
#include "impact_recorder.hpp"
#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "single_contact_scene.hpp"
#include "wall_clock.hpp"

namespace millsound::drum {

using kernels::Vec3;

namespace {

Vec3 vec(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

}  // namespace

SingleContactSpec single_contact_spec(const Scene& s) {
  if (s.kind != SceneKind::plate_impact && s.kind != SceneKind::sphere_collision)
    throw SceneError(s.source + ": scene.kind: \"" + to_string(s.kind) + "\" is not a single-contact scene (plate_impact, sphere_collision)");
  const kernels::EngineConfig engine = engine_config(s, false);  // materials, gravity, dt
  SingleContactSpec c;
  c.material = engine.particle_material;
  c.plane_material = engine.wall_material;
  c.radius_m = 0.5 * s.particles.diameter_m;
  c.gravity_m_s2 = engine.gravity_m_s2;
  c.dt_s = s.time.dt_s;
  if (s.kind == SceneKind::plate_impact) {
    const double th = s.plate.incident_angle_deg * std::numbers::pi / 180.0, v = s.plate.impact_speed_mps;
    c.sphere_1 = {{v * std::sin(th), -v * std::cos(th), 0.0}, vec(s.plate.spin_rad_s)};
    c.gap_m = s.plate.gap_m;
    c.after_s = s.plate.after_s;
  } else {
    c.two_spheres = true;
    c.radius_2_m = 0.5 * s.collision.diameter_2_m;
    const Material m2 = collision_material_2(s);
    if (m2.youngs_modulus_pa != c.material.youngs_modulus_pa || m2.poisson_ratio != c.material.poisson_ratio ||
        m2.density_kg_m3 != c.material.density_kg_m3)
      c.material_2 = m2;  // two materials (else the one-material engine, as before)
    c.sphere_1 = {vec(s.collision.velocity_1_mps), vec(s.collision.spin_1_rad_s)};
    c.sphere_2 = {vec(s.collision.velocity_2_mps), vec(s.collision.spin_2_rad_s)};
    c.gap_m = s.collision.gap_m;
    c.after_s = s.collision.after_s;
  }
  return c;
}

/// The single-contact scenes: paper section 2.2's plate impact (any speed, incident angle and spin; AE at the
/// sensors), and two balls colliding.
nlohmann::json run_single_contact_scene(const Scene& s, StagedDirectory& out, int threads) {
  const auto t0 = Clock::now();
  const bool plate = s.kind == SceneKind::plate_impact;
  const SingleContactSpec spec = single_contact_spec(s);
  ImpactRecorder rec(s.impacts.min_normal_velocity_mps, 0.0);
  SingleContactSummary sum;
  // the plate's impact is the measurement: always record it
  sum.contact = plate ? run_single_contact(spec, [&rec](const kernels::Engine& e) { rec.observe(e); }) : run_single_contact(spec);
  const SingleContactResult& r = sum.contact;
  const double wall = seconds_since(t0);
  const auto& l = rec.impacts();
  sum.name = s.name;
  sum.kind = s.kind;
  sum.particles = plate ? 1 : 2;
  sum.wall_s = wall;
  sum.particle_steps_per_s = wall > 0.0 ? static_cast<double>(r.steps * sum.particles) / wall : 0.0;
  sum.threads = threads;
  sum.impacts = l.size();
  sum.energy_J = l.size() ? l.energy_J[0] : 0.5 * r.effective_mass_kg * r.normal_speed_m_s * r.normal_speed_m_s;
  sum.scene = s;
  if (plate) {
    acoustics::write_impacts_csv(out.path() / "impacts.csv", l);
    if (s.acoustics.enabled && !s.acoustics.sensors.empty()) {
      acoustics::AcousticsConfig cfg = millsound::acoustics_config(s);
      sum.acoustics = acoustics::synthesise_to_directory(plate_to_acoustics(l), cfg, out.path());
    }
  }
  const nlohmann::json j = sum;
  write_text_file(out.path() / "summary.json", j.dump(2) + "\n");
  out.commit();
  return j;
}

namespace {

/// The scene material as the convergence study's impact uses it: the given restitution, no friction.
kernels::Material frictionless(const Material& m, double restitution) {
  kernels::Material k = m;
  k.restitution = restitution;
  k.friction = 0.0;
  k.rolling_friction = 0.0;
  k.normal_damping_coefficient.reset();  // damping from the restitution asked for
  return k;
}

struct ImpactMeasure {
  double peak_force_n = 0.0, duration_s = 0.0, max_overlap_m = 0.0, rebound_speed = 0.0;
};

/// One ball (radius of the scene) on the plane y = 0, no gravity, approaching at `speed`; contact data from
/// the engine's wall events (onset interpolated within the step), rebound speed after separation.
ImpactMeasure plane_impact(const Scene& s, double restitution, double dt_s, double max_fraction, double speed) {
  kernels::EngineConfig c;
  const double radius = 0.5 * s.particles.diameter_m;
  c.particle_material = frictionless(s.particles.material, restitution);
  c.wall_material = frictionless(s.wall, restitution);
  c.particle_radius_m = radius;
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  c.dt_s = dt_s;
  c.max_dt_rayleigh_fraction = max_fraction;
  c.max_overlap_ratio = 0.5;  // measure, do not stop: the coarse steps are part of the study
  c.record_wall_events = true;
  c.skin_m = 0.2 * radius;
  // a box a few radii wide: the ball moves less than a radius, and a small box keeps the cell grid tiny so
  // the wall time is that of the steps, not of setting up the grid
  c.domain.lo = {-4.0 * radius, -0.5 * radius, -4.0 * radius};
  c.domain.hi = {4.0 * radius, 6.0 * radius, 4.0 * radius};
  c.planes.push_back(kernels::PlaneWall{});
  const kernels::ParticleInit p{{0.0, radius + 0.3 * speed * dt_s, 0.0}, {0.0, -speed, 0.0}, {}, 0.0};
  kernels::Engine e(c, {&p, 1});
  const double m = kernels::sphere_mass(radius, s.particles.material.density_kg_m3);
  const double t_hertz = kernels::hertz_contact_duration(kernels::effective_modulus(c.particle_material, c.wall_material), radius, m, speed);
  const auto max_steps = static_cast<kernels::StepCount>(10.0 * t_hertz / dt_s) + 20;
  ImpactMeasure r;
  for (kernels::StepCount k = 0; k < max_steps; ++k) {
    try {
      e.step();
    } catch (const kernels::NumericalError& err) {  // the engine's guards as the mill's error (api.hpp)
      throw NumericalFailure(err.what());
    }
    r.max_overlap_m = std::max(r.max_overlap_m, e.monitors().max_overlap_ratio * radius);
    if (!e.wall_contact_ends().empty()) {
      r.peak_force_n = e.wall_contact_ends().front().peak_normal_force_n;
      r.duration_s = e.wall_contact_ends().front().duration_s;
      r.rebound_speed = e.particles().vy[0];
      return r;
    }
  }
  throw std::runtime_error("convergence: the plane impact at dt = " + std::to_string(dt_s) + " s did not end within " +
                           std::to_string(max_steps) + " steps");
}

double rel(double value, double reference) {
  return reference != 0.0 ? std::fabs(value - reference) / std::fabs(reference) : std::fabs(value);
}

}  // namespace

std::vector<HertzImpactPoint> hertz_impact_convergence(const Scene& scene, const std::vector<double>& fractions) {
  if (fractions.empty()) return {};
  const double radius = 0.5 * scene.particles.diameter_m;
  const double speed = scene.plate.impact_speed_mps;
  const double rayleigh = rayleigh_time(scene);
  const double max_fraction = *std::max_element(fractions.begin(), fractions.end()) * (1.0 + 1e-9);
  const auto elastic_p = frictionless(scene.particles.material, 1.0);
  const auto elastic_w = frictionless(scene.wall, 1.0);
  const double es = kernels::effective_modulus(elastic_p, elastic_w);
  const double m = kernels::sphere_mass(radius, scene.particles.material.density_kg_m3);
  const double f_hertz = kernels::hertz_peak_force(es, radius, m, speed);
  const double t_hertz = kernels::hertz_contact_duration(es, radius, m, speed);
  const double d_hertz = kernels::hertz_max_overlap(es, radius, m, speed);
  // restitution: the ball's and the wall's, combined as the engine does (it takes the contact's materials)
  const double e_req = std::min(scene.particles.material.restitution, scene.wall.restitution);
  std::vector<HertzImpactPoint> out;
  for (double f : fractions) {
    const double dt = f * rayleigh;
    HertzImpactPoint pt;
    pt.dt_rayleigh_fraction = f;
    pt.steps_per_contact = t_hertz / dt;
    std::vector<double> times;
    ImpactMeasure el;
    double total = 0.0;
    while (times.size() < 3 || (total < 0.02 && times.size() < 200)) {  // median of >= 3 repetitions
      const auto t0 = Clock::now();
      el = plane_impact(scene, 1.0, dt, max_fraction, speed);
      times.push_back(seconds_since(t0));
      total += times.back();
    }
    std::sort(times.begin(), times.end());
    pt.wall_s = times[times.size() / 2];
    pt.peak_force_error = rel(el.peak_force_n, f_hertz);
    pt.duration_error = rel(el.duration_s, t_hertz);
    pt.max_overlap_error = rel(el.max_overlap_m, d_hertz);
    const ImpactMeasure damped = plane_impact(scene, e_req, dt, max_fraction, speed);
    pt.restitution_error = rel(damped.rebound_speed / speed, e_req);
    out.push_back(pt);
  }
  return out;
}

}  // namespace millsound::drum
