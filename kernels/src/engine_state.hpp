#pragma once
// Internal state of the Engine (not installed). Layout documentation of the particle store, cell grid and
// neighbour list lives here, next to the arrays.
//
// PARTICLES (structure of arrays, length N, storage order = cell order after each rebuild):
//   x,y,z [m]  vx,vy,vz [m/s]  wx,wy,wz [rad/s]  fx,fy,fz [N]  tx,ty,tz [N m]  id
//   Polydisperse only: radius, mass, inv_mass, inv_inertia. Mono-sized scenes keep them as scalars.
//   Per-particle materials only: material (uint8 index; the pair law is pair_laws[a * material_count + b]).
//
// CELL GRID: cubic-ish cells of edge >= cutoff = 2 r_max + skin over the domain box, n[a] cells per axis.
//   The slab axis s (the axis with most cells; a non-periodic one on a tie) is the major index:
//   cell = (c[s] * n[a1] + c[a1]) * n[a2] + c[a2], a1 < a2 the other two axes. Particles are counting-sorted
//   by cell, so a slab (all cells with one c[s]) is a contiguous particle range slab_start[c]..[c+1].
//   Periodic axes with fewer than 3 cells dedupe their stencil; a periodic slab axis gets a multiple of 3
//   cells (see colouring). Overflow cannot happen: cells are CSR (cell_start), not fixed capacity.
//
// NEIGHBOUR LIST (half, CSR): row i holds j > i with |x_i - x_j| < r_i + r_j + skin (minimum image),
//   pair k in row_start[i] .. row_start[i+1]; partner[k]; history[3k..3k+2] the tangential spring of the
//   pair as seen from i (tangential variants only). Rebuilt when the displacement bound (sum over drifts of
//   dt x the largest speed) passes skin/2, so no particle can have moved further; non-zero histories
//   are carried across by particle id (zero history == no contact, so nothing is lost).
//
// DETERMINISTIC PARALLEL FORCES: pair (i, j) of row i adds to i and subtracts from j directly; j > i lies in
//   slab(i) or slab(i) + 1 (and, on a periodic slab axis, row i of slab 0 reaches the last slab). A step is
//   one item per slab (SlabSchedule): item s runs the rows of slab s, so it writes the slabs W(s) = {s, s+1}
//   (+ the last slab for s = 0 on a periodic slab axis). Items are coloured (s mod 2; s mod 3 on a periodic
//   slab axis) so that items with a common slab differ in colour, and an item waits for the items of lower
//   colour it shares a slab with: every particle receives its contributions in a fixed order (colour of the
//   writing item, row, list entry) whatever the thread count. The item that writes a slab last also runs
//   that slab's particle pass (walls, integrator). No atomics on forces, no per-pair force slots, no barrier
//   between colours: the items of many steps run inside one TBB region, a persistent thread team that waits
//   only for the items an item depends on, and once per step (StepTeam, step_team.hpp).
//
// WALL SLOTS: slot 0..P-1 = cylinder shell (if any) then planes, then one slot for all lifter bars (a
//   particle touches at most one bar). Per slot and particle: spring history (3 doubles, tangential only),
//   contact flag bit in wall_flags, and with event recording t_onset, peak normal force (float) and, for the
//   lifter slot, the bar number.
#include <array>
#include <cmath>
#include <cstdint>
#include <vector>

#include "millsound/kernels/contact.hpp"
#include "millsound/kernels/engine.hpp"
#include "wall_geometry.hpp"

