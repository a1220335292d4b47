// The mill's adapters: a scene as the DEM engine's configuration (scene -> kernels), as the acoustics module's
// configuration and impact frame (scene -> acoustics), and the synthesis of an impact list with a scene.
#include "adapters.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "bed.hpp"
#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/normal_impact.hpp"
#include "millsound/kernels/time_step.hpp"

namespace millsound {
namespace drum {

double rayleigh_time(const Scene& s) { return kernels::contact_rayleigh_time(engine_config(s, false), 0.5 * min_diameter(s)); }

double ball_mass(const Scene& s) { return kernels::sphere_mass(0.5 * s.particles.diameter_m, s.particles.material.density_kg_m3); }

kernels::EngineConfig engine_config(const Scene& s, bool record_events) {
  kernels::EngineConfig c;
  c.particle_material = s.particles.material;
  c.wall_material = s.wall;
  c.polydisperse = !s.particles.size_distribution.diameters_m.empty();
  c.particle_radius_m = 0.5 * (c.polydisperse ? max_diameter(s) : s.particles.diameter_m);
  c.gravity_m_s2 = {s.gravity_m_s2[0], s.gravity_m_s2[1], s.gravity_m_s2[2]};
  c.dt_s = s.time.dt_s;
  c.dt_rayleigh_fraction = s.time.dt_rayleigh_fraction;  // unused (dt_s is resolved); kernels::stable_dt reads it
  c.skin_m = s.time.skin_m;
  c.record_wall_events = record_events;
  const double d = max_diameter(s);
  if (s.kind != SceneKind::drum) return c;  // the single-contact scenes' engines: single_contact_spec() + run_single_contact()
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
  c.amplitude_law = s.acoustics.amplitude_law;
  c.reference = reference_impact(s);
  c.body.radius_m = 0.5 * s.particles.diameter_m;
  c.body.density_kg_m3 = s.particles.material.density_kg_m3;
  c.body.youngs_modulus_pa = s.particles.material.youngs_modulus_pa;
  c.body.poisson_ratio = s.particles.material.poisson_ratio;
  c.body.wall_youngs_modulus_pa = s.wall.youngs_modulus_pa;
  c.body.wall_poisson_ratio = s.wall.poisson_ratio;
  const bool plate = s.kind == drum::SceneKind::plate_impact;
  c.body.wall_radius_m = plate ? 0.0 : 0.5 * s.drum.diameter_m;
  for (const auto& sp : s.acoustics.sensors) {
    acoustics::Sensor a;
    a.name = sp.name;
    a.mount = plate ? acoustics::SensorMount::plate : sp.mount;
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
  c.method = s.acoustics.method;
  c.direct_window_s = s.acoustics.window_s;
  if (!s.acoustics.response_file.empty()) {
    std::filesystem::path p = s.acoustics.response_file;
    if (p.is_relative() && !s.source.empty()) p = std::filesystem::path(s.source).parent_path() / p;
    c.response_path = p;
  }
  c.spectrum.window = s.acoustics.spectrum_window;
  c.spectrum.welch_segments = s.acoustics.welch_segments;
  c.spectrum.peak_band_hz = s.acoustics.peak_band_hz;
  c.spectrum.top_k = s.acoustics.top_k;
  c.counted_only = s.acoustics.counted_only;
  return c;
}

acoustics::SynthesisSummary synthesise(const acoustics::ImpactList& impacts, const drum::Scene& scene, const std::filesystem::path& out_dir,
                                       const SynthesisWindow& window) {
  acoustics::AcousticsConfig cfg = acoustics_config(scene);
  if (cfg.sensors.empty())
    throw drum::SceneError((scene.source.empty() ? std::string("scene") : scene.source) +
                           ": acoustics.sensors: the scene has no sensors; add one, e.g. --set 'acoustics.sensors=[{theta_rad=-1.5708}]'");
  const bool lab = std::any_of(cfg.sensors.begin(), cfg.sensors.end(), [](const auto& x) { return x.mount == acoustics::SensorMount::lab; });
  if (lab && scene.kind != drum::SceneKind::plate_impact) {  // a lab sensor sees the drum turn under it: where was the drum at each impact?
    cfg.geometry.omega_rad_per_s = drum::omega_from_rpm(scene.drum.rpm);
    try {
      cfg.geometry.drum_angle0_rad = acoustics::drum_angle0_from_impacts(impacts, cfg.geometry.omega_rad_per_s);
    } catch (const std::invalid_argument& e) {
      throw drum::SceneError(std::string("impact list: ") + e.what());
    }
  }
  cfg.start_s = window.start_s;
  cfg.end_s = window.end_s;
  drum::StagedDirectory dir(out_dir);
  const acoustics::SynthesisSummary summary = acoustics::synthesise_to_directory(
      scene.kind == drum::SceneKind::plate_impact ? drum::plate_to_acoustics(impacts) : impacts, cfg, dir.path());
  nlohmann::json out = summary;
  out["scene"] = drum::scene_to_json(scene);
  drum::write_text_file(dir.path() / "summary.json", out.dump(2) + "\n");
  dir.commit();
  return summary;
}

}  // namespace millsound
