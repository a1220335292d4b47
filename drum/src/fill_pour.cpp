// The pour fill (drum.fill = "pour"): random non-overlapping insertion from the drum bottom up, then settling
// with the scene's own contacts — the bed the peers' decks make (../shared/anchors/*/gen_geometry.py, in.settle).
#include <algorithm>
#include <cmath>
#include <functional>
#include <random>

#include "adapters.hpp"
#include "bed.hpp"
#include "fill.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound::drum {

std::vector<kernels::ParticleInit> pour_sites(const Scene& s, std::int64_t count) {
  constexpr double kGap = 1.02;              // centres at least 1.02 (r_i + r_j) apart (the peers' 2 % gap)
  constexpr std::uint64_t kTriesPerRaise = 2000;  // the ceiling rises by d/4 every this many tries (peers)
  std::mt19937_64 rng(s.seed);
  std::vector<double> radii = fill_radii(s, count, rng);
  // A size mixture: largest first, each ball anywhere in the drum. In random order the random insertion jams
  // before the big balls find room among the small ones (the 12.7 + 25.4 mm mixture at FL 0.5: 4705 of 5063
  // placed); inserted first, the small ones fill the gaps between them. Without the rising ceiling the sizes start
  // mixed in height (with it, largest first would lay every big ball at the bottom). One size: the peers' pour.
  const bool mixture = s.particles.size_distribution.diameters_m.size() > 1;
  if (mixture) std::stable_sort(radii.begin(), radii.end(), std::greater<>());
  const auto& classes = s.particles.size_distribution.diameters_m;
  const double d = classes.empty() ? s.particles.diameter_m : *std::max_element(classes.begin(), classes.end());
  const double radius_of_drum = 0.5 * s.drum.diameter_m, length = s.drum.length_m;
  const double r_max = radius_of_drum - 0.6 * d - (s.drum.lifters.count > 0 ? s.drum.lifters.height_m : 0.0);
  auto radius = [&](std::size_t i) { return radii[i] > 0.0 ? radii[i] : 0.5 * s.particles.diameter_m; };
  // cell grid of edge ≥ the largest contact distance; periodic along z with cells of exactly L / nz
  const double cell = kGap * d;
  const int nz = std::max(1, static_cast<int>(length / cell));
  const double cell_z = length / nz;
  const int nxy = 2 * static_cast<int>(std::ceil(radius_of_drum / cell)) + 1;  // x, y cells over [-R, R]
  auto cell_xy = [&](double v) { return std::clamp(static_cast<int>(std::floor((v + radius_of_drum) / cell)), 0, nxy - 1); };
  auto cell_of_z = [&](double z) { return std::clamp(static_cast<int>(z / cell_z), 0, nz - 1); };
  auto cell_index = [&](int ix, int iy, int iz) { return (static_cast<std::size_t>(iz) * nxy + iy) * nxy + ix; };
  std::vector<std::vector<std::uint32_t>> grid(static_cast<std::size_t>(nxy) * nxy * nz);
  std::vector<kernels::ParticleInit> out;
  out.reserve(static_cast<std::size_t>(count));
  auto uniform = [&](double lo, double hi) { return lo + (hi - lo) * (static_cast<double>(rng() >> 11) * 0x1.0p-53); };
  const int z_offsets = std::min(nz, 3);  // distinct z cells: 0, +1, -1 (wrapped), fewer when nz < 3
  auto fits = [&](double x, double y, double z, double r) {
    const int ix = cell_xy(x), iy = cell_xy(y), iz = cell_of_z(z);
    for (int oz = 0; oz < z_offsets; ++oz) {
      const int kz = ((iz + (oz == 0 ? 0 : oz == 1 ? 1 : -1)) % nz + nz) % nz;
      for (int ky = std::max(0, iy - 1); ky <= std::min(nxy - 1, iy + 1); ++ky)
        for (int kx = std::max(0, ix - 1); kx <= std::min(nxy - 1, ix + 1); ++kx)
          for (std::uint32_t j : grid[cell_index(kx, ky, kz)]) {
            const kernels::Vec3& q = out[j].position_m;
            double gz = std::fabs(q.z - z);
            gz = std::min(gz, length - gz);  // minimum image along the periodic axis
            const double reach = kGap * (r + radius(j));
            if ((q.x - x) * (q.x - x) + (q.y - y) * (q.y - y) + gz * gz < reach * reach) return false;
          }
    }
    return true;
  };
  double ceiling = mixture ? r_max : -r_max + 2.0 * d;
  const std::uint64_t max_tries = 2000 * static_cast<std::uint64_t>(count) + 1000000;
  std::uint64_t tries = 0;
  while (static_cast<std::int64_t>(out.size()) < count) {
    if (tries >= max_tries)
      throw SceneError((s.source.empty() ? std::string("scene") : s.source) + ": drum.fill = \"pour\": " + std::to_string(count) +
                       " balls do not fit this drum at random (placed " + std::to_string(out.size()) + " after " + std::to_string(tries) +
                       " tries; random insertion jams near a solid fraction of 0.35); lower drum.fill_level or drum.particle_count, or use drum.fill = \"compact\"");
    const double r = radius(out.size());
    const double x = uniform(-r_max, r_max), y = uniform(-r_max, std::min(ceiling, r_max)), z = uniform(0.0, length);
    ++tries;
    if (tries % kTriesPerRaise == 0 && ceiling < r_max) ceiling += 0.25 * d;  // raise the ceiling as the bottom fills
    if (std::hypot(x, y) > r_max || !fits(x, y, z, r)) continue;
    kernels::ParticleInit b;
    b.position_m = {x, y, z};
    b.radius_m = radii[out.size()];
    grid[cell_index(cell_xy(x), cell_xy(y), cell_of_z(z))].push_back(static_cast<std::uint32_t>(out.size()));
    out.push_back(b);
  }
  return out;
}

PourResult pour(const Scene& s, std::int64_t count, const FillControl& control) {
  const std::vector<kernels::ParticleInit> sites = pour_sites(s, count);
  kernels::Engine engine(engine_config(s, false), sites);
  PourResult r;
  r.steps = settle_until_rest(engine, s, kPourMinS, kPourMaxS, "the pour", control);
  const kernels::ParticleView p = engine.particles();
  const FillMeasure f = measure_fill(p, 0.5 * s.drum.diameter_m, s.drum.length_m);
  r.solid_fraction = f.bulk_solid_fraction;
  r.fill_level = f.fill_level;
  r.balls.resize(sites.size());
  for (std::size_t k = 0; k < sites.size(); ++k) {
    const kernels::ParticleIndex i = engine.index_of(static_cast<kernels::ParticleId>(k));
    r.balls[k].position_m = p.position(i);
    r.balls[k].radius_m = sites[k].radius_m;
  }
  return r;
}

}  // namespace millsound::drum
