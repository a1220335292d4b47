// millsound::run / resume: the production run of a scene (fill → settle → rotate → steady state → record, or
// the single plate impact), its outputs, checkpoints and the acoustics hand-off.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/bed.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/monitors.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/simulation.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound {

Interrupted::Interrupted(const std::filesystem::path& d, double simulated_s)
    : std::runtime_error("interrupted at t = " + std::to_string(simulated_s) + " s simulated; checkpoint written to " +
                         d.string() + "; continue with: millsound run --resume " + d.string()),
      dir(d) {}

acoustics::AcousticsConfig acoustics_config(const drum::Scene& s, double omega_rad_s, double drum_angle0_rad) {
  acoustics::AcousticsConfig c;
  c.modes.clear();
  for (const auto& m : s.acoustics.modes) c.modes.push_back({m.f_hz, m.amplitude_pa, m.phase_rad, m.beta_per_s});
  c.alpha_per_m = std::numbers::ln2 / s.acoustics.halving_distance_m;  // δ(x) = exp(−αx) halves every halving distance
  c.amplitude_law = acoustics::parse_amplitude_law(s.acoustics.amplitude_law);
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

namespace {

/// The plate lies in the lab x–z plane (normal +y, gravity −y); acoustics measures plate distances in its
/// x–y plane, so the impact point's z becomes acoustics' y.
acoustics::ImpactList plate_to_acoustics(const acoustics::ImpactList& in) {
  acoustics::ImpactList out = in;
  out.y_m = in.z_m;
  out.z_m = in.y_m;
  return out;
}

}  // namespace

/// Drum angle at t = 0 for lab-mounted sensors of a re-read impact list turning at omega: from the impacts'
/// own two point forms, lab angle atan2(y, x) − drum-frame θ − Ω t (circular mean over the rows that carry a
/// lab position). Throws naming the fix when no row has one, or when the rows do not follow one constant speed.
static double drum_angle0_from_impacts(const acoustics::ImpactList& impacts, double omega, const std::string& origin) {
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
    cfg.geometry.drum_angle0_rad = drum_angle0_from_impacts(impacts, cfg.geometry.omega_rad_per_s, "impact list");
  }
  cfg.start_s = window.start_s;
  cfg.end_s = window.end_s;
  drum::StagedDirectory dir(out_dir);
  const nlohmann::json summary = acoustics::synthesise_to_directory(
      scene.kind == "plate_impact" ? plate_to_acoustics(impacts) : impacts, cfg, dir.path());
  nlohmann::json out = summary;
  out["scene"] = drum::scene_to_json(scene);
  drum::write_text_file(dir.path() / "summary.json", out.dump(2) + "\n");
  dir.commit();
  return out;
}

namespace {

using Clock = std::chrono::steady_clock;
double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// ---- checkpoint files: engine.bin, state.json, scene.toml, then manifest.json (sizes and checksums) ----

const char* const kCheckpointFiles[] = {"engine.bin", "state.json", "scene.toml"};

/// FNV-1a 64-bit hash: detects a damaged checkpoint file (not a cryptographic guarantee).
std::string fnv1a64_hex(std::string_view data) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : data) h = (h ^ c) * 0x100000001b3ull;
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string read_binary(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw drum::SceneError(file.string() + ": checkpoint file missing or unreadable; the checkpoint is incomplete, start the run afresh");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// The checkpoint's files, verified against manifest.json (present, sizes, checksums); throws SceneError
/// naming the file and what is wrong.
std::map<std::string, std::string> read_checkpoint(const std::filesystem::path& ck) {
  const std::filesystem::path mf = ck / "manifest.json";
  if (!std::filesystem::exists(mf))
    throw drum::SceneError(mf.string() + ": missing; the checkpoint is incomplete (interrupted while it was written?) or was "
                           "written by an older millsound; start the run afresh");
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(read_binary(mf));
  } catch (const nlohmann::json::exception& e) {
    throw drum::SceneError(mf.string() + ": damaged, not valid JSON (" + e.what() + "); start the run afresh");
  }
  std::map<std::string, std::string> files;
  for (const char* name : kCheckpointFiles) {
    const std::filesystem::path f = ck / name;
    std::uint64_t bytes = 0;
    std::string hash;
    try {
      bytes = manifest.at("files").at(name).at("bytes").get<std::uint64_t>();
      hash = manifest.at("files").at(name).at("fnv1a64").get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      throw drum::SceneError(mf.string() + ": damaged, no valid entry for " + name + " (" + e.what() + "); start the run afresh");
    }
    std::string data = read_binary(f);
    if (data.size() != bytes)
      throw drum::SceneError(f.string() + ": " + (data.size() < bytes ? "truncated" : "damaged") + ": " + std::to_string(data.size()) +
                             " bytes, the checkpoint manifest says " + std::to_string(bytes) + "; start the run afresh");
    if (fnv1a64_hex(data) != hash)
      throw drum::SceneError(f.string() + ": damaged: its checksum (FNV-1a " + fnv1a64_hex(data) + ") differs from the manifest's (" +
                             hash + "); start the run afresh");
    files[name] = std::move(data);
  }
  return files;
}

enum Phase : int { kSettle = 0, kRotate = 1, kRecord = 2, kDone = 3 };
const char* const kPhaseNames[] = {"settle", "rotate", "record", "done"};

