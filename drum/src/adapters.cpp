// The mill's adapters: a scene as the DEM engine's configuration (scene -> kernels), as the acoustics module's
// configuration and impact frame (scene -> acoustics), and the synthesis of an impact list with a scene.
#include "millsound/drum/adapters.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/bed.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/normal_impact.hpp"

namespace millsound {
namespace drum {

kernels::Material to_kernels(const Material& m, double density) {
  kernels::Material k;
  k.youngs_modulus_pa = m.youngs_modulus_pa;
  k.poisson_ratio = m.poisson_ratio;
  k.density_kg_m3 = density;
  k.restitution = m.restitution;
  k.friction = m.friction;
  k.rolling_friction = m.rolling_friction;
  if (m.normal_damping_coefficient > 0.0) k.normal_damping_coefficient = m.normal_damping_coefficient;
  return k;
}

double rayleigh_time(const Scene& s) {
  double d_min = s.particles.diameter_m;
  if (!s.particles.size_distribution.diameters_m.empty())
    d_min = *std::min_element(s.particles.size_distribution.diameters_m.begin(), s.particles.size_distribution.diameters_m.end());
  const kernels::Material pm = to_kernels(s.particles.material, s.particles.density_kg_m3);
  const kernels::Material wm = to_kernels(s.wall, s.particles.density_kg_m3);
  return std::min(kernels::rayleigh_time(0.5 * d_min, pm), kernels::rayleigh_time(0.5 * d_min, wm));
}

kernels::EngineConfig engine_config(const Scene& s, bool record_events) {
  kernels::EngineConfig c;
  c.particle_material = to_kernels(s.particles.material, s.particles.density_kg_m3);
  c.wall_material = to_kernels(s.wall, s.particles.density_kg_m3);
  c.polydisperse = !s.particles.size_distribution.diameters_m.empty();
  c.particle_radius_m = 0.5 * (c.polydisperse ? max_diameter(s) : s.particles.diameter_m);
  c.gravity_m_s2 = {s.gravity_m_s2[0], s.gravity_m_s2[1], s.gravity_m_s2[2]};
  c.dt_s = s.time.dt_s;
  c.skin_m = s.time.skin_m;
  c.record_wall_events = record_events;
  const double d = max_diameter(s);
  if (s.kind != "drum") return c;  // the single-contact scenes' engines: single_contact_spec() + run_single_contact()
  const double radius = 0.5 * s.drum.diameter_m;
  const double margin = 2.0 * d;
  c.domain.lo = {-radius - margin, -radius - margin, 0.0};
  c.domain.hi = {radius + margin, radius + margin, s.drum.length_m};
  c.domain.periodic = {false, false, true};
  kernels::CylinderWall cyl;
  cyl.radius_m = radius;
  cyl.lifters.count = s.drum.lifters.count;
  cyl.lifters.height_m = s.drum.lifters.height_m;
  cyl.lifters.width_m = s.drum.lifters.width_m;
  c.cylinder = cyl;
  return c;
}

acoustics::ImpactList plate_to_acoustics(const acoustics::ImpactList& in) {
  acoustics::ImpactList out = in;
  out.y_m = in.z_m;
  out.z_m = in.y_m;
  return out;
}

}  // namespace drum

/// Paper 2.2's calibration impact under the scene's own contact law (api.hpp).
acoustics::ReferenceImpact reference_impact(const drum::Scene& s) {
  acoustics::ReferenceImpact ref;  // the experiment's ball (radius, density) and speed
  const kernels::EngineConfig engine = drum::engine_config(s, false);
  const kernels::Material& ball = engine.particle_material;
  const kernels::Material& plate = engine.wall_material;
  ref.body.youngs_modulus_pa = ball.youngs_modulus_pa;
  ref.body.poisson_ratio = ball.poisson_ratio;
  ref.body.wall_youngs_modulus_pa = plate.youngs_modulus_pa;
  ref.body.wall_poisson_ratio = plate.poisson_ratio;
  ref.body.wall_radius_m = 0.0;  // a flat plate
  // walls contact with the wall material's restitution (kernels README); flat plate: R* = R, m* = m
  const kernels::ContactLaw law = kernels::make_contact_law(ball, plate, plate);
  const double mass = kernels::sphere_mass(ref.body.radius_m, ref.body.density_kg_m3);
  ref.peak_force_N = kernels::normal_impact(law, ref.body.radius_m, mass, ref.speed_mps).peak_force_n;
  return ref;
}

acoustics::AcousticsConfig acoustics_config(const drum::Scene& s, double omega_rad_s, double drum_angle0_rad) {
  acoustics::AcousticsConfig c;
  c.modes.clear();
  for (const auto& m : s.acoustics.modes) c.modes.push_back({m.f_hz, m.amplitude_pa, m.phase_rad, m.beta_per_s});
  c.alpha_per_m = std::numbers::ln2 / s.acoustics.halving_distance_m;  // δ(x) = exp(−αx) halves every halving distance
  c.amplitude_law = acoustics::parse_amplitude_law(s.acoustics.amplitude_law);
  c.reference = reference_impact(s);
  c.body.radius_m = 0.5 * s.particles.diameter_m;
  c.body.density_kg_m3 = s.particles.density_kg_m3;
  c.body.youngs_modulus_pa = s.particles.material.youngs_modulus_pa;
  c.body.poisson_ratio = s.particles.material.poisson_ratio;
  c.body.wall_youngs_modulus_pa = s.wall.youngs_modulus_pa;
  c.body.wall_poisson_ratio = s.wall.poisson_ratio;
  const bool plate = s.kind == "plate_impact";
  c.body.wall_radius_m = plate ? 0.0 : 0.5 * s.drum.diameter_m;
  for (const auto& sp : s.acoustics.sensors) {
    acoustics::Sensor a;
    a.name = sp.name;
    a.mount = acoustics::parse_sensor_mount(plate ? std::string("plate") : sp.mount);
    a.theta_rad = sp.theta_rad;
    a.axial_m = sp.axial_m;
    a.x_m = sp.distance_m;  // plate: sensors along +x from the impact point at the origin
    a.y_m = 0.0;
    c.sensors.push_back(a);
  }
  c.geometry.kind = plate ? acoustics::GeometryKind::plate : acoustics::GeometryKind::shell;
  c.geometry.radius_m = 0.5 * s.drum.diameter_m;
  c.geometry.length_m = plate ? 0.0 : s.drum.length_m;
  c.geometry.drum_angle0_rad = drum_angle0_rad;
  c.geometry.omega_rad_per_s = omega_rad_s;
  c.delta_threshold = s.acoustics.min_attenuation;
  c.sample_rate_hz = s.acoustics.sample_rate_hz;
  c.method = acoustics::parse_synthesis_method(s.acoustics.method);
  c.direct_window_s = s.acoustics.window_s;
  if (!s.acoustics.response_file.empty()) {
    std::filesystem::path p = s.acoustics.response_file;
    if (p.is_relative() && !s.source.empty()) p = std::filesystem::path(s.source).parent_path() / p;
    c.response_path = p;
  }
  c.spectrum.window = acoustics::parse_spectrum_window(s.acoustics.spectrum_window);
  c.spectrum.welch_segments = s.acoustics.welch_segments;
  c.spectrum.peak_band_hz = s.acoustics.peak_band_hz;
  c.spectrum.top_k = s.acoustics.top_k;
  c.counted_only = s.acoustics.counted_only;
  return c;
}

/// Drum angle at t = 0 of a re-read impact list (adapters.hpp): lab angle atan2(y, x) − drum-frame θ − Ω t.
double drum::drum_angle0_from_impacts(const acoustics::ImpactList& impacts, double omega, const std::string& origin) {
  auto has_lab_point = [&](std::size_t i) { return impacts.x_m[i] != 0.0 || impacts.y_m[i] != 0.0; };
  auto angle0_of = [&](std::size_t i) {  // drum angle at t = 0 that row i implies
    return std::atan2(impacts.y_m[i], impacts.x_m[i]) - impacts.theta_rad[i] - omega * impacts.t_s[i];
  };
  double c = 0.0, s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < impacts.size(); ++i)
    if (has_lab_point(i)) c += std::cos(angle0_of(i)), s += std::sin(angle0_of(i)), ++n;
  if (n == 0)
    throw drum::SceneError(origin + ": a lab-mounted sensor needs the impacts' lab-frame positions (columns x_m, y_m) to place "
                           "them relative to the turning drum; the list has none. Give the list x_m, y_m or mount the sensor on the shell");
  const double angle0 = std::atan2(s, c);
  constexpr double kTolerance_rad = 1e-6;  // 0.3 µm of arc at R = 0.3 m: rounding, not a speed change
  for (std::size_t i = 0; i < impacts.size(); ++i) {
    if (!has_lab_point(i)) continue;
    const double off = std::remainder(angle0_of(i) - angle0, 2.0 * std::numbers::pi);
    if (std::abs(off) > kTolerance_rad) {
      char buf[640];
      std::snprintf(buf, sizeof buf,
                    ": impact row %zu (t = %.9g s): its lab and drum-frame angles are %.3g rad off a drum turning at a constant "
                    "%.6g rad/s (drum.rpm = %.6g); lab-mounted sensors need a list recorded at the scene's constant speed "
                    "(not during the ramp): set drum.rpm to the run's, or mount the sensor on the shell",
                    i + 2, impacts.t_s[i], off, omega, omega * 30.0 / std::numbers::pi);
      throw drum::SceneError(origin + buf);
    }
  }
  return angle0;
}

