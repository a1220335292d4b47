// millsound::run / resume: the production run of a drum scene (fill → settle → rotate → steady state → record),
// driven in chunks of steps with its monitors, steady-state test, checkpoints and outputs; the plate scene is
// plate.cpp's, the fill fill.cpp's, the checkpoint files checkpoint.cpp's.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <numbers>
#include <optional>
#include <sstream>
#include <string_view>

#include <tbb/global_control.h>
#include <tbb/info.h>

#include "adapters.hpp"
#include "bed.hpp"
#include "bed_engine.hpp"
#include "checkpoint.hpp"
#include "fill.hpp"
#include "impact_recorder.hpp"
#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/bed_io.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/monitors.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/output_size.hpp"
#include "millsound/drum/summary.hpp"
#include "single_contact_scene.hpp"
#include "wall_clock.hpp"

namespace millsound {

Interrupted::Interrupted(const std::filesystem::path& d, double simulated_s)
    : std::runtime_error("interrupted at t = " + std::to_string(simulated_s) + " s simulated; checkpoint written to " +
                         d.string() + "; continue with: millsound run --resume " + d.string()),
      dir(d) {}

const char* to_string(RunPhase phase) {
  switch (phase) {
    case RunPhase::fill: return "fill";
    case RunPhase::pour: return "pour";
    case RunPhase::settle: return "settle";
    case RunPhase::rotate: return "rotate";
    case RunPhase::record: return "record";
    case RunPhase::done: return "done";
  }
  return "?";
}

namespace {

/// The progress phase of the driver's phases kSettle..kDone.
constexpr RunPhase kRunPhases[] = {RunPhase::settle, RunPhase::rotate, RunPhase::record, RunPhase::done};

using drum::Clock;
using drum::seconds_since;
using drum::DriverState;
using drum::kSettle;
using drum::kRotate;
using drum::kRecord;
using drum::kDone;
using drum::kPhaseNames;

/// The run's summary (summary.json): the bed, the phases, the recording window's means and impacts.
drum::RunSummary summarise(const drum::Scene& s, const DriverState& st, const kernels::Engine& engine, const acoustics::ImpactList& impacts,
                           double dt, double omega_target, std::uint64_t record_steps, int threads) {
  drum::RunSummary r;
  r.name = s.name;
  r.kind = s.kind;
  r.particles = st.particles;
  r.fill_level = st.fill_level;
  r.fill_level_requested = s.drum.fill_level;
  r.fill_level_compacted = st.fill_level_compacted;
  r.fill_solid_fraction_compacted = st.fill_solid_fraction_compacted;
  r.particles_inserted = st.particles_inserted;
  r.particles_nominal = drum::fill_particle_count(s);
  r.fill_solid_fraction = st.fill_solid_fraction;
  r.fill_level_envelope = st.fill_level_envelope;
  r.rpm = s.drum.rpm;
  r.dt_s = dt;
  // steps, simulated_s, wall_s and particle_steps_per_s are the sums over `phases` (fill included):
  // simulated_s = steps·dt, particle_steps_per_s = steps·particles / wall_s. The time axis of impacts.csv and
  // monitors.csv (and record_start_s) starts at 0 when the fill ends (the production engine's clock).
  const double particles = static_cast<double>(st.particles);
  const std::uint64_t phase_steps[4] = {st.fill_steps, st.phase_steps[0], st.phase_steps[1], st.phase_steps[2]};
  const double phase_wall[4] = {st.fill_wall_s, st.phase_wall_s[0], st.phase_wall_s[1], st.phase_wall_s[2]};
  for (int i = 0; i < 4; ++i) {
    r.steps += phase_steps[i];
    r.wall_s += phase_wall[i];
    const double ps = static_cast<double>(phase_steps[i]) * particles;
    r.phases.push_back({i == 0 ? "fill" : kPhaseNames[i - 1], phase_steps[i], phase_wall[i], static_cast<double>(phase_steps[i]) * dt,
                        phase_wall[i] > 0.0 ? ps / phase_wall[i] : 0.0});
  }
  r.simulated_s = static_cast<double>(r.steps) * dt;
  r.particle_steps_per_s = r.wall_s > 0.0 ? static_cast<double>(r.steps) * particles / r.wall_s : 0.0;
  r.fill_end_s = static_cast<double>(st.fill_steps) * dt;  // simulated time of the fill before t = 0 of impacts.csv
  r.threads = threads;
  const double n = st.rec_samples ? static_cast<double>(st.rec_samples) : 1.0;
  r.power_W = st.rec_power / n;
  r.torque_N_m = st.rec_torque / n;
  r.kinetic_energy_J = st.rec_ke / n;
  const double radius = 0.5 * s.drum.diameter_m;
  r.froude = drum::froude_number(omega_target, radius, -s.gravity_m_s2[1]);  // a drum's g points along −y
  r.critical_speed_fraction = std::sqrt(r.froude);  // Ω/Ω_c with Ω_c = √(g/R): centrifuging at 1
  r.bed_angular_velocity_rad_s = st.rec_bed_omega / n;
  r.bed_rotation_ratio = omega_target > 0.0 ? st.rec_bed_omega / n / omega_target : 0.0;
  r.shell_layer_rotation_ratio = omega_target > 0.0 ? st.rec_shell_omega / n / omega_target : 0.0;
  r.surface_angle_deg = st.rec_surface_angle / n * 180.0 / std::numbers::pi;  // dynamic angle of repose
  r.corotating_fraction = st.rec_corotating / n;
  r.airborne_fraction = st.rec_airborne / n;  // balls in flight above the bed (cataracting)
  r.axial_velocity_fraction = st.rec_axial / n;  // √(Σv_z²/Σ|v|²): 0 exactly in a bed of axial planes
  r.steady_mode = s.time.steady;
  r.steady_reached_after_s = st.steady_at_s;
  if (!st.origin.empty()) r.bed = st.origin;
  const auto& w = s.output.means_window_s;  // rotation began steady_at_s before the recording
  r.window = drum::window_means(st.monitors, st.record_start_s - st.steady_at_s, w.empty() ? st.steady_at_s : w[0],
                                w.empty() ? st.steady_at_s + static_cast<double>(record_steps) * dt : w[1], static_cast<std::size_t>(st.particles));
  r.record_start_s = st.record_start_s;
  r.record_s = static_cast<double>(record_steps) * dt;
  r.record_angle0_rad = st.record_angle0_rad;  // drum angle at t = 0 the AE used (lab sensors; `millsound windows`)
  r.impacts_enabled = s.impacts.enabled;
  r.min_normal_velocity_mps = s.impacts.min_normal_velocity_mps;
  r.statistics = drum::impact_statistics(impacts, static_cast<double>(record_steps) * dt);
  r.energy_distribution = drum::energy_distribution(impacts, true);
  r.energy_distribution_all = drum::energy_distribution(impacts, false);
  r.variant = engine.variant_name();
  r.bytes_per_particle = engine.bytes_per_particle();
  r.scene = s;
  return r;
}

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
    max_rotate_steps_ = steps_for(s_.time.max_s);  // the scene's load checked its means window (scene.cpp)
  }