namespace millsound::kernels {

using WallFlags = std::uint8_t;  // bit per wall slot: in contact at the last force evaluation (<= 8 slots)
inline constexpr int kMaxWallSlots = 8;
inline constexpr std::size_t kParticleBlock = 128;  // fixed particle block of the parallel passes (determinism)

struct ParticleArrays {
  std::vector<double> x, y, z, vx, vy, vz, wx, wy, wz, fx, fy, fz, tx, ty, tz;
  std::vector<ParticleId> id;
  std::vector<double> radius, mass, inv_mass, inv_inertia;  // polydisperse only
  std::vector<std::uint8_t> material;  // per-particle materials only: the ball's material index
  std::size_t size() const { return id.size(); }
};

struct WallSlot {
  std::vector<double> history;      // 3 per particle (tangential only)
  std::vector<double> t_onset;      // events only
  std::vector<float> peak_force;    // events only; float: 7 digits are plenty for a peak force, saves 4 B
  std::vector<WallIndex> wall;      // events + lifter slot only: which bar the current contact is with
};

struct CellGrid {
  std::array<int, 3> n{1, 1, 1};
  std::array<double, 3> lo{}, inv_size{};
  int slab_axis = 0, axis1 = 1, axis2 = 2;
  double cutoff_m = 0.0;
  std::vector<ParticleIndex> slab_start;  // n[slab_axis] + 1
};

struct NeighbourList {
  std::vector<PairIndex> row_start;  // N + 1
  std::vector<ParticleIndex> partner;
  std::vector<double> history;       // 3 per pair (tangential only)
  // 1 per pair (tangential only): touching at the last pair pass, so the pass tests one byte, not the three
  // spring components, to see a contact end. Derived state (not checkpointed): set from history != 0 when
  // the list is rebuilt or loaded (sync_touching); a non-zero spring always has its flag set.
  std::vector<std::uint8_t> touching;
};

/// Which item of a step does what and after which others (see DETERMINISTIC PARALLEL FORCES; built with the
/// grid, neighbour.cpp setup_grid).
struct SlabSchedule {
  static constexpr int kMaxAfter = 3, kMaxIntegrates = 2;
  int colours = 1;                                        // 2, or 3 on a periodic slab axis (1: one slab)
  std::vector<std::uint8_t> colour;                       // per slab
  std::vector<std::array<int, kMaxAfter>> after;          // per item: items of lower colour sharing a slab (-1: none)
  std::vector<std::array<int, kMaxIntegrates>> integrates;  // per item: slabs whose particle pass it runs (-1: none)
  std::array<std::vector<int>, 3> by_colour;              // slabs of each colour, ascending
};

/// Per-slab results of a step's particle pass and of its pair pass, summed in slab order afterwards.
struct alignas(64) ParticleResult {  // each slab's result starts its own cache line: no false sharing between items
  double kinetic_t = 0.0, kinetic_r = 0.0, torque = 0.0, max_overlap_ratio = 0.0, max_speed_sq = 0.0;
  std::size_t wall_contacts = 0;
  ParticleIndex bad_particle = kInvalidIndex;  // first guard violation in the slab
  const char* bad_quantity = nullptr;
  double bad_value = 0.0;
  std::vector<WallContactOnset> onsets;
  std::vector<WallContactEnd> ends;
};
struct alignas(64) SlabResult {  // one cache line per slab
  std::size_t contacts = 0;
  double max_overlap_ratio = 0.0;
  ParticleIndex worst_i = kInvalidIndex;
};

/// A pair contact carried across a rebuild / insertion / removal by ids; history as seen from a.
struct SavedContact {
  ParticleId a, b;
  Vec3 history;
};

/// Minimum-image difference along one axis; half = +inf on non-periodic axes makes it the identity.
/// Branch-free (selects of computed values): the pair distance test runs it three times per list entry.
inline double min_image(double d, double length, double half) {
  const double minus = d - length, plus = d + length;
  d = d > half ? minus : d;
  return d < -half ? plus : d;
}

struct EngineState;
using StepFunction = void (*)(EngineState&, StepCount);
using SetupFunction = void (*)(EngineState&);

struct EngineState {
  EngineConfig config;
  Features features;
  StepFunction step_fn = nullptr;
  SetupFunction setup_fn = nullptr;  // forces of the current state without touching histories/events