/// Everything besides the engine that a checkpoint must restore for a bitwise identical continuation.
struct DriverState {
  int phase = kSettle;
  std::uint64_t phase_steps[3] = {0, 0, 0};
  double phase_wall_s[3] = {0.0, 0.0, 0.0};
  double fill_wall_s = 0.0;
  std::uint64_t fill_steps = 0;            // steps of the frictionless compaction (its own engine)
  double fill_level_compacted = 0.0;       // FL measured at the end of the compaction (after the surplus is removed)
  double fill_solid_fraction_compacted = 0.0;  // interior solid fraction of the compacted bed, sets the count
  std::int64_t particles_inserted = 0;     // the surplus inserted before the count is known
  double fill_solid_fraction = 0.0;        // bulk solid fraction of the settled bed's interior
  double fill_level_envelope = 0.0;        // area under the settled bed's ball-top profile / πR²
  std::int64_t particles = 0;
  double fill_level = 0.0;                 // achieved, measured after settling
  std::uint64_t rotate_steps_target = 0;   // fixed steady state: steps of rotation before recording
  // auto steady state: window means of KE and power
  double win_ke = 0.0, win_power = 0.0;
  double win_ke_sq = 0.0, win_power_sq = 0.0;  // sums of squares: the fluctuation within a window
  double prev_ke_sd = 0.0, prev_power_sd = 0.0;
  std::uint64_t win_samples = 0;
  std::uint64_t win_start_step = 0;
  double prev_ke = 0.0, prev_power = 0.0;
  bool have_prev = false;
  double steady_at_s = 0.0;                // rotation time when the steady state was declared
  double record_start_s = 0.0;
  double record_angle0_rad = 0.0;          // drum angle at t = 0 extrapolated from the recording start
  // recording-window means
  double rec_ke = 0.0, rec_torque = 0.0, rec_power = 0.0, rec_bed_omega = 0.0, rec_shell_omega = 0.0;
  double rec_surface_angle = 0.0, rec_corotating = 0.0;  // free-surface angle (rad), co-rotating fraction
  double rec_airborne = 0.0;                              // fraction of balls in flight above the bed
  double rec_axial = 0.0;                                 // axial share of the translational motion (3D flow)
  std::uint64_t rec_samples = 0;
  std::vector<drum::MonitorSample> monitors;
  nlohmann::json origin;                   // where the bed came from: fill method, or the imported file

  nlohmann::json to_json() const {
    nlohmann::json j;
    j["phase"] = phase;
    j["phase_steps"] = std::vector<std::uint64_t>(std::begin(phase_steps), std::end(phase_steps));
    j["phase_wall_s"] = std::vector<double>(std::begin(phase_wall_s), std::end(phase_wall_s));
    j["fill_wall_s"] = fill_wall_s;
    j["fill_steps"] = fill_steps;
    j["fill_level_compacted"] = fill_level_compacted;
    j["fill_solid_fraction_compacted"] = fill_solid_fraction_compacted;
    j["particles_inserted"] = particles_inserted;
    j["fill_solid_fraction"] = fill_solid_fraction;
    j["fill_level_envelope"] = fill_level_envelope;
    j["particles"] = particles;
    j["fill_level"] = fill_level;
    j["rotate_steps_target"] = rotate_steps_target;
    j["win"] = {win_ke, win_power, prev_ke, prev_power, steady_at_s, record_start_s, record_angle0_rad};
    j["win_sq"] = {win_ke_sq, win_power_sq, prev_ke_sd, prev_power_sd};
    j["win_samples"] = win_samples;
    j["win_start_step"] = win_start_step;
    j["have_prev"] = have_prev;
    j["rec"] = {rec_ke, rec_torque, rec_power, rec_bed_omega, rec_shell_omega, rec_surface_angle, rec_corotating, rec_airborne, rec_axial};
    j["rec_samples"] = rec_samples;
    for (const drum::MonitorSample& m : monitors) j["monitors"].push_back(m.to_array());
    j["origin"] = origin;
    return j;
  }
  void from_json(const nlohmann::json& j) {
    phase = j.at("phase");
    for (int i = 0; i < 3; ++i) phase_steps[i] = j.at("phase_steps").at(i), phase_wall_s[i] = j.at("phase_wall_s").at(i);
    fill_wall_s = j.at("fill_wall_s");
    fill_steps = j.at("fill_steps");
    fill_level_compacted = j.at("fill_level_compacted");
    fill_solid_fraction_compacted = j.at("fill_solid_fraction_compacted");
    particles_inserted = j.at("particles_inserted");
    fill_solid_fraction = j.at("fill_solid_fraction");
    fill_level_envelope = j.at("fill_level_envelope");
    particles = j.at("particles");
    fill_level = j.at("fill_level");
    rotate_steps_target = j.at("rotate_steps_target");
    const auto& w = j.at("win");
    win_ke = w.at(0), win_power = w.at(1), prev_ke = w.at(2), prev_power = w.at(3), steady_at_s = w.at(4),
    record_start_s = w.at(5), record_angle0_rad = w.at(6);
    const auto& wq = j.at("win_sq");
    win_ke_sq = wq.at(0), win_power_sq = wq.at(1), prev_ke_sd = wq.at(2), prev_power_sd = wq.at(3);
    win_samples = j.at("win_samples");
    win_start_step = j.at("win_start_step");
    have_prev = j.at("have_prev");
    const auto& r = j.at("rec");
    rec_ke = r.at(0), rec_torque = r.at(1), rec_power = r.at(2), rec_bed_omega = r.at(3), rec_shell_omega = r.at(4);
    rec_surface_angle = r.at(5), rec_corotating = r.at(6);
    rec_airborne = r.size() > 7 ? r.at(7).get<double>() : 0.0;  // checkpoints before airborne_fraction
    rec_axial = r.size() > 8 ? r.at(8).get<double>() : 0.0;     // checkpoints before axial_velocity_fraction
    rec_samples = j.at("rec_samples");
    monitors.clear();
    for (const auto& row : j.at("monitors")) monitors.push_back(drum::MonitorSample::from_array(row.get<std::vector<double>>()));
    if (j.contains("origin")) origin = j.at("origin");  // checkpoints before imported beds: a fill
  }
};

