#pragma once
// The fill (SCENE_KEYS.md "Filling level"): a surplus of balls on a seeded loose lattice inside the shell,
// poured into a packed bed under gravity (strongly damped), measured (bed.hpp measure_fill) and cut down to
// the requested filling level at the packing it reached. The production run starts from the kept balls.
#include <cstdint>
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
FilledBed fill_drum(const Scene& scene);

}  // namespace millsound::drum
