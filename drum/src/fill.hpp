#pragma once
// The fill (SCENE_KEYS.md "Filling level"; private to drum/src): a surplus of balls on a seeded loose lattice inside
// the shell, poured into a packed bed under gravity (strongly damped), measured (bed.hpp measure_fill) and cut down
// to the requested filling level at the packing it reached. The production run starts from the kept balls. Its
// public face: millsound::check_start (what a run's start refuses) and drum::FillStopped (api.hpp).
#include <atomic>
#include <cstdint>
#include <functional>
#include <random>
#include <vector>

#include "millsound/drum/api.hpp"
#include "millsound/drum/scene.hpp"
#include "millsound/kernels/config.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// Restitution of every contact while the surplus is poured (ball-ball and ball-wall; raw damping off): a
/// strongly damped bed comes to rest in 0.05-1 s whatever the scene's own e, so the scene's materials take
/// over from a packed bed at rest. Not a scene key: the fill is a means to a packed bed, not physics the run
/// measures (SCENE_KEYS.md "Filling level").
inline constexpr double kFillRestitution = 0.3;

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

/// The run's progress observer and stop flag, seen by the fill (compaction or pour) between chunks of 100 steps.
struct FillControl {
  const std::atomic<bool>* stop = nullptr;
  /// simulated time of the fill so far and its cap (1 s; it usually comes to rest well before), steps so far and
  /// the balls being filled (the surplus), after every chunk
  std::function<void(double simulated_s, double max_s, std::uint64_t steps, std::size_t balls)> on_progress;
};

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
  double solid_fraction = 0.0;  ///< interior solid fraction of the poured bed (bed.hpp measure_fill)
  double fill_level = 0.0;      ///< its FL by volume balance
};
PourResult pour(const Scene& scene, std::int64_t count, const FillControl& control = {});
inline constexpr double kPourMinS = 0.5;  // s: a ball from the top falls √(2D/g) = 0.36 s across a 0.635 m drum
inline constexpr double kPourMaxS = 3.0;  // s: cap, as the compaction's (the peers settle a fixed 0.8 s)

/// The random insertion of pour() alone.
std::vector<kernels::ParticleInit> pour_sites(const Scene& scene, std::int64_t count);

/// Steps `engine` (at rest or not) until the mean kinetic energy per ball is below 1e-4 m g d (v < 5 mm/s for
/// d = 12.7 mm), after at least min_s and at most max_s of simulated time, in chunks of 100 steps; returns the
/// steps taken. A blow-up throws NumericalFailure naming `what` ("the fill phase", "the pour"); a raised
/// control.stop throws FillStopped; control.on_progress sees every chunk (`balls`: the engine's count).
std::uint64_t settle_until_rest(kernels::Engine& engine, const Scene& scene, double min_s, double max_s, const char* what,
                                const FillControl& control = {});

/// Number of sites of the filling lattice (the most balls fill_sites can place).
std::int64_t fill_site_count(const Scene& scene);

/// Throws SceneError when the drum's fill lattice cannot hold the scene's balls (drum.particle_count, or the
/// count drum.fill_level asks for): everything about the fill that can be refused before a step but the pour's
/// random insertion (fill_drum calls it first; millsound::check_start calls it and then tries the insertion).
void check_fill(const Scene& scene);

/// The packed bed cut down to the requested filling level.
struct CompactedBed {
  std::vector<kernels::ParticleInit> particles;  ///< the kept balls at rest, in id order
  std::uint64_t steps = 0;                       ///< steps of the compaction (its own, strongly damped engine)
  double solid_fraction = 0.0;                   ///< interior solid fraction φ_c of the kept bed (sets the count)
  double fill_level = 0.0;                       ///< FL measured at the end of the compaction (surplus removed)
};

/// The fill of a drum scene (drum.fill): `compact` — the surplus (the nominal count, or drum.particle_count, up
/// to φ = kInsertSolidFraction and what the lattice holds) on the lattice, compacted and cut down; `pour` — the
/// nominal count (or drum.particle_count) poured (pour()), measured but not cut.
/// Throws SceneError when drum.particle_count does not fit the lattice, NumericalFailure on a blow-up.
struct FilledBed {
  std::int64_t particles_inserted = 0;  ///< the surplus inserted before the count is known
  CompactedBed bed;
};

FilledBed fill_drum(const Scene& scene, const FillControl& control = {});

}  // namespace millsound::drum