class Driver {
 public:
  Driver(const drum::Scene& scene, const RunOptions& opt) : s_(scene), opt_(opt) {
    dt_ = s_.time.dt_s;
    omega_target_ = omega_from_rpm_(s_.drum.rpm);
    settle_steps_ = steps_for(s_.time.settle_s);
    record_steps_ = steps_for(s_.time.record_s);
    ramp_steps_ = steps_for(s_.drum.ramp_s);
    monitor_every_ = static_cast<std::uint64_t>(s_.output.monitors_every);
    window_steps_ = std::max<std::uint64_t>(1, steps_for(s_.time.steady_window_s));
    max_rotate_steps_ = steps_for(s_.time.max_s);
    const auto& w = s_.output.means_window_s;
    if (!w.empty() && s_.time.steady == "fixed" && w[1] > s_.time.steady_s + s_.time.record_s + 1e-9)
      throw drum::SceneError((s_.source.empty() ? std::string("scene") : s_.source) + ": output.means_window_s ends at " +
                             std::to_string(w[1]) + " s of rotation, the run turns " + std::to_string(s_.time.steady_s + s_.time.record_s) +
                             " s (time.steady_s + time.record_s); shorten the window or turn longer");
  }

  nlohmann::json run_fresh(drum::StagedDirectory& out) {
    const auto t0 = Clock::now();
    if (!s_.drum.initial_state.empty()) {  // a given bed instead of a fill; time.settle_s still applies
      drum::InitialState b = drum::load_initial_state(s_);
      st_.origin = {{"method", "import"}, {"file", s_.drum.initial_state}, {"format", drum::bed_format_name(b.format)},
                    {"velocities", b.has_velocities}, {"angular_velocities", b.has_angular_velocities},
                    {"start_time_s", b.time_s}, {"max_overlap_ratio", b.fit.max_overlap_ratio}};
      engine_.emplace(std::move(b.engine));
      st_.particles = static_cast<std::int64_t>(b.balls);
      st_.fill_wall_s = seconds_since(t0);
      return drive(out);
    }
    st_.origin = {{"method", s_.drum.fill}};
    // a surplus at φ = kInsertSolidFraction (at least the nominal count, at most what the lattice holds) ...
    const std::int64_t pinned = s_.drum.particle_count;  // > 0: exactly this many balls
    const std::int64_t nominal = pinned > 0 ? pinned : drum::fill_particle_count(s_);
    if (s_.drum.fill == "pour") {
      drum::PourResult poured = drum::pour(s_, nominal);
      st_.fill_steps = poured.steps;
      st_.particles_inserted = nominal;
      engine_.emplace(drum::engine_config(s_, false), poured.balls);
      st_.particles = static_cast<std::int64_t>(poured.balls.size());
      st_.fill_level_compacted = drum::measure_fill(engine_->particles(), 0.5 * s_.drum.diameter_m, s_.drum.length_m).fill_level;
      st_.fill_wall_s = seconds_since(t0);
      return drive(out);
    }
    if (pinned > drum::fill_site_count(s_))
      throw drum::SceneError((s_.source.empty() ? std::string("scene") : s_.source) + ": drum.particle_count = " +
                             std::to_string(pinned) + " balls do not fit the fill lattice of this drum (at most " +
                             std::to_string(drum::fill_site_count(s_)) + "); lower drum.particle_count or enlarge the drum");
    const std::int64_t n = std::max(nominal, std::min(drum::fill_particle_count(s_, drum::kInsertSolidFraction), drum::fill_site_count(s_)));
    st_.particles_inserted = n;
    // ... packed, measured, and cut down to the requested FL at the packing it reached
    const auto settled = compact_bed(drum::fill_sites(s_, n), nominal);
    engine_.emplace(drum::engine_config(s_, false), settled);  // events only in the recording window
    st_.particles = static_cast<std::int64_t>(settled.size());
    st_.fill_wall_s = seconds_since(t0);
    return drive(out);
  }

  /// Continues from a checkpoint verified by read_checkpoint (files = its contents).
  nlohmann::json run_resumed(drum::StagedDirectory& out, const std::filesystem::path& ckpt,
                             const std::map<std::string, std::string>& files) {
    resumed_ = true;
    const std::string state_file = (ckpt / "state.json").string(), engine_file = (ckpt / "engine.bin").string();
    nlohmann::json j;
    bool events = false;
    try {
      j = nlohmann::json::parse(files.at("state.json"));
      st_.from_json(j);
      if (st_.phase < kSettle || st_.phase > kRecord) throw std::out_of_range("phase " + std::to_string(st_.phase) + " is not 0..2");
      events = st_.phase == kRecord && s_.impacts.enabled;
      if (j.contains("wall_events") && j.at("wall_events").get<bool>() != events)
        throw std::out_of_range(std::string("wall_events is ") + (events ? "false" : "true") + " in the " + kPhaseNames[st_.phase] + " phase");
      if (events) {
        recorder_.emplace(s_.impacts.min_normal_velocity_mps, s_.drum.length_m);
        recorder_->load(j.at("recorder"));
      }
    } catch (const std::exception& e) {
      throw drum::SceneError(state_file + ": damaged or inconsistent driver state (" + e.what() + "); start the run afresh");
    }
    engine_.emplace(drum::engine_config(s_, false));
    std::istringstream in(files.at("engine.bin"));
    try {
      engine_->load(in);  // restores the checkpoint's event setting
    } catch (const std::exception& e) {
      throw drum::SceneError(engine_file + ": damaged engine state (" + e.what() + "); start the run afresh");
    }
    if (in.peek() != std::char_traits<char>::eof())
      throw drum::SceneError(engine_file + ": damaged engine state (" + std::to_string(files.at("engine.bin").size() - static_cast<std::size_t>(in.tellg())) +
                             " bytes after its end); start the run afresh");
    if (!j.contains("wall_events"))
      engine_->set_record_wall_events(events);  // written before checkpoints said so (events on throughout): physics unchanged
    else if (engine_->record_wall_events() != events)
      throw drum::SceneError(engine_file + ": wall-event recording is " + (engine_->record_wall_events() ? "on" : "off") +
                             " in the engine state but the run is in the " + kPhaseNames[st_.phase] + " phase (events " +
                             (events ? "on" : "off") + " expected); the checkpoint is inconsistent, start the run afresh");
    if (engine_->particles().size() != static_cast<std::size_t>(st_.particles))
      throw drum::SceneError(engine_file + ": holds " + std::to_string(engine_->particles().size()) + " particles, " + state_file +
                             " says " + std::to_string(st_.particles) + "; the checkpoint is inconsistent, start the run afresh");
    const auto snaps = ckpt.parent_path() / "snapshots";
    if (std::filesystem::exists(snaps)) std::filesystem::copy(snaps, out.path() / "snapshots", std::filesystem::copy_options::recursive);
    for (const char* bed : {"settled.data", "settled.msbed"})  // written before the interruption
      if (std::filesystem::exists(ckpt.parent_path() / bed)) std::filesystem::copy_file(ckpt.parent_path() / bed, out.path() / bed);
    return drive(out);
  }

