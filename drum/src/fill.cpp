// The fill: a seeded loose lattice of a surplus of balls, poured into a packed bed under gravity, measured,
// and cut down to the requested filling level (SCENE_KEYS.md "Filling level").
#include "fill.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "adapters.hpp"
#include "bed.hpp"
#include "bed_engine.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"

namespace millsound::drum {

namespace {
struct Site {
  double y, x, z;
};

/// Every lattice site inside the shell, lowest first (ties: x, then z) — a bed growing from the drum bottom.
std::vector<Site> lattice_sites(const Scene& s) {
  const double d = max_diameter(s);
  const double radius = 0.5 * s.drum.diameter_m;
  const double spacing = 1.03 * d;  // in-plane lattice spacing (anchor)
  // axial layers at least d apart, evenly spaced over the periodic length
  const int layers = std::max(1, static_cast<int>(std::floor(s.drum.length_m / d)));
  const double dz = s.drum.length_m / layers;
  // sites must keep the ball inside the shell, clear of lifter bars (their tops reach R − height)
  const double r_max = radius - 0.6 * d - (s.drum.lifters.count > 0 ? s.drum.lifters.height_m : 0.0);
  const int m = static_cast<int>(radius / spacing) + 2;
  std::vector<Site> sites;
  for (int k = 0; k < layers; ++k) {
    const double z = (k + 0.5) * dz;
    const double off = (k % 2) ? 0.5 * spacing : 0.0;
    for (int i = -m; i <= m; ++i)
      for (int j = -m; j <= m; ++j) {
        const double x = i * spacing + off, y = j * spacing + off;
        if (std::hypot(x, y) <= r_max) sites.push_back({y, x, z});
      }
  }
  std::sort(sites.begin(), sites.end(), [](const Site& a, const Site& b) {
    if (a.y != b.y) return a.y < b.y;
    if (a.x != b.x) return a.x < b.x;
    return a.z < b.z;
  });
  return sites;
}
}  // namespace

std::vector<double> fill_radii(const Scene& s, std::int64_t count, std::mt19937_64& rng) {
  std::vector<double> radii(static_cast<std::size_t>(count), 0.0);
  const auto& sd = s.particles.size_distribution;
  if (!sd.diameters_m.empty()) {
    const std::vector<double> n = number_fractions(sd);
    std::size_t at = 0;
    double cumulative = 0.0;
    for (std::size_t c = 0; c < n.size(); ++c) {
      cumulative += n[c];
      const auto end = c + 1 == n.size() ? radii.size()
                                         : std::min(radii.size(), static_cast<std::size_t>(std::llround(cumulative * count)));
      for (; at < end; ++at) radii[at] = 0.5 * sd.diameters_m[c];
    }
    std::shuffle(radii.begin(), radii.end(), rng);
  }
  return radii;
}

std::int64_t fill_site_count(const Scene& s) { return static_cast<std::int64_t>(lattice_sites(s).size()); }

std::vector<kernels::ParticleInit> fill_sites(const Scene& s, std::int64_t count) {
  const double d = max_diameter(s);
  const std::vector<Site> sites = lattice_sites(s);
  if (static_cast<std::int64_t>(sites.size()) < count)
    throw SceneError("drum.fill_level: " + std::to_string(count) + " balls do not fit the filling lattice (" +
                     std::to_string(sites.size()) + " sites inside the shell); lower drum.fill_level or enlarge the drum");
  std::mt19937_64 rng(s.seed);
  // jitter in [−0.008, 0.008] d in x and y: the lattice gap 0.03 d leaves every pair of a layer at least
  // 0.007 d apart. Axially [−0.1, 0.1] d: balls of neighbouring layers (offset by half a cell in x and y,
  // ≥ 0.705 d apart in-plane) stay ≥ √(0.705² + 0.8²) d = 1.066 d apart. Without it every ball sits exactly
  // on its layer plane z = (k + ½)·dz with dz ≥ d: no contact between layers has an axial component, so the
  // bed would stay four decoupled 2D disc packings for the whole run (measured: v_z = 0 to the last bit).
  auto uniform = [&] { return static_cast<double>(rng() >> 11) * 0x1.0p-53 * 2.0 - 1.0; };
  auto jitter = [&] { return uniform() * 0.008 * d; };
  auto axial_jitter = [&] { return uniform() * 0.1 * d; };
  const std::vector<double> radii = fill_radii(s, count, rng);
  std::vector<kernels::ParticleInit> out(static_cast<std::size_t>(count));
  for (std::size_t i = 0; i < out.size(); ++i) {
    out[i].position_m = {sites[i].x + jitter(), sites[i].y + jitter(), sites[i].z + axial_jitter()};
    out[i].radius_m = radii[i];
  }
  return out;
}

std::uint64_t settle_until_rest(kernels::Engine& engine, const Scene& s, double min_s, double max_s, const char* what,
                                const FillControl& control) {
  constexpr double kRestFraction = 1e-4;  // ½ m v² < 1e-4 m g d: v < √(2e-4 g d) = 5 mm/s for d = 12.7 mm
  constexpr std::uint64_t kChunk = 100;   // steps between kinetic-energy checks
  auto steps_for = [&](double seconds) { return static_cast<std::uint64_t>(std::llround(seconds / s.time.dt_s)); };
  const double mass = kernels::sphere_mass(0.5 * s.particles.diameter_m, s.particles.material.density_kg_m3);
  const double ke_rest = kRestFraction * mass * -s.gravity_m_s2[1] * s.particles.diameter_m * static_cast<double>(engine.particles().size());
  const std::uint64_t start = engine.step_count(), min_steps = start + steps_for(min_s), max_steps = start + steps_for(max_s);
  while (engine.step_count() < max_steps) {
    try {
      engine.step(kChunk);
    } catch (const kernels::NumericalError& e) {
      throw NumericalFailure(std::string("numerical failure in ") + what + " at t = " + std::to_string(engine.time_s()) + " s: " + e.what());
    }
    if (control.stop && control.stop->load())
      throw FillStopped(std::string("interrupted during ") + what + " at t = " + std::to_string(engine.time_s()) +
                        " s; the fill is not checkpointed, so nothing was written: run the same command again");
    if (control.on_progress) control.on_progress(engine.time_s(), max_s, engine.step_count() - start, engine.particles().size());
    const kernels::Monitors m = engine.monitors();
    if (engine.step_count() >= min_steps && m.translational_kinetic_energy_j + m.rotational_kinetic_energy_j < ke_rest) break;
  }
  return engine.step_count() - start;
}

namespace {

/// The fill phase (see fill.hpp). The lattice sites (a surplus of balls) settle under gravity with the scene's contacts but
/// strongly damped (e = kFillRestitution), until the mean kinetic energy per ball is below kRestFraction·m g d (after at
/// least kMinFillS, at most kMaxFillS): a poured frictional bed. Then the bed is measured (measure_fill: the
/// solid fraction φ_c of its interior) and the balls above the requested FL are removed from the top — the
/// highest first, until the remaining solid volume is about FL·π(D/2)²·L·φ_c (paper: FL = the cross-section the
/// bed occupies, voids included; the count kept is the one within ±10 % whose own measured FL is closest to
/// the request) — so the bed fills the requested FL at the packing it actually reached. If the
/// bed is too small to measure φ_c, the nominal count (φ = 0.6) stays. Returns the remaining balls at rest, in
/// id order; the production engine (the scene's materials and variant) starts from them.
CompactedBed compact_bed(const Scene& s, const std::vector<kernels::ParticleInit>& sites, std::int64_t nominal, const FillControl& control) {
  CompactedBed bed;
  constexpr double kMinFillS = 0.05;      // s: balls at the lattice's 0.03 d gaps start at rest (KE = 0)
  constexpr double kMaxFillS = 1.0;       // s: cap; ~4 free falls across a 0.6 m drum, √(2D/g) = 0.35 s
  kernels::EngineConfig c = engine_config(s, false);
  for (kernels::Material* m : {&c.particle_material, &c.wall_material}) {
    m->restitution = kFillRestitution;
    m->normal_damping_coefficient.reset();
  }
  kernels::Engine fill(c, sites);
  bed.steps = settle_until_rest(fill, s, kMinFillS, kMaxFillS, "the fill phase", control);
  const kernels::ParticleView p = fill.particles();
  const double radius = 0.5 * s.drum.diameter_m;
  const double phi = measure_fill(p, radius, s.drum.length_m).bulk_solid_fraction;
  bed.solid_fraction = phi;
  // keep the lowest balls (by ball top y + r; ties by id) up to the target solid volume
  std::vector<kernels::ParticleId> order(sites.size());
  for (std::size_t k = 0; k < order.size(); ++k) order[k] = static_cast<kernels::ParticleId>(k);
  auto top = [&](kernels::ParticleId id) {
    const kernels::ParticleIndex i = fill.index_of(id);
    return p.y[i] + p.radius(i);
  };
  std::stable_sort(order.begin(), order.end(), [&](kernels::ParticleId a, kernels::ParticleId b) { return top(a) < top(b); });
  auto count_for = [&](double solid_fraction) {
    const double target = s.drum.fill_level * std::numbers::pi * radius * radius * s.drum.length_m * solid_fraction;  // m³ of balls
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
    return measure_fill(v, radius, s.drum.length_m);
  };
  std::size_t keep = std::min(order.size(), static_cast<std::size_t>(nominal));
  if (phi > 0.0 && s.drum.particle_count == 0) {
    const std::size_t lo = std::max<std::size_t>(1, count_for(0.9 * phi)), hi = count_for(1.1 * phi);
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t n = lo; n <= hi; ++n) {
      const FillMeasure f = measure_first(n);
      const double miss = std::fabs(f.fill_level - s.drum.fill_level);
      if (f.bulk_solid_fraction > 0.0 && miss < best) best = miss, keep = n, bed.solid_fraction = f.bulk_solid_fraction;
    }
  }
  std::vector<kernels::ParticleId> kept(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep));
  std::sort(kept.begin(), kept.end());
  std::vector<kernels::ParticleInit>& out = bed.particles;
  out.resize(kept.size());
  for (std::size_t k = 0; k < out.size(); ++k) {
    const kernels::ParticleIndex i = fill.index_of(kept[k]);
    out[k].position_m = p.position(i);
    out[k].radius_m = sites[kept[k]].radius_m;
  }
  std::vector<kernels::ParticleId> removed(order.begin() + static_cast<std::ptrdiff_t>(keep), order.end());
  fill.remove_particles(removed);
  bed.fill_level = measure_fill(fill.particles(), radius, s.drum.length_m).fill_level;
  return bed;
}

}  // namespace