nlohmann::json synthesise(const acoustics::ImpactList& impacts, const drum::Scene& scene, const std::filesystem::path& out_dir,
                          const SynthesisWindow& window) {
  acoustics::AcousticsConfig cfg = acoustics_config(scene);
  if (cfg.sensors.empty())
    throw drum::SceneError((scene.source.empty() ? std::string("scene") : scene.source) +
                           ": acoustics.sensors: the scene has no sensors; add one, e.g. --set 'acoustics.sensors=[{theta_rad=-1.5708}]'");
  const bool lab = std::any_of(cfg.sensors.begin(), cfg.sensors.end(), [](const auto& x) { return x.mount == acoustics::SensorMount::lab; });
  if (lab && scene.kind != "plate_impact") {  // a lab sensor sees the drum turn under it: where was the drum at each impact?
    cfg.geometry.omega_rad_per_s = drum::omega_from_rpm(scene.drum.rpm);
    cfg.geometry.drum_angle0_rad = drum::drum_angle0_from_impacts(impacts, cfg.geometry.omega_rad_per_s, "impact list");
  }
  cfg.start_s = window.start_s;
  cfg.end_s = window.end_s;
  drum::StagedDirectory dir(out_dir);
  const nlohmann::json summary = acoustics::synthesise_to_directory(
      scene.kind == "plate_impact" ? drum::plate_to_acoustics(impacts) : impacts, cfg, dir.path());
  nlohmann::json out = summary;
  out["scene"] = drum::scene_to_json(scene);
  drum::write_text_file(dir.path() / "summary.json", out.dump(2) + "\n");
  dir.commit();
  return out;
}

}  // namespace millsound