 private:
  /// The fill phase. The lattice sites (a surplus of balls) settle under gravity with the scene's contacts but
  /// strongly damped (e = 0.3), until the mean kinetic energy per ball is below kRestFraction·m g d (after at
  /// least kMinFillS, at most kMaxFillS): a poured frictional bed. Then the bed is measured (measure_fill: the
  /// solid fraction φ_c of its interior) and the balls above the requested FL are removed from the top — the
  /// highest first, until the remaining solid volume is about FL·π(D/2)²·L·φ_c (paper: FL = the cross-section the
  /// bed occupies, voids included; the count kept is the one within ±10 % whose own measured FL is closest to
  /// the request) — so the bed fills the requested FL at the packing it actually reached. If the
  /// bed is too small to measure φ_c, the nominal count (φ = 0.6) stays. Returns the remaining balls at rest, in
  /// id order; the production engine (the scene's materials and variant) starts from them.
  std::vector<kernels::ParticleInit> compact_bed(const std::vector<kernels::ParticleInit>& sites, std::int64_t nominal) {
    constexpr double kMinFillS = 0.05;      // s: balls at the lattice's 0.03 d gaps start at rest (KE = 0)
    constexpr double kMaxFillS = 1.0;       // s: cap; ~4 free falls across a 0.6 m drum, √(2D/g) = 0.35 s
    constexpr double kRestFraction = 1e-4;  // ½ m v² < 1e-4 m g d: v < √(2e-4 g d) = 5 mm/s for d = 12.7 mm
    constexpr std::uint64_t kChunk = 100;   // steps between kinetic-energy checks
    kernels::EngineConfig c = drum::engine_config(s_, false);
    for (kernels::Material* m : {&c.particle_material, &c.wall_material}) {
      m->restitution = 0.3;
      m->normal_damping_coefficient.reset();
    }
    kernels::Engine fill(c, sites);
    const double mass = kernels::sphere_mass(0.5 * s_.particles.diameter_m, s_.particles.density_kg_m3);
    const double ke_rest = kRestFraction * mass * 9.81 * s_.particles.diameter_m * static_cast<double>(sites.size());
    const std::uint64_t min_steps = steps_for(kMinFillS), max_steps = steps_for(kMaxFillS);
    while (fill.step_count() < max_steps) {
      try {
        fill.step(kChunk);
      } catch (const kernels::NumericalError& e) {
        throw NumericalFailure(std::string("numerical failure in the fill phase at t = ") + std::to_string(fill.time_s()) + " s: " + e.what());
      }
      const kernels::Monitors m = fill.monitors();
      if (fill.step_count() >= min_steps && m.translational_kinetic_energy_j + m.rotational_kinetic_energy_j < ke_rest) break;
    }
    st_.fill_steps = fill.step_count();
    const kernels::ParticleView p = fill.particles();
    const double radius = 0.5 * s_.drum.diameter_m;
    const double phi = drum::measure_fill(p, radius, s_.drum.length_m).bulk_solid_fraction;
    st_.fill_solid_fraction_compacted = phi;
    // keep the lowest balls (by ball top y + r; ties by id) up to the target solid volume
    std::vector<kernels::ParticleId> order(sites.size());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<kernels::ParticleId>(k);
    auto top = [&](kernels::ParticleId id) {
      const kernels::ParticleIndex i = fill.index_of(id);
      return p.y[i] + p.radius(i);
    };
    std::stable_sort(order.begin(), order.end(), [&](kernels::ParticleId a, kernels::ParticleId b) { return top(a) < top(b); });
    auto count_for = [&](double solid_fraction) {
      const double target = s_.drum.fill_level * std::numbers::pi * radius * radius * s_.drum.length_m * solid_fraction;  // m³ of balls
      double volume = 0.0;
      std::size_t n = 0;
      for (; n < order.size(); ++n) {
        const double r = p.radius(fill.index_of(order[n]));
        const double v = 4.0 / 3.0 * std::numbers::pi * r * r * r;
        if (volume + 0.5 * v > target) break;  // the ball whose inclusion comes closer to the target is kept
        volume += v;
      }
      return n;
    };
    // the interior of the cut bed lies deeper than that of the whole surplus (soft balls pack denser under
    // load), and which balls form the surface changes the interior measured, so rather than trust φ of the
    // surplus the count is the one (within ±10 % of that estimate) whose own measured FL is closest to the request
    std::vector<double> kx, ky, kr;
    std::vector<kernels::ParticleId> kid;
    auto measure_first = [&](std::size_t n) {
      kx.clear(), ky.clear(), kr.clear(), kid.clear();
      for (std::size_t k = 0; k < n; ++k) {
        const kernels::ParticleIndex i = fill.index_of(order[k]);
        kx.push_back(p.x[i]), ky.push_back(p.y[i]), kr.push_back(p.radius(i)), kid.push_back(order[k]);
      }
      kernels::ParticleView v;
      v.x = kx, v.y = ky, v.z = kx, v.id = kid, v.radius_array = kr;
      return drum::measure_fill(v, radius, s_.drum.length_m);
    };
    std::size_t keep = std::min(order.size(), static_cast<std::size_t>(nominal));
    if (phi > 0.0 && s_.drum.particle_count == 0) {
      const std::size_t lo = std::max<std::size_t>(1, count_for(0.9 * phi)), hi = count_for(1.1 * phi);
      double best = std::numeric_limits<double>::infinity();
      for (std::size_t n = lo; n <= hi; ++n) {
        const drum::FillMeasure f = measure_first(n);
        const double miss = std::fabs(f.fill_level - s_.drum.fill_level);
        if (f.bulk_solid_fraction > 0.0 && miss < best) best = miss, keep = n, st_.fill_solid_fraction_compacted = f.bulk_solid_fraction;
      }
    }
    std::vector<kernels::ParticleId> kept(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep));
    std::sort(kept.begin(), kept.end());
    std::vector<kernels::ParticleInit> out(kept.size());
    for (std::size_t k = 0; k < out.size(); ++k) {
      const kernels::ParticleIndex i = fill.index_of(kept[k]);
      out[k].position_m = p.position(i);
      out[k].radius_m = sites[kept[k]].radius_m;
    }
    std::vector<kernels::ParticleId> removed(order.begin() + static_cast<std::ptrdiff_t>(keep), order.end());
    fill.remove_particles(removed);
    st_.fill_level_compacted = drum::measure_fill(fill.particles(), radius, s_.drum.length_m).fill_level;
    return out;
  }

  static double omega_from_rpm_(double rpm) { return drum::omega_from_rpm(rpm); }
  std::uint64_t steps_for(double seconds) const { return static_cast<std::uint64_t>(std::llround(seconds / dt_)); }

  double omega_at(std::uint64_t rotate_step) const {
    if (ramp_steps_ == 0 || rotate_step >= ramp_steps_) return omega_target_;
    return omega_target_ * static_cast<double>(rotate_step) / static_cast<double>(ramp_steps_);
  }

  double estimated_total_s() const {
    double rot = s_.time.steady == "fixed" ? s_.time.steady_s
                                           : std::max(s_.drum.ramp_s + 2.0 * s_.time.steady_window_s,
                                                      static_cast<double>(st_.phase_steps[kRotate]) * dt_ + s_.time.steady_window_s);
    if (st_.phase > kRotate) rot = static_cast<double>(st_.phase_steps[kRotate]) * dt_;
    return s_.time.settle_s + rot + s_.time.record_s;
  }

  void sample_monitors() {
    const kernels::Monitors m = engine_->monitors();
    const double ke = m.translational_kinetic_energy_j + m.rotational_kinetic_energy_j;
    const double omega = engine_->cylinder_angular_velocity();
    const double power = -m.cylinder_torque_n_m * omega;  // power drawn by the drive = −T Ω (torque of the bed on the shell)
    const double impacts = recorder_ ? static_cast<double>(std::count(recorder_->impacts().counted.begin(), recorder_->impacts().counted.end(), 1)) : 0.0;
    const double onsets = recorder_ ? static_cast<double>(recorder_->impacts().size()) : 0.0;
    const drum::ShellContacts shell = drum::shell_contacts(engine_->particles(), 0.5 * s_.drum.diameter_m, omega);
    st_.monitors.push_back({engine_->time_s(), ke, m.cylinder_torque_n_m, power, impacts, onsets, omega, m.translational_kinetic_energy_j,
                            m.rotational_kinetic_energy_j, static_cast<double>(shell.count), shell.mean_slip_speed_m_s});
    if (st_.phase == kRotate && s_.time.steady == "auto" && st_.phase_steps[kRotate] > ramp_steps_) {
      st_.win_ke += ke, st_.win_power += power, ++st_.win_samples;
      st_.win_ke_sq += ke * ke, st_.win_power_sq += power * power;
    }
    if (st_.phase == kRecord) {
      st_.rec_ke += ke, st_.rec_torque += m.cylinder_torque_n_m, st_.rec_power += power;
      st_.rec_bed_omega += drum::bed_angular_velocity(engine_->particles());
      st_.rec_shell_omega += drum::shell_layer_angular_velocity(engine_->particles(), 0.5 * s_.drum.diameter_m);
      st_.rec_surface_angle += drum::free_surface_angle(engine_->particles(), 0.5 * s_.drum.diameter_m);
      st_.rec_corotating += drum::corotating_fraction(engine_->particles(), omega_target_);
      st_.rec_airborne += drum::airborne_fraction(engine_->particles(), 0.5 * s_.drum.diameter_m, s_.drum.length_m);
      st_.rec_axial += drum::axial_velocity_fraction(engine_->particles());
      ++st_.rec_samples;
    }
  }

  /// Auto steady state at the end of each window: the KE and power window means differ from the last
  /// window's by less than steady_tolerance (relative), or by less than the fluctuation within the windows
  /// (pooled standard deviation of the samples). The second arm makes small beds, whose window means
  /// scatter by 10-40 % (measured: 488 balls, 0.1 s windows), reach a steady state at all, while a bed still
  /// spinning up cannot pass it: a linear trend makes two consecutive window means differ by 2 sqrt(3) = 3.5
  /// standard deviations of the samples inside them.
  bool steady_window_closed() {
    const std::uint64_t rs = st_.phase_steps[kRotate];
    if (rs <= ramp_steps_ || rs - std::max(ramp_steps_, st_.win_start_step) < window_steps_) return false;
    const double n = static_cast<double>(st_.win_samples);
    const double ke = n > 0 ? st_.win_ke / n : 0.0;
    const double power = n > 0 ? st_.win_power / n : 0.0;
    auto deviation = [n](double sum, double sum_sq) {  // sample standard deviation of one window
      return n > 1 ? std::sqrt(std::max(0.0, (sum_sq - sum * sum / n) / (n - 1.0))) : 0.0;
    };
    const double ke_sd = deviation(st_.win_ke, st_.win_ke_sq), power_sd = deviation(st_.win_power, st_.win_power_sq);
    bool steady = false;
    if (st_.have_prev) {
      const double tol = s_.time.steady_tolerance;
      auto settled = [tol](double now, double before, double sd_now, double sd_before) {
        const double pooled = std::sqrt(0.5 * (sd_now * sd_now + sd_before * sd_before));
        return std::fabs(now - before) < std::max(tol * std::fabs(now), pooled);
      };
      steady = settled(ke, st_.prev_ke, ke_sd, st_.prev_ke_sd) && settled(power, st_.prev_power, power_sd, st_.prev_power_sd);
    }
    st_.prev_ke = ke, st_.prev_power = power, st_.have_prev = true;
    st_.prev_ke_sd = ke_sd, st_.prev_power_sd = power_sd;
    st_.win_ke = st_.win_power = 0.0, st_.win_ke_sq = st_.win_power_sq = 0.0, st_.win_samples = 0, st_.win_start_step = rs;
    return steady;
  }

  void checkpoint(drum::StagedDirectory& out) {
    const auto ck = out.path() / "checkpoint";
    std::filesystem::create_directories(ck);
    std::map<std::string, std::string> files;
    {
      std::ostringstream bin(std::ios::binary);
      engine_->save(bin);
      files["engine.bin"] = bin.str();
    }
    nlohmann::json j = st_.to_json();
    j["wall_events"] = engine_->record_wall_events();  // engine.bin says so too; cross-checked on resume
    if (recorder_) recorder_->save(j["recorder"]);
    files["state.json"] = j.dump();
    files["scene.toml"] = drum::scene_to_toml(s_);
    nlohmann::json manifest;
    for (const auto& [name, data] : files) {
      drum::write_text_file(ck / name, data);
      manifest["files"][name] = {{"bytes", data.size()}, {"fnv1a64", fnv1a64_hex(data)}};
    }
    drum::write_text_file(ck / "manifest.json", manifest.dump(1) + "\n");  // last: a checkpoint without it is incomplete
    out.commit();
    throw Interrupted(out.target(), engine_->time_s());
  }

  void progress(double wall0_s, Clock::time_point t0, const char* phase) {
    if (!opt_.on_progress) return;
    const double now = seconds_since(t0);
    if (now - last_progress_s_ < 0.1) return;
    last_progress_s_ = now;
    Progress p;
    p.phase = phase;
    p.simulated_s = engine_->time_s();
    p.target_s = estimated_total_s();
    p.wall_s = wall0_s + now;
    double steps = 0.0, wall = 0.0;
    for (int i = 0; i < 3; ++i) steps += static_cast<double>(st_.phase_steps[i]), wall += st_.phase_wall_s[i];
    p.particle_steps_per_s = wall > 0.0 ? steps * static_cast<double>(st_.particles) / wall : 0.0;
    opt_.on_progress(p);
  }

  /// Steps the engine in chunks that end on monitor, snapshot and phase boundaries (absolute step numbers, so
  /// a resumed run takes exactly the same chunks), checking the stop flag between chunks.
  nlohmann::json drive(drum::StagedDirectory& out) {
    const auto t0 = Clock::now();
    double wall_before = 0.0;
    for (double w : st_.phase_wall_s) wall_before += w;
    const std::uint64_t vtk_every = static_cast<std::uint64_t>(s_.output.vtk_every);
    if (vtk_every) std::filesystem::create_directories(out.path() / "snapshots");
    while (st_.phase != kDone) {
      const int ph = st_.phase;
      const std::uint64_t phase_len = ph == kSettle ? settle_steps_
                                      : ph == kRecord ? record_steps_
                                      : (s_.time.steady == "fixed" ? steps_for(s_.time.steady_s) : max_rotate_steps_);
      if (st_.phase_steps[ph] >= phase_len) {
        if (ph == kRotate && s_.time.steady == "auto")
          throw NumericalFailure("no steady state after " + std::to_string(s_.time.max_s) +
                                 " s of rotation (KE and power window means still change by more than time.steady_tolerance = " +
                                 std::to_string(s_.time.steady_tolerance) + " between windows); raise time.max_s or time.steady_tolerance, or use time.steady = \"fixed\"");
        if (ph == kSettle) drum::write_run_beds(out.path(), "settled", *engine_, s_);
        advance_phase();
        continue;
      }
      const std::uint64_t abs = engine_->step_count();
      std::uint64_t chunk = std::min(phase_len - st_.phase_steps[ph], monitor_every_ - abs % monitor_every_);
      if (vtk_every) chunk = std::min(chunk, vtk_every - abs % vtk_every);
      if (ph == kRotate && st_.phase_steps[kRotate] < ramp_steps_) chunk = std::min<std::uint64_t>(chunk, 10);
      if (ph == kRotate) engine_->set_cylinder_angular_velocity(omega_at(st_.phase_steps[kRotate]));
      const auto c0 = Clock::now();
      try {
        engine_->step(chunk);
      } catch (const kernels::NumericalError& e) {
        throw NumericalFailure(std::string("numerical failure in the ") + kPhaseNames[ph] + " phase at t = " +
                               std::to_string(engine_->time_s()) + " s: " + e.what());
      }
      st_.phase_wall_s[ph] += seconds_since(c0);
      st_.phase_steps[ph] += chunk;
      if (recorder_) recorder_->observe(*engine_);
      const std::uint64_t now = engine_->step_count();
      if (now % monitor_every_ == 0) sample_monitors();
      if (vtk_every && now % vtk_every == 0) {
        char name[64];
        std::snprintf(name, sizeof name, "step_%010llu.vtp", static_cast<unsigned long long>(now));
        drum::write_vtp(out.path() / "snapshots" / name, engine_->particles(), engine_->time_s());
      }
      if (ph == kRotate && s_.time.steady == "auto" && now % monitor_every_ == 0 && steady_window_closed()) {
        st_.steady_at_s = static_cast<double>(st_.phase_steps[kRotate]) * dt_;
        advance_phase();
      }
      progress(wall_before, t0, kPhaseNames[ph]);
      if ((opt_.stop && opt_.stop->load()) || (opt_.checkpoint_at_step && now >= opt_.checkpoint_at_step && !resumed_))
        checkpoint(out);
    }
    return finish(out);
  }

  void advance_phase() {
    if (st_.phase == kSettle) {
      const drum::FillMeasure f = drum::measure_fill(engine_->particles(), 0.5 * s_.drum.diameter_m, s_.drum.length_m);
      st_.fill_level = f.fill_level;
      st_.fill_solid_fraction = f.bulk_solid_fraction;
      st_.fill_level_envelope = f.envelope_fill_level;
      st_.origin["axial_layering"] = drum::axial_layering(engine_->particles(), s_.drum.length_m);  // of the settled bed
      st_.phase = kRotate;
    } else if (st_.phase == kRotate) {
      if (s_.time.steady == "fixed") st_.steady_at_s = static_cast<double>(st_.phase_steps[kRotate]) * dt_;
      engine_->set_cylinder_angular_velocity(omega_target_);
      st_.record_start_s = engine_->time_s();
      st_.record_angle0_rad = engine_->cylinder_angle_rad() - omega_target_ * engine_->time_s();
      if (s_.impacts.enabled) switch_to_recording();
      st_.phase = kRecord;
    } else if (st_.phase == kRecord) {
      st_.phase = kDone;
    }
  }

  /// The recorder and the engine's wall-event variant exist only in the recording window: fill, settle and
  /// rotation run the variant without events, and a scene without impacts never switches. Contacts in
  /// progress at the switch are not onsets (Engine::set_record_wall_events), as before the window opened.
  void switch_to_recording() {
    engine_->set_record_wall_events(true);
    recorder_.emplace(s_.impacts.min_normal_velocity_mps, s_.drum.length_m);
  }

  nlohmann::json finish(drum::StagedDirectory& out) {
    nlohmann::json j;
    const acoustics::ImpactList empty;
    const acoustics::ImpactList& impacts = recorder_ ? recorder_->impacts() : empty;
    j["name"] = s_.name;
    j["kind"] = s_.kind;
    j["particles"] = st_.particles;
    j["fill_level"] = st_.fill_level;
    j["fill_level_requested"] = s_.drum.fill_level;
    j["fill_level_compacted"] = st_.fill_level_compacted;
    j["fill_solid_fraction_compacted"] = st_.fill_solid_fraction_compacted;
    j["particles_inserted"] = st_.particles_inserted;
    j["particles_nominal"] = drum::fill_particle_count(s_);
    j["fill_solid_fraction"] = st_.fill_solid_fraction;
    j["fill_level_envelope"] = st_.fill_level_envelope;
    j["rpm"] = s_.drum.rpm;
    j["dt_s"] = dt_;
    // steps, simulated_s, wall_s and particle_steps_per_s are the sums over `phases` (fill included):
    // simulated_s = steps·dt, particle_steps_per_s = steps·particles / wall_s. The time axis of impacts.csv and
    // monitors.csv (and record_start_s) starts at 0 when the fill ends (the production engine's clock).
    const double particles = static_cast<double>(st_.particles);
    const std::uint64_t phase_steps[4] = {st_.fill_steps, st_.phase_steps[0], st_.phase_steps[1], st_.phase_steps[2]};
    const double phase_wall[4] = {st_.fill_wall_s, st_.phase_wall_s[0], st_.phase_wall_s[1], st_.phase_wall_s[2]};
    std::uint64_t steps = 0;
    double wall = 0.0;
    nlohmann::json phases = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) {
      steps += phase_steps[i];
      wall += phase_wall[i];
      const double ps = static_cast<double>(phase_steps[i]) * particles;
      phases.push_back({{"name", i == 0 ? "fill" : kPhaseNames[i - 1]}, {"steps", phase_steps[i]}, {"wall_s", phase_wall[i]},
                        {"simulated_s", static_cast<double>(phase_steps[i]) * dt_},
                        {"particle_steps_per_s", phase_wall[i] > 0.0 ? ps / phase_wall[i] : 0.0}});
    }
    j["steps"] = steps;
    j["simulated_s"] = static_cast<double>(steps) * dt_;
    j["wall_s"] = wall;
    j["particle_steps_per_s"] = wall > 0.0 ? static_cast<double>(steps) * particles / wall : 0.0;
    j["fill_end_s"] = static_cast<double>(st_.fill_steps) * dt_;  // simulated time of the fill before t = 0 of impacts.csv
    j["threads"] = threads_;
    j["phases"] = phases;
    const double n = st_.rec_samples ? static_cast<double>(st_.rec_samples) : 1.0;
    j["power_W"] = st_.rec_power / n;
    j["torque_N_m"] = st_.rec_torque / n;
    j["kinetic_energy_J"] = st_.rec_ke / n;
    const double radius = 0.5 * s_.drum.diameter_m;
    const double fr = drum::froude_number(omega_target_, radius);
    j["froude"] = fr;
    j["critical_speed_fraction"] = std::sqrt(fr);  // Ω/Ω_c with Ω_c = √(g/R): centrifuging at 1
    j["bed_angular_velocity_rad_s"] = st_.rec_bed_omega / n;
    j["bed_rotation_ratio"] = omega_target_ > 0.0 ? st_.rec_bed_omega / n / omega_target_ : 0.0;
    j["shell_layer_rotation_ratio"] = omega_target_ > 0.0 ? st_.rec_shell_omega / n / omega_target_ : 0.0;
    j["surface_angle_deg"] = st_.rec_surface_angle / n * 180.0 / std::numbers::pi;  // dynamic angle of repose
    j["corotating_fraction"] = st_.rec_corotating / n;
    j["airborne_fraction"] = st_.rec_airborne / n;  // balls in flight above the bed (cataracting)
    j["axial_velocity_fraction"] = st_.rec_axial / n;  // √(Σv_z²/Σ|v|²): 0 exactly in a bed of axial planes
    j["steady"] = {{"mode", s_.time.steady}, {"reached_after_s", st_.steady_at_s}};
    j["bed"] = st_.origin;
    const auto& w = s_.output.means_window_s;  // rotation began steady_at_s before the recording
    j["window"] = drum::window_means(st_.monitors, st_.record_start_s - st_.steady_at_s, w.empty() ? st_.steady_at_s : w[0],
                                     w.empty() ? st_.steady_at_s + static_cast<double>(record_steps_) * dt_ : w[1],
                                     static_cast<std::size_t>(st_.particles));
    j["record_start_s"] = st_.record_start_s;
    j["record_s"] = static_cast<double>(record_steps_) * dt_;
    j["impacts_enabled"] = s_.impacts.enabled;
    j["min_normal_velocity_mps"] = s_.impacts.min_normal_velocity_mps;
    const nlohmann::json stats = drum::impact_statistics(impacts, static_cast<double>(record_steps_) * dt_);
    for (const auto& [k, v] : stats.items()) j[k] = v;
    j["energy_distribution"] = drum::energy_distribution(impacts, true);
    j["energy_distribution_all"] = drum::energy_distribution(impacts, false);
    j["variant"] = engine_->variant_name();
    j["bytes_per_particle"] = engine_->bytes_per_particle();
    j["scene"] = drum::scene_to_json(s_);
    // outputs
    acoustics::write_impacts_csv(out.path() / "impacts.csv", impacts);
    drum::write_text_file(out.path() / "monitors.csv", drum::monitors_csv(st_.monitors));
    drum::write_run_beds(out.path(), "final", *engine_, s_);
    if (s_.output.snapshots) drum::write_vtp(out.path() / "final.vtp", engine_->particles(), engine_->time_s());
    if (s_.acoustics.enabled && !s_.acoustics.sensors.empty()) {
      acoustics::AcousticsConfig cfg = acoustics_config(s_, omega_target_, st_.record_angle0_rad);
      cfg.start_s = st_.record_start_s;
      cfg.end_s = engine_->time_s();
      j["acoustics"] = acoustics::synthesise_to_directory(impacts, cfg, out.path());
    }
    std::filesystem::remove_all(out.path() / "checkpoint");
    drum::write_text_file(out.path() / "summary.json", j.dump(2) + "\n");
    out.commit();
    return j;
  }

 public:
  int threads_ = 0;

 private:
  const drum::Scene& s_;
  const RunOptions& opt_;
  std::optional<kernels::Engine> engine_;
  std::optional<drum::ImpactRecorder> recorder_;
  DriverState st_;
  double dt_ = 0.0, omega_target_ = 0.0;
  std::uint64_t settle_steps_ = 0, record_steps_ = 0, ramp_steps_ = 0, monitor_every_ = 1, window_steps_ = 1,
                max_rotate_steps_ = 0;
  double last_progress_s_ = -1.0;
  bool resumed_ = false;
};