void check_fill(const Scene& s) {
  // Only the compact fill places balls on the lattice; the pour inserts at random and checks itself (pour_sites).
  if (s.drum.fill == FillMethod::pour) return;
  const std::int64_t pinned = s.drum.particle_count;  // > 0: exactly this many balls
  const std::int64_t nominal = pinned > 0 ? pinned : fill_particle_count(s);
  const std::int64_t sites = fill_site_count(s);
  const std::string where = s.source.empty() ? std::string("scene") : s.source;
  // the lattice is spaced by the largest ball, so a wide size distribution runs out of sites first
  const std::string hint = s.particles.size_distribution.diameters_m.size() > 1
                               ? " (the lattice is spaced by the largest diameter, " + std::to_string(max_diameter(s)) +
                                     " m: for a size mixture use drum.fill = \"pour\")"
                               : std::string();
  if (pinned > sites)
    throw SceneError(where + ": drum.particle_count = " + std::to_string(pinned) + " balls do not fit the fill lattice of this drum (at most " +
                     std::to_string(sites) + "); lower drum.particle_count or enlarge the drum" + hint);
  if (nominal > sites)
    throw SceneError(where + ": drum.fill_level: " + std::to_string(nominal) + " balls do not fit the filling lattice (" +
                     std::to_string(sites) + " sites inside the shell); lower drum.fill_level or enlarge the drum" + hint);
}

