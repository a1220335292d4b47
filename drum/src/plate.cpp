// The single-impact scene of paper section 2.2 (one ball on the plate y = 0): its run, and the dt convergence of
// the Hertz impact behind `millsound convergence`.
#include "millsound/drum/plate.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <span>
#include <stdexcept>

#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/adapters.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "wall_clock.hpp"

namespace millsound::drum {

/// The single-impact scene of paper section 2.2: one ball hits the plate y = 0 at impact_speed_mps.
nlohmann::json run_plate(const Scene& s, StagedDirectory& out, int threads) {
  const auto t0 = Clock::now();
  const double g = 9.81;
  const double r = 0.5 * s.particles.diameter_m;
  const double v = s.plate.impact_speed_mps;
  const double v_start2 = v * v - 2.0 * g * s.plate.gap_m;  // free fall over the gap adds 2 g gap to v²
  if (v_start2 <= 0.0)
    throw SceneError(s.source + ": plate.gap_m: the ball would reach " + std::to_string(v) +
                           " m/s only by falling; lower plate.gap_m below v²/2g = " + std::to_string(v * v / (2 * g)) + " m");
  kernels::ParticleInit ball;
  ball.position_m = {0.0, r + s.plate.gap_m, 0.0};
  ball.velocity_m_s = {0.0, -std::sqrt(v_start2), 0.0};
  kernels::Engine engine(engine_config(s, true), std::span(&ball, 1));  // the impact is the measurement: always record
  ImpactRecorder rec(s.impacts.min_normal_velocity_mps, 0.0);
  const kernels::Material pm = engine_config(s, false).particle_material;
  const kernels::Material wm = engine_config(s, false).wall_material;
  const double e_star = kernels::effective_modulus(pm, wm);
  const double mass = kernels::sphere_mass(r, s.particles.density_kg_m3);
  const double f_hertz = kernels::hertz_peak_force(e_star, r, mass, v);
  const double t_hertz = kernels::hertz_contact_duration(e_star, r, mass, v);
  const auto max_steps = static_cast<std::uint64_t>((s.plate.gap_m / v + 10.0 * t_hertz) / s.time.dt_s) + 10;
  std::uint64_t steps = 0;
  double rebound = 0.0, t_end = -1.0;
  while (t_end < 0.0) {
    if (steps >= max_steps)
      throw NumericalFailure("plate_impact: the contact did not end within " + std::to_string(max_steps) + " steps (10 Hertz durations)");
    engine.step(1);
    ++steps;
    rec.observe(engine);
    if (!engine.wall_contact_ends().empty()) {
      const auto& e = engine.wall_contact_ends().front();
      t_end = e.t_onset_s + e.duration_s;
      const auto p = engine.particles();
      rebound = p.vy[0] + g * (engine.time_s() - t_end);  // back to the contact end against gravity
    }
  }
  const auto after = static_cast<std::uint64_t>(std::llround(s.plate.after_s / s.time.dt_s));
  engine.step(after);
  steps += after;
  const double wall = seconds_since(t0);
  const auto& l = rec.impacts();
  nlohmann::json j;
  j["name"] = s.name;
  j["kind"] = s.kind;
  j["particles"] = 1;
  j["dt_s"] = s.time.dt_s;
  j["steps"] = steps;
  j["simulated_s"] = engine.time_s();
  j["wall_s"] = wall;
  j["particle_steps_per_s"] = wall > 0.0 ? static_cast<double>(steps) / wall : 0.0;
  j["threads"] = threads;
  j["impacts"] = l.size();
  j["impact_speed_mps"] = l.size() ? l.vn_mps[0] : 0.0;
  j["peak_force_N"] = l.size() ? l.peak_force_N[0] : 0.0;
  j["contact_duration_s"] = l.size() ? l.duration_s[0] : 0.0;
  j["restitution"] = l.size() ? rebound / l.vn_mps[0] : 0.0;
  j["energy_J"] = l.size() ? l.energy_J[0] : 0.0;
  j["hertz"] = {{"peak_force_N", f_hertz}, {"contact_duration_s", t_hertz}, {"effective_modulus_pa", e_star}};
  j["steps_per_contact"] = t_hertz / s.time.dt_s;
  j["phases"] = nlohmann::json::array({{{"name", "impact"}, {"steps", steps}, {"wall_s", wall}, {"simulated_s", engine.time_s()}, {"particle_steps_per_s", j["particle_steps_per_s"]}}});
  j["scene"] = scene_to_json(s);
  acoustics::write_impacts_csv(out.path() / "impacts.csv", l);
  if (s.acoustics.enabled && !s.acoustics.sensors.empty()) {
    acoustics::AcousticsConfig cfg = millsound::acoustics_config(s);
    j["acoustics"] = acoustics::synthesise_to_directory(plate_to_acoustics(l), cfg, out.path());
  }
  write_text_file(out.path() / "summary.json", j.dump(2) + "\n");
  out.commit();
  return j;
}

namespace {

kernels::Material engine_material(const Material& m, double density, double restitution) {
  kernels::Material k;
  k.youngs_modulus_pa = m.youngs_modulus_pa;
  k.poisson_ratio = m.poisson_ratio;
  k.density_kg_m3 = density;
  k.restitution = restitution;
  k.friction = 0.0;
  k.rolling_friction = 0.0;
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
  c.particle_material = engine_material(s.particles.material, s.particles.density_kg_m3, restitution);
  c.wall_material = engine_material(s.wall, s.particles.density_kg_m3, restitution);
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
  const double m = kernels::sphere_mass(radius, s.particles.density_kg_m3);
  const double t_hertz = kernels::hertz_contact_duration(kernels::effective_modulus(c.particle_material, c.wall_material), radius, m, speed);
  const auto max_steps = static_cast<kernels::StepCount>(10.0 * t_hertz / dt_s) + 20;
  ImpactMeasure r;
  for (kernels::StepCount k = 0; k < max_steps; ++k) {
    e.step();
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
  const auto elastic_p = engine_material(scene.particles.material, scene.particles.density_kg_m3, 1.0);
  const auto elastic_w = engine_material(scene.wall, scene.particles.density_kg_m3, 1.0);
  const double es = kernels::effective_modulus(elastic_p, elastic_w);
  const double m = kernels::sphere_mass(radius, scene.particles.density_kg_m3);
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