  // derived constants
  double dt = 0.0;
  double mono_radius = 0.0, mono_mass = 0.0, mono_inv_mass = 0.0, mono_inv_inertia = 0.0;
  double max_radius = 0.0;
  ContactLaw pair_law, wall_law;
  // per-particle materials only (else empty): the law of materials (a, b) at a * material_count + b, and the
  // wall law of material a
  int material_count = 1;
  std::vector<ContactLaw> pair_laws, wall_laws;
  std::vector<PlaneWall> planes;  // unit normals
  LifterGeometry lifters;
  int slot_cylinder = -1, slot_plane0 = -1, slot_lifters = -1, slot_count = 0;
  std::array<double, 3> box_length{}, half_box{};  // half_box = +inf on non-periodic axes

  // state
  ParticleArrays p;
  std::vector<WallFlags> wall_flags;
  std::vector<WallSlot> slots;
  CellGrid grid;
  NeighbourList nl;
  std::vector<SavedContact> pending_contacts;  // histories of a list invalidated by add/remove
  std::vector<ParticleIndex> index_of_id;  // by ParticleId; kInvalidIndex when removed
  ParticleId next_id = 0;
  double time = 0.0, cylinder_angle = 0.0, omega = 0.0;
  StepCount step = 0;
  bool needs_setup = true;   // rebuild + initial forces before the next step (construction, add, remove)
  bool started = false;      // first half of the next step (kick + drift) already done by the last pass
  // Bound on any particle's displacement since the last rebuild (m): the sum over drifts of dt x the largest
  // speed of that drift. The list is rebuilt when it passes skin/2. Conservative, and needs no stored
  // reference positions (saves 12 B per particle against a per-particle displacement test).
  double displacement_bound_m = 0.0;
  std::size_t rebuild_count = 0;
  Monitors monitors;
  PhaseTimes times;
  std::vector<WallContactOnset> onsets;
  std::vector<WallContactEnd> ends;

  // scratch (not state)
  SlabSchedule schedule;
  std::vector<ParticleResult> particle_results;  // per slab
  std::vector<SlabResult> slab_results;          // per slab (pair pass)

  double radius(ParticleIndex i) const { return features.polydisperse ? p.radius[i] : mono_radius; }
  double mass(ParticleIndex i) const { return features.polydisperse ? p.mass[i] : mono_mass; }
};

// neighbour.cpp
/// Wraps periodic positions, re-sorts particles along cell order, rebuilds the half list, carries histories.
void rebuild_neighbours(EngineState& s);
/// Moves the non-zero pair histories of the current list into s.pending_contacts and invalidates the list.
void stash_pair_contacts(EngineState& s);
/// New arrays hold old[order[k]] at k (order may be shorter: compaction). Index map not updated.
void reorder_particles(EngineState& s, const std::vector<ParticleIndex>& order);
/// Resize every per-particle array to s.p.size() (new entries zero).
void resize_particle_arrays(EngineState& s, std::size_t n);
/// Cell grid geometry for the current max radius (does not bin).
void setup_grid(EngineState& s);
/// nl.touching from the springs (history != 0) when its size does not match the list (rebuild, load).
void sync_touching(EngineState& s);

// engine.cpp
[[noreturn]] void throw_guard(const EngineState& s, ParticleIndex i, const char* quantity, double value);

/// A drift at the largest squared speed `fastest_sq` (m^2/s^2) adds dt x that speed to the displacement bound.
inline void add_drift_to_bound(EngineState& s, double fastest_sq) {
  s.displacement_bound_m += std::sqrt(fastest_sq) * s.dt;
}
/// The neighbour list must be rebuilt before the next pair pass: some particle may have moved more than skin/2.
inline bool rebuild_due(const EngineState& s) { return s.displacement_bound_m > 0.5 * s.config.skin_m; }

}  // namespace millsound::kernels
