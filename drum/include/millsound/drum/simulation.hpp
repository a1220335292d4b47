#pragma once
// The drum run driver: builds the kernels::Engine for a scene, fills the drum, settles the bed, spins the
// shell up, detects the steady state and records impacts. Also the geometry helpers the tests use.
#include <cstdint>
#include <random>
#include <span>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/drum/scene.hpp"
#include "millsound/kernels/config.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// Engine configuration for a scene: materials, dt, skin, domain (periodic along the drum axis z), the
/// cylinder shell (axis z through the origin, gravity −y) with lifters, or the plate (plane y = 0) of
/// plate_impact. record_events switches on the wall-contact onset/end events (recording window only).
kernels::EngineConfig engine_config(const Scene& scene, bool record_events);

/// Initial positions for the filling: the lowest `count` sites of a loose lattice (spacing 1.03 d_max in x, y;
/// axial layers ≥ d_max apart, alternate layers offset by half a cell, as the LIGGGHTS anchor) inside the
/// shell (and clear of lifters), with a seeded jitter of ±0.008 d in x, y and ±0.1 d along the axis that keeps
/// every pair apart (the axial jitter lets the layers interlock into a 3D packing). Sizes of a polydisperse
/// scene are assigned to sites by a seeded shuffle of the class counts.
/// Throws SceneError when the lattice cannot hold `count` balls (fill level too high for the drum).
std::vector<kernels::ParticleInit> fill_sites(const Scene& scene, std::int64_t count);

/// Radii of `count` balls of a scene drawn from `rng`: all 0 (= the mono-sized radius) without a size
/// distribution; otherwise the class counts (number fractions, rounded cumulatively) in a seeded shuffle.
std::vector<double> fill_radii(const Scene& scene, std::int64_t count, std::mt19937_64& rng);

/// The pour fill (drum.fill = "pour"), as the peers' decks make their beds (../shared/anchors/*/gen_geometry.py):
/// `count` balls at random non-overlapping positions (random sequential addition, centres ≥ 1.02 (r_i + r_j)
/// apart, ≥ 0.6 d_max inside the shell or the lifter tops), inserted from the drum bottom up — the insertion
/// ceiling starts 2 d above the bottom and rises by d/4 every 2000 tries — then settling with the scene's own
/// contacts until the mean kinetic energy per ball is below 1e-4 m g d (at least kPourMinS, at most kPourMaxS).
/// Returns the balls at rest (id order) and the settling steps. Throws SceneError when the balls do not fit at
/// random (the insertion jams), NumericalFailure on a blow-up.
struct PourResult {
  std::vector<kernels::ParticleInit> balls;
  std::uint64_t steps = 0;
};
PourResult pour(const Scene& scene, std::int64_t count);
inline constexpr double kPourMinS = 0.5;  // s: a ball from the top falls √(2D/g) = 0.36 s across a 0.635 m drum
inline constexpr double kPourMaxS = 3.0;  // s: cap, as the compaction's (the peers settle a fixed 0.8 s)

/// The random insertion of pour() alone.
std::vector<kernels::ParticleInit> pour_sites(const Scene& scene, std::int64_t count);

/// Number of sites of the filling lattice (the most balls fill_sites can place).
std::int64_t fill_site_count(const Scene& scene);

/// Area of the circular segment of a circle of radius R below the horizontal line y = h (centre at 0):
/// R² acos(h/R) − h √(R² − h²).
double segment_area_below(double radius_m, double height_m);

/// Filling level of a settled bed: in bins of width d along x the bed reaches from the shell up to the highest
/// ball top (y + r) in the bin; FL = the area under this surface profile, inside the circle, / πR² (voids
/// included; an uneven or heaped surface is measured as it is).
double measure_fill_level(const kernels::ParticleView& particles, double drum_radius_m);

/// The achieved filling level of a settled bed by volume balance (the definition behind the fill count).
struct FillMeasure {
  double fill_level = 0.0;           // Σ V_i / (φ_bulk π R² L): the cross-section a bed of the bulk solid fraction fills
  double bulk_solid_fraction = 0.0;  // φ_bulk: ball volume / volume in the bed's interior (0 if too small to measure)
  double envelope_fill_level = 0.0;  // measure_fill_level: the area under the ball-top profile (upper bound)
};

