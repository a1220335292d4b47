#pragma once
// The fill (SCENE_KEYS.md "Filling level"): a surplus of balls on a seeded loose lattice inside the shell,
// poured into a packed bed under gravity (strongly damped), measured (bed.hpp measure_fill) and cut down to
// the requested filling level at the packing it reached. The production run starts from the kept balls.
#include <atomic>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <vector>

#include "millsound/drum/scene.hpp"
#include "millsound/kernels/config.hpp"

namespace millsound::drum {

/// Initial positions for the filling: the lowest `count` sites of a loose lattice (spacing 1.03 d_max in x, y;
/// axial layers ≥ d_max apart, alternate layers offset by half a cell, as the LIGGGHTS anchor) inside the
/// shell (and clear of lifters), with a seeded jitter of ±0.008 d in x, y and ±0.1 d along the axis that keeps
/// every pair apart (the axial jitter lets the layers interlock into a 3D packing). Sizes of a polydisperse
/// scene are assigned to sites by a seeded shuffle of the class counts.
/// Throws SceneError when the lattice cannot hold `count` balls (fill level too high for the drum).
std::vector<kernels::ParticleInit> fill_sites(const Scene& scene, std::int64_t count);

/// Number of sites of the filling lattice (the most balls fill_sites can place).
std::int64_t fill_site_count(const Scene& scene);

/// Throws SceneError when the drum's fill lattice cannot hold the scene's balls (drum.particle_count, or the
/// count drum.fill_level asks for): everything about the fill that can be refused before a step (fill_drum
/// calls it first; a sweep calls it for every condition before the first one runs).
void check_fill(const Scene& scene);

/// The packed bed cut down to the requested filling level.
struct CompactedBed {
  std::vector<kernels::ParticleInit> particles;  ///< the kept balls at rest, in id order
  std::uint64_t steps = 0;                       ///< steps of the compaction (its own, strongly damped engine)
  double solid_fraction = 0.0;                   ///< interior solid fraction φ_c of the kept bed (sets the count)
  double fill_level = 0.0;                       ///< FL measured at the end of the compaction (surplus removed)
};

/// The fill of a drum scene: the surplus (the nominal count, or drum.particle_count, up to φ =
/// kInsertSolidFraction and what the lattice holds) on the lattice, compacted and cut down.
/// Throws SceneError when drum.particle_count does not fit the lattice, NumericalFailure on a blow-up.
struct FilledBed {
  std::int64_t particles_inserted = 0;  ///< the surplus inserted before the count is known
  CompactedBed bed;
};

/// The run's progress observer and stop flag, seen by the fill between chunks of 100 steps.
struct FillControl {
  const std::atomic<bool>* stop = nullptr;
  /// simulated time of the fill so far and its cap (1 s; it usually comes to rest well before), steps so far and
  /// the balls being filled (the surplus), after every chunk
  std::function<void(double simulated_s, double max_s, std::uint64_t steps, std::size_t balls)> on_progress;
};

/// The stop flag was raised during the fill. The fill is not checkpointed (it is a few seconds of wall time),
/// so the run ends at once with nothing written; running the same command again repeats it exactly.
class FillStopped : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

FilledBed fill_drum(const Scene& scene, const FillControl& control = {});

}  // namespace millsound::drum