  nlohmann::json run_fresh(drum::StagedDirectory* out) {  // out: null for settle_only()
    const auto t0 = Clock::now();
    if (!s_.drum.initial_state.empty()) {  // a given bed instead of a fill; time.settle_s still applies
      drum::InitialState b = drum::load_initial_state(s_);
      st_.origin.imported = drum::ImportedBed{s_.drum.initial_state, drum::bed_format_name(b.format), b.has_velocities,
                                              b.has_angular_velocities, b.time_s, b.fit.max_overlap_ratio};
      engine_.emplace(std::move(b.engine));
      st_.particles = static_cast<std::int64_t>(b.balls);
      st_.fill_wall_s = seconds_since(t0);
      return drive(out);
    }
    st_.origin.fill = s_.drum.fill;
    drum::FillControl control;
    control.stop = opt_.stop;
    if (opt_.on_progress)
      control.on_progress = [this, t0](double simulated_s, double max_s, std::uint64_t steps, std::size_t balls) {
        const double now = seconds_since(t0);
        if (now - last_progress_s_ < 0.1) return;
        last_progress_s_ = now;
        Progress p;
        p.phase = s_.drum.fill == drum::FillMethod::pour ? RunPhase::pour : RunPhase::fill;
        p.simulated_s = simulated_s;
        p.target_s = max_s;  // the fill's cap; it comes to rest before it
        p.wall_s = now;
        p.particle_steps_per_s = now > 0.0 ? static_cast<double>(steps) * static_cast<double>(balls) / now : 0.0;
        opt_.on_progress(p);
      };
    const drum::FilledBed fill = drum::fill_drum(s_, control);
    last_progress_s_ = -1.0;  // drive() measures from its own start
    st_.particles_inserted = fill.particles_inserted;
    st_.fill_steps = fill.bed.steps;
    st_.fill_solid_fraction_compacted = fill.bed.solid_fraction;
    st_.fill_level_compacted = fill.bed.fill_level;
    engine_.emplace(drum::engine_config(s_, false), fill.bed.particles);  // events only in the recording window
    st_.particles = static_cast<std::int64_t>(fill.bed.particles.size());
    st_.fill_wall_s = seconds_since(t0);
    return drive(out);
  }