/// φ_bulk counts the balls whose centres lie in the bed's interior — more than 2 d_max inside the shell and
/// more than 2 d_max below the ball-top profile — so the wall layer's and the rough surface's extra voids do
/// not count; FL = Σ V_i / (φ_bulk π R² L). An interior smaller than 10 d_max² (a very low fill) falls back
/// to the envelope.
FillMeasure measure_fill(const kernels::ParticleView& particles, double drum_radius_m, double length_m);

/// Mean angular velocity of the bed about the drum axis, Σ m (x v_y − y v_x) / Σ m (x² + y²) [rad/s].
double bed_angular_velocity(const kernels::ParticleView& particles);

/// Mean angular velocity about the axis of the balls within 1.5 diameters of the shell [rad/s]: equal to Ω
/// when the outer layer co-rotates with the shell, below it when the bed slips on a smooth wall.
double shell_layer_angular_velocity(const kernels::ParticleView& particles, double drum_radius_m);

/// Dynamic angle of repose [rad]: slope angle of a straight line fitted (least squares) to the free surface,
/// the highest ball top in bins of width 2 d_max along x, over the bins whose surface point lies more than
/// 3 d_max inside the shell. Positive when the surface rises towards +x, the side a counter-clockwise shell
/// lifts the bed on. 0 with fewer than 3 such bins.
double free_surface_angle(const kernels::ParticleView& particles, double drum_radius_m);

/// Fraction of the balls turning with the shell at more than half its angular speed, (x v_y − y v_x)/r² >
/// Ω/2: the passive region carried up by the shell (the rest flows down in the active layer, or slips).
double corotating_fraction(const kernels::ParticleView& particles, double omega_rad_s);

/// Fraction of the balls in free flight above the bed, the cataracting curtain: balls with at most
/// kAirborneMaxNeighbours other ball centres within kAirborneNeighbourRadius d_max (minimum image along the
/// periodic axis of length length_m) and more than d_max / 2 off the shell. A ball in the dense bed or in the
/// cascading layer has 6-12 such neighbours even while its contacts rattle open and shut; a ball thrown off the
/// shoulder has 0-2. Cell grid of 1.5 d_max cells, O(N); fixed-order count (deterministic).
double airborne_fraction(const kernels::ParticleView& particles, double drum_radius_m, double length_m);
inline constexpr double kAirborneNeighbourRadius = 1.5;  // neighbour sphere radius, in d_max
inline constexpr int kAirborneMaxNeighbours = 2;          // at most this many neighbours = airborne

/// Axial layering of a bed, 0 (balls spread evenly along the axis) … 1 (all in planes): the largest axial
/// structure factor max_k |(1/N) Σ_i exp(2πi k z_i / L)| over k = 1 … max(1, round(L / d_max)), L the periodic
/// length. A bed of balls in K equally spaced axial planes — the old peer decks' lattice with layer spacing d,
/// a 2D system in disguise — has 1 at k = K; N balls at random positions along the axis ~ √(π/4N) (0.05 at N = 300).
double axial_layering(const kernels::ParticleView& particles, double length_m);

/// Share of the kinetic energy of translation that is axial, √(Σ v_z² / Σ |v|²): exactly 0 for balls kept in
/// axial planes (no contact has an axial component), of order 0.1–0.3 in a flowing 3D bed. 0 at rest.
double axial_velocity_fraction(const kernels::ParticleView& particles);

/// Froude number Ω² R / g of the drum.
double froude_number(double omega_rad_s, double drum_radius_m, double gravity_m_s2 = 9.81);

/// Angular speed for rpm: Ω = 2π N / 60.
double omega_from_rpm(double rpm);

/// Writes the particles as a VTK PolyData file (.vtp, ASCII, %.9g): id, radius, velocity, angular velocity,
/// speed (ParaView). read_bed reads it back (to 9 digits: a run from it is close to, not bitwise, the original).
void write_vtp(const std::filesystem::path& file, const kernels::ParticleView& particles, double time_s);

}  // namespace millsound::drum