FilledBed fill_drum(const Scene& s, const FillControl& control) {
  check_fill(s);
  FilledBed out;
  const std::int64_t pinned = s.drum.particle_count;  // > 0: exactly this many balls
  const std::int64_t nominal = pinned > 0 ? pinned : fill_particle_count(s);
  if (s.drum.fill == FillMethod::pour) {  // the peers' bed: that many balls poured at random, FL measured, not cut
    PourResult poured = pour(s, nominal, control);
    out.particles_inserted = nominal;
    out.bed.steps = poured.steps;
    out.bed.particles = std::move(poured.balls);
    out.bed.solid_fraction = poured.solid_fraction;
    out.bed.fill_level = poured.fill_level;
    return out;
  }
  // a surplus at φ = kInsertSolidFraction (at least the nominal count, at most what the lattice holds) ...
  const std::int64_t n = std::max(nominal, std::min(fill_particle_count(s, kInsertSolidFraction), fill_site_count(s)));
  out.particles_inserted = n;
  // ... packed, measured, and cut down to the requested FL at the packing it reached
  out.bed = compact_bed(s, fill_sites(s, n), nominal, control);
  return out;
}

}  // namespace millsound::drum

namespace millsound {

void check_start(const drum::Scene& scene) {
  if (!scene.drum.initial_state.empty()) {
    (void)drum::load_initial_state(scene);  // the given bed is read and checked against the scene, in its engine
    return;
  }
  drum::check_fill(scene);
  if (scene.drum.fill == drum::FillMethod::pour)  // the random insertion, which can jam, as the run will do it (seeded)
    (void)drum::pour_sites(scene, scene.drum.particle_count > 0 ? scene.drum.particle_count : drum::fill_particle_count(scene));
}

}  // namespace millsound