  /// Fills and settles, then stops at the end of the settle phase (settle()); nothing is written.
  SettledBed settle_only() {
    settle_only_ = true;
    run_fresh(nullptr);  // drive() returns at the end of the settle before it needs an output directory
    return std::move(*settled_);
  }

  /// Continues from a settled bed (run(scene, options, bed)): the state drive() had at the end of the settle.
  nlohmann::json run_settled(drum::StagedDirectory& out, const SettledBed& bed, bool charge_settle_wall) {
    st_.from_json(bed.driver_state);
    if (!charge_settle_wall) st_.fill_wall_s = 0.0, st_.phase_wall_s[kSettle] = 0.0;  // charged to the run that made the bed
    engine_.emplace(drum::engine_config(s_, false));
    std::istringstream in(bed.engine_state);
    engine_->load(in);
    return drive(&out);
  }

  /// Continues from a checkpoint verified by read_checkpoint (files = its contents).
  nlohmann::json run_resumed(drum::StagedDirectory& out, const std::filesystem::path& ckpt,
                             const std::map<std::string, std::string>& files) {
    resumed_ = true;
    drum::RestoredRun restored = drum::restore_checkpoint(s_, ckpt, files);
    st_ = restored.state;
    engine_ = std::move(restored.engine);
    recorder_ = std::move(restored.recorder);
    const auto snaps = ckpt.parent_path() / "snapshots";
    if (std::filesystem::exists(snaps)) std::filesystem::copy(snaps, out.path() / "snapshots", std::filesystem::copy_options::recursive);
    for (const char* bed : {"settled.data", "settled.msbed"})  // written before the interruption
      if (std::filesystem::exists(ckpt.parent_path() / bed)) std::filesystem::copy_file(ckpt.parent_path() / bed, out.path() / bed);
    return drive(&out);
  }

 private:
  static double omega_from_rpm_(double rpm) { return drum::omega_from_rpm(rpm); }
  std::uint64_t steps_for(double seconds) const { return static_cast<std::uint64_t>(std::llround(seconds / dt_)); }

  double omega_at(std::uint64_t rotate_step) const {
    if (ramp_steps_ == 0 || rotate_step >= ramp_steps_) return omega_target_;
    return omega_target_ * static_cast<double>(rotate_step) / static_cast<double>(ramp_steps_);
  }