/// The single-impact scene of paper section 2.2: one ball hits the plate y = 0 at impact_speed_mps.
nlohmann::json run_plate(const drum::Scene& s, drum::StagedDirectory& out, int threads) {
  const auto t0 = Clock::now();
  const double g = 9.81;
  const double r = 0.5 * s.particles.diameter_m;
  const double v = s.plate.impact_speed_mps;
  const double v_start2 = v * v - 2.0 * g * s.plate.gap_m;  // free fall over the gap adds 2 g gap to v²
  if (v_start2 <= 0.0)
    throw drum::SceneError(s.source + ": plate.gap_m: the ball would reach " + std::to_string(v) +
                           " m/s only by falling; lower plate.gap_m below v²/2g = " + std::to_string(v * v / (2 * g)) + " m");
  kernels::ParticleInit ball;
  ball.position_m = {0.0, r + s.plate.gap_m, 0.0};
  ball.velocity_m_s = {0.0, -std::sqrt(v_start2), 0.0};
  kernels::Engine engine(drum::engine_config(s, true), std::span(&ball, 1));  // the impact is the measurement: always record
  drum::ImpactRecorder rec(s.impacts.min_normal_velocity_mps, 0.0);
  const kernels::Material pm = drum::engine_config(s, false).particle_material;
  const kernels::Material wm = drum::engine_config(s, false).wall_material;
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
  j["scene"] = drum::scene_to_json(s);
  acoustics::write_impacts_csv(out.path() / "impacts.csv", l);
  if (s.acoustics.enabled && !s.acoustics.sensors.empty()) {
    acoustics::AcousticsConfig cfg = acoustics_config(s);
    j["acoustics"] = acoustics::synthesise_to_directory(plate_to_acoustics(l), cfg, out.path());
  }
  drum::write_text_file(out.path() / "summary.json", j.dump(2) + "\n");
  out.commit();
  return j;
}

