#pragma once
// millsound::kernels::Engine — the DEM engine facade (paper section 3.1, Eqs. 4-5, Table 2).
//
// Owns the particle store (structure of arrays, re-sorted along the cell order at every neighbour rebuild),
// the half Verlet neighbour list with per-pair tangential history, the walls (rotating cylinder shell with
// optional lifter bars, planes) and the integrator. The kernel variant is chosen once at construction from
// the config's features (variants.hpp); step(n) makes one indirect call, never one per contact.
//
// Indices vs ids: ParticleIndex is the position in the arrays and changes at every rebuild (re-sort);
// ParticleId is stable (assigned 0,1,2,... in insertion order). Use index_of(id) after each step call.
// Positions along periodic axes are wrapped into [lo, hi) at each rebuild and may lie up to skin/2 outside
// between rebuilds.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <memory>
#include <span>
#include <stdexcept>
#include <string>
#include <vector>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

/// A numerical blow-up detected by a run-time guard (NaN/Inf, excessive overlap, escaped particle).
class NumericalError : public std::runtime_error {
 public:
  NumericalError(StepCount step, ParticleId particle, std::string quantity, double value, std::string hint);
  StepCount step;
  ParticleId particle;
  std::string quantity;
  double value;
};

/// Read-only structure-of-arrays view of the particles, in current storage order. Valid until the next
/// non-const call on the Engine.
struct ParticleView {
  std::span<const double> x, y, z;     // position, m
  std::span<const double> vx, vy, vz;  // velocity, m/s
  std::span<const double> wx, wy, wz;  // angular velocity, rad/s
  std::span<const double> fx, fy, fz;  // total force of the last step (contacts + walls + gravity), N
  std::span<const double> tx, ty, tz;  // total torque of the last step, N m
  std::span<const ParticleId> id;
  std::span<const double> radius_array;  // per particle, m (polydisperse only; empty when mono-sized)
  std::span<const double> mass_array;    // per particle, kg (polydisperse only)
  std::span<const std::uint8_t> material_array;  // per particle, material index (several materials only)
  double mono_radius_m = 0.0;
  double mono_mass_kg = 0.0;
  std::size_t size() const { return id.size(); }
  double radius(ParticleIndex i) const { return radius_array.empty() ? mono_radius_m : radius_array[i]; }
  double mass(ParticleIndex i) const { return mass_array.empty() ? mono_mass_kg : mass_array[i]; }
  int material(ParticleIndex i) const { return material_array.empty() ? 0 : material_array[i]; }
  Vec3 position(ParticleIndex i) const { return {x[i], y[i], z[i]}; }
  Vec3 velocity(ParticleIndex i) const { return {vx[i], vy[i], vz[i]}; }
  Vec3 angular_velocity(ParticleIndex i) const { return {wx[i], wy[i], wz[i]}; }
};

/// Whole-system quantities, computed during the last step (deterministic fixed-order sums).
struct Monitors {
  double translational_kinetic_energy_j = 0.0;
  double rotational_kinetic_energy_j = 0.0;
  double cylinder_torque_n_m = 0.0;  // torque the particles exert on the shell + lifters about +z
  double drive_power_w = 0.0;        // power the drive supplies to keep Omega: -cylinder_torque x Omega
  std::size_t pair_contacts = 0;
  std::size_t wall_contacts = 0;
  double max_overlap_ratio = 0.0;    // max delta / min(R_i, R_j) over pair and wall contacts
};

/// One slab's item of the step (the thread team's unit of work): its times on the sampled steps (thread-seconds,
/// not scaled: divide by PhaseTimes::sampled_steps for a step's) and which thread ran it.
struct alignas(64) ItemTimes {  // a cache line each: items of different threads write their own
  double pair_s = 0.0;       // pair pass of the slab's rows
  double particles_s = 0.0;  // particle passes the item runs (walls, gravity, integration)
  std::uint64_t runs = 0;    // sampled runs
  std::uint64_t taken = 0;   // of them, run by a thread other than the one whose run holds the slab
  int owner = 0;             // the thread whose run holds the slab (the last stretch's cut; 0 on one thread)
};

/// Cumulative time per part of step() (steady_clock; does not affect results). The pair and particle passes
/// run interleaved on all threads, so their times are thread-seconds, measured on the steps numbered a multiple
/// of 8 and counted 8 times (on one thread they add up to stepping_s less the waits and the per-step sums).
struct PhaseTimes {
  double kick_drift_s = 0.0;     // wall clock: opening half kick + drift (first step of a step(n) call; team prologue)
  double rebuild_s = 0.0;        // wall clock: cell binning, re-sort, half-list build, history carry-over
  double stepping_s = 0.0;       // wall clock: the steps between rebuilds (all passes, waits, per-step sums)
  double pairs_s = 0.0;          // thread-seconds, sampled: particle-particle contact kernel
  double particles_s = 0.0;      // thread-seconds, sampled: walls + gravity + closing kick (+ next kick, drift)
  double item_waits_s = 0.0;     // thread-seconds, sampled: spinning for an item that must come first (its colour)
  double step_waits_s = 0.0;     // thread-seconds, sampled: spinning for the next step (imbalance, serial part)
  double serial_s = 0.0;         // wall clock, sampled: the step's serial part (sums, guards, rebuild test)
  double team_s = 0.0;           // thread-seconds, sampled: the team's claims, marks, leftover scans, reports
  std::uint64_t steps = 0, rebuilds = 0;
  std::uint64_t sampled_steps = 0;  // steps whose times were sampled: those numbered a multiple of 8 (x 8 above)
  std::vector<ItemTimes> item_times;  // per slab, in slab order (sampled steps; reset with the grid's slab count)
  std::uint64_t items = 0, items_taken = 0;  // team items (slabs x steps); taken from another thread's run
  std::uint64_t pair_contacts = 0;  // summed over steps: contacts evaluated by the pair kernel
  std::uint64_t wall_contacts = 0;
};