  double estimated_total_s() const {
    double rot = s_.time.steady == drum::SteadyMode::fixed ? s_.time.steady_s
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
    if (st_.phase == kRotate && s_.time.steady == drum::SteadyMode::automatic && st_.phase_steps[kRotate] > ramp_steps_) {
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
    drum::write_checkpoint(out.path() / "checkpoint", drum::checkpoint_files(s_, st_, *engine_, recorder_ ? &*recorder_ : nullptr));
    out.commit();
    throw Interrupted(out.target(), engine_->time_s());
  }

  void progress(double wall0_s, Clock::time_point t0, RunPhase phase, bool force = false) {
    if (!opt_.on_progress) return;
    const double now = seconds_since(t0);
    if (!force && phase == last_phase_ && now - last_progress_s_ < 0.1) return;  // every phase is reported at least once
    last_progress_s_ = now;
    last_phase_ = phase;
    Progress p;
    p.phase = phase;
    p.simulated_s = engine_->time_s();
    // done: 100 %, whatever the rounding; a .msbed bed continues its own clock
    const double start_s = st_.origin.imported ? st_.origin.imported->start_time_s : 0.0;
    p.target_s = phase == RunPhase::done ? p.simulated_s : start_s + estimated_total_s();
    p.wall_s = wall0_s + now;
    double steps = 0.0, wall = 0.0;
    for (int i = 0; i < 3; ++i) steps += static_cast<double>(st_.phase_steps[i]), wall += st_.phase_wall_s[i];
    p.particle_steps_per_s = wall > 0.0 ? steps * static_cast<double>(st_.particles) / wall : 0.0;
    opt_.on_progress(p);
  }

  /// Steps the engine in chunks that end on monitor, snapshot and phase boundaries (absolute step numbers, so
  /// a resumed run takes exactly the same chunks), checking the stop flag between chunks.
  nlohmann::json drive(drum::StagedDirectory* out) {  // null only in settle_only(), which returns before it is used
    const auto t0 = Clock::now();
    double wall_before = 0.0;
    for (double w : st_.phase_wall_s) wall_before += w;
    const std::uint64_t vtk_every = static_cast<std::uint64_t>(s_.output.vtk_every);
    if (vtk_every) std::filesystem::create_directories(out->path() / "snapshots");
    while (st_.phase != kDone) {
      const int ph = st_.phase;
      const std::uint64_t phase_len = ph == kSettle ? settle_steps_
                                      : ph == kRecord ? record_steps_
                                      : (s_.time.steady == drum::SteadyMode::fixed ? steps_for(s_.time.steady_s) : max_rotate_steps_);
      if (st_.phase_steps[ph] >= phase_len) {
        if (ph == kRotate && s_.time.steady == drum::SteadyMode::automatic)
          throw NumericalFailure("no steady state after " + std::to_string(s_.time.max_s) +
                                 " s of rotation (KE and power window means still change by more than time.steady_tolerance = " +
                                 std::to_string(s_.time.steady_tolerance) + " between windows); raise time.max_s or time.steady_tolerance, or use time.steady = \"fixed\"");
        if (ph == kSettle && settle_only_) {  // settle(): the state every run from this bed continues
          std::ostringstream bin(std::ios::binary);
          engine_->save(bin);
          settled_ = SettledBed{settle_key(s_), bin.str(), st_.to_json()};
          return {};
        }
        if (ph == kSettle) drum::write_run_beds(out->path(), "settled", *engine_, s_);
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
        drum::write_vtp(out->path() / "snapshots" / name, engine_->particles(), engine_->time_s());
      }
      if (ph == kRotate && s_.time.steady == drum::SteadyMode::automatic && now % monitor_every_ == 0 && steady_window_closed()) {
        st_.steady_at_s = static_cast<double>(st_.phase_steps[kRotate]) * dt_;
        advance_phase();
      }
      progress(wall_before, t0, kRunPhases[ph]);
      if (settle_only_ && opt_.stop && opt_.stop->load())
        throw drum::FillStopped("stopped while settling the shared bed at t = " + std::to_string(engine_->time_s()) +
                                " s; nothing to resume, the next run settles it afresh");
      if (!settle_only_ && ((opt_.stop && opt_.stop->load()) || (opt_.checkpoint_at_step && now >= opt_.checkpoint_at_step && !resumed_)))
        checkpoint(*out);
    }
    progress(wall_before, t0, RunPhase::done, /*force=*/true);  // the last report: simulated time = target (100 %)
    return finish(*out);
  }

  void advance_phase() {
    if (st_.phase == kSettle) {
      const drum::FillMeasure f = drum::measure_fill(engine_->particles(), 0.5 * s_.drum.diameter_m, s_.drum.length_m);
      st_.fill_level = f.fill_level;
      st_.fill_solid_fraction = f.bulk_solid_fraction;
      st_.fill_level_envelope = f.envelope_fill_level;
      st_.origin.axial_layering = drum::axial_layering(engine_->particles(), s_.drum.length_m);  // of the settled bed
      st_.phase = kRotate;
    } else if (st_.phase == kRotate) {
      if (s_.time.steady == drum::SteadyMode::fixed) st_.steady_at_s = static_cast<double>(st_.phase_steps[kRotate]) * dt_;
      engine_->set_cylinder_angular_velocity(omega_target_);
      st_.record_start_s = engine_->time_s();
      st_.record_angle0_rad = acoustics::drum_angle0(engine_->cylinder_angle_rad(), omega_target_, engine_->time_s());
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
    const acoustics::ImpactList empty;
    const acoustics::ImpactList& impacts = recorder_ ? recorder_->impacts() : empty;
    drum::RunSummary r = summarise(s_, st_, *engine_, impacts, dt_, omega_target_, record_steps_, threads_);
    // outputs
    acoustics::write_impacts_csv(out.path() / "impacts.csv", impacts);
    drum::write_text_file(out.path() / "monitors.csv", drum::monitors_csv(st_.monitors));
    drum::write_run_beds(out.path(), "final", *engine_, s_);
    if (s_.output.snapshots) drum::write_vtp(out.path() / "final.vtp", engine_->particles(), engine_->time_s());
    if (s_.acoustics.enabled && !s_.acoustics.sensors.empty()) {
      acoustics::AcousticsConfig cfg = acoustics_config(s_, omega_target_, st_.record_angle0_rad);
      cfg.start_s = st_.record_start_s;
      cfg.end_s = engine_->time_s();
      r.acoustics = acoustics::synthesise_to_directory(impacts, cfg, out.path());
    }
    std::filesystem::remove_all(out.path() / "checkpoint");
    const nlohmann::json j = r;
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
  std::optional<RunPhase> last_phase_;
  bool resumed_ = false;
  bool settle_only_ = false;             // settle(): stop at the end of the settle phase
  std::optional<SettledBed> settled_;    // what settle_only() hands back
};

int thread_count(int requested) { return requested > 0 ? requested : tbb::info::default_concurrency(); }

}  // namespace

namespace {

/// What both run() overloads do around the driver: the thread limit, the disk check before a byte is written
/// (refused when the disk cannot hold the outputs), the staged output directory, and the mill's errors for the
/// engine's (its config validation: the scene asked for something the engine refuses; a guard outside the
/// driver's steps, api.hpp).
template <class Drive>
nlohmann::json run_staged(const drum::Scene& scene, const RunOptions& options, Drive&& drive) {
  const int threads = thread_count(options.threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  const std::string origin = scene.source.empty() ? std::string("scene") : scene.source;
  if (scene.kind == drum::SceneKind::drum) {
    const drum::OutputEstimate size = drum::estimate_output(scene);
    drum::check_free_space(size.total(), size.parts(), options.out_dir.empty() ? std::filesystem::path(".") : options.out_dir,
                           origin + ": this run", drum::kLessOutputHint);
  }
  drum::StagedDirectory out(options.out_dir);
  try {
    return drive(out, threads);
  } catch (const std::invalid_argument& e) {
    throw drum::SceneError(origin + ": " + e.what());
  } catch (const kernels::NumericalError& e) {
    throw NumericalFailure(e.what());
  }
}

}  // namespace

nlohmann::json run(const drum::Scene& scene, const RunOptions& options) {
  return run_staged(scene, options, [&](drum::StagedDirectory& out, int threads) {
    if (scene.kind != drum::SceneKind::drum) return drum::run_single_contact_scene(scene, out, threads);
    Driver d(scene, options);
    d.threads_ = threads;
    return d.run_fresh(&out);
  });
}

const std::vector<std::string>& settle_independent_keys() {
  static const std::vector<std::string> keys = {
      "scene.name",          "drum.rpm",       "drum.ramp_s",   "time.steady", "time.steady_s",  "time.record_s",
      "time.steady_window_s", "time.steady_tolerance", "time.max_s", "impacts",  "acoustics",      "output.beds",
      "output.snapshots",    "output.means_window_s"};
  return keys;
}

nlohmann::json settle_key(const drum::Scene& scene) {
  nlohmann::json j = drum::scene_to_json(scene);
  for (const std::string& k : settle_independent_keys()) {
    const auto dot = k.find('.');
    if (dot == std::string::npos) j.erase(k);
    else if (j.contains(k.substr(0, dot)) && j[k.substr(0, dot)].is_object()) j[k.substr(0, dot)].erase(k.substr(dot + 1));
  }
  return j;
}

SettledBed settle(const drum::Scene& scene, const RunOptions& options) {
  if (scene.kind != drum::SceneKind::drum) throw std::invalid_argument("settle: only a drum scene fills and settles a bed");
  if (!scene.drum.initial_state.empty() || scene.output.vtk_every > 0)
    throw std::invalid_argument("settle: a scene with drum.initial_state or output.vtk_every > 0 fills or settles with files; run it alone");
  const int threads = thread_count(options.threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  try {
    Driver d(scene, options);
    d.threads_ = threads;
    return d.settle_only();
  } catch (const kernels::NumericalError& e) {
    throw NumericalFailure(e.what());
  }
}

nlohmann::json run(const drum::Scene& scene, const RunOptions& options, const SettledBed& bed, bool charge_settle_wall) {
  const nlohmann::json key = settle_key(scene);
  if (key != bed.scene_key) {
    std::string where = "(top level)";
    for (const auto& [section, v] : key.items()) {
      if (!bed.scene_key.contains(section)) { where = section; break; }
      if (v == bed.scene_key.at(section)) continue;
      where = section;
      if (v.is_object())
        for (const auto& [k, x] : v.items())
          if (!bed.scene_key.at(section).contains(k) || bed.scene_key.at(section).at(k) != x) { where = section + "." + k; break; }
      break;
    }
    throw std::invalid_argument("run from a settled bed: the bed was settled for a scene that differs at " + where +
                                ", which acts before the rotation; settle this scene's own bed");
  }
  return run_staged(scene, options, [&](drum::StagedDirectory& out, int threads) {
    Driver d(scene, options);
    d.threads_ = threads;
    return d.run_settled(out, bed, charge_settle_wall);
  });
}

nlohmann::json resume(const RunOptions& options) {
  const std::filesystem::path ck = options.out_dir / "checkpoint";
  std::error_code ec;
  if (std::filesystem::is_regular_file(options.out_dir, ec))
    throw drum::SceneError(options.out_dir.string() + ": is a file; --resume takes the output directory of an interrupted run (the one "
                           "holding checkpoint/), not a scene");
  if (!std::filesystem::is_directory(ck))
    throw drum::SceneError(options.out_dir.string() + ": no checkpoint here (expected " + (ck / "state.json").string() +
                           " with engine.bin, scene.toml and manifest.json beside it); --resume takes the output directory of an interrupted run");
  const std::map<std::string, std::string> files = drum::read_checkpoint(ck);  // verified before anything is written
  const drum::Scene scene = drum::load_scene(ck / "scene.toml");
  const int threads = thread_count(options.threads);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(threads));
  drum::StagedDirectory out(options.out_dir, /*allow_existing=*/true);
  Driver d(scene, options);
  d.threads_ = threads;
  try {
    return d.run_resumed(out, ck, files);
  } catch (const kernels::NumericalError& e) {  // a guard outside the driver's steps: the mill's error (api.hpp)
    throw NumericalFailure(e.what());
  }
}

}  // namespace millsound