int thread_count(int requested) { return requested > 0 ? requested : tbb::info::default_concurrency(); }

}  // namespace

nlohmann::json run(const drum::Scene& scene, const RunOptions& options) {
  const int threads = thread_count(options.threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  drum::StagedDirectory out(options.out_dir);
  try {
    if (scene.kind == "plate_impact") return run_plate(scene, out, threads);
    Driver d(scene, options);
    d.threads_ = threads;
    return d.run_fresh(out);
  } catch (const std::invalid_argument& e) {
    // the engine's config validation: the scene asked for something the engine refuses
    throw drum::SceneError((scene.source.empty() ? std::string("scene") : scene.source) + ": " + e.what());
  }
}

nlohmann::json resume(const RunOptions& options) {
  const std::filesystem::path ck = options.out_dir / "checkpoint";
  if (!std::filesystem::is_directory(ck))
    throw drum::SceneError(options.out_dir.string() + ": no checkpoint here (expected " + (ck / "state.json").string() +
                           " with engine.bin, scene.toml and manifest.json beside it); --resume takes the output directory of an interrupted run");
  const std::map<std::string, std::string> files = read_checkpoint(ck);  // verified before anything is written
  const drum::Scene scene = drum::load_scene(ck / "scene.toml");
  const int threads = thread_count(options.threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  drum::StagedDirectory out(options.out_dir, /*allow_existing=*/true);
  Driver d(scene, options);
  d.threads_ = threads;
  return d.run_resumed(out, ck, files);
}

}  // namespace millsound