enum class WallKind : std::uint8_t { cylinder_shell, plane, lifter };

/// Wall indices: cylinder shell first (if any), then planes in config order, then lifter bars.
struct WallInfo {
  WallKind kind;
  int number;  // plane number or lifter number; 0 for the shell
};

/// A particle-wall contact began during the step (record_wall_events only).
struct WallContactOnset {
  ParticleId particle;
  WallIndex wall;
  double t_onset_s;          // interpolated within the step: t - delta / v_n, clamped to [t - dt, t]
  Vec3 contact_point_m;      // lab frame
  double normal_speed_m_s;   // relative normal speed, positive approaching
  double tangential_speed_m_s;
};

/// A particle-wall contact ended during the step (record_wall_events only).
struct WallContactEnd {
  ParticleId particle;
  WallIndex wall;
  double t_onset_s;
  double duration_s;
  double peak_normal_force_n;
};

struct EngineState;  // internal

/// The DEM engine. Not copyable; movable.
class Engine {
 public:
  /// Validates the config (throws std::invalid_argument naming the field), refuses a too-large dt, inserts
  /// the initial particles (ids 0..n-1 in order) and builds the neighbour list.
  explicit Engine(const EngineConfig& config, std::span<const ParticleInit> initial = {});
  ~Engine();
  Engine(Engine&&) noexcept;
  Engine& operator=(Engine&&) noexcept;

  /// Advances n time steps. Throws NumericalError when a guard fires (state is then that of the failing step).
  void step(StepCount n = 1);

  /// Switches wall-event recording (the compiled variant with or without events) at this step boundary.
  /// The physics state is kept bitwise, so a run that switches events on at step K follows exactly the
  /// trajectory of a run with events on (or off) throughout. Turning on allocates the per-particle event
  /// state; turning off frees it and drops the events of the last step() call. Rule for contacts already in
  /// progress when recording turns on: they began before the recording, so they are not onsets, and their
  /// end is not reported either (their onset time and peak force are unknown); every contact that begins
  /// after the switch is reported exactly as with events on throughout. Checkpoints record the setting and
  /// load() restores it.
  void set_record_wall_events(bool on);
  bool record_wall_events() const;

  void set_cylinder_angular_velocity(double omega_rad_s);
  double cylinder_angular_velocity() const;
  double cylinder_angle_rad() const;  // integrated rotation of the shell since t = 0
  double time_s() const;
  StepCount step_count() const;
  double dt_s() const;
  const EngineConfig& config() const;
  Features features() const;          // the compiled variant in use
  std::string variant_name() const;

  ParticleView particles() const;
  /// Current storage index of a particle id, kInvalidIndex if absent (removed or never inserted).
  ParticleIndex index_of(ParticleId id) const;
  /// Inserts particles (no overlap check: an overlap above max_overlap_ratio makes the next step throw);
  /// returns their ids. The list is rebuilt before the next step (step(0) applies it at once).
  std::vector<ParticleId> add_particles(std::span<const ParticleInit> particles);
  /// Removes particles by id (unknown ids throw); their contact histories go with them.
  void remove_particles(std::span<const ParticleId> ids);

  Monitors monitors() const;
  /// Wall-contact events since the start of the last step() call (empty unless record_wall_events).
  const std::vector<WallContactOnset>& wall_contact_onsets() const;
  const std::vector<WallContactEnd>& wall_contact_ends() const;
  std::size_t wall_count() const;
  WallInfo wall_info(WallIndex w) const;

  /// Full state (particles, neighbour list, contact histories, time, step, cylinder angle and speed), binary.
  void save(std::ostream& out) const;
  /// Restores a state written by save() by an engine with the same config (record_wall_events may differ: the
  /// checkpoint's setting is restored, see set_record_wall_events); continuation is bitwise identical.
  void load(std::istream& in);

  /// Persistent bytes per particle: particle arrays, neighbour list, pair and wall contact histories.
  double bytes_per_particle() const;
  std::size_t neighbour_pair_count() const;
  const PhaseTimes& phase_times() const;
  void reset_phase_times();
  std::size_t neighbour_rebuild_count() const;
  /// The neighbour list as (id, id) pairs with id_a < id_b, sorted (tests compare it with brute force).
  std::vector<std::pair<ParticleId, ParticleId>> neighbour_pairs() const;
  /// Tangential spring of the pair contact (a, b) as seen from a (zero when not in contact).
  Vec3 pair_tangential_history(ParticleId a, ParticleId b) const;

 private:
  std::unique_ptr<EngineState> state_;
};

}  // namespace millsound::kernels
