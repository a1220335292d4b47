// Neighbour search against brute force (periodic boundaries, after re-sorting) and history carry-over.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "millsound/kernels/engine.hpp"
#include "scenes.hpp"

using namespace millsound::kernels;
using millsound::kernels::test::elastic_config;

namespace {

std::vector<std::pair<ParticleId, ParticleId>> brute_force_pairs(const Engine& e, double extra) {
  const ParticleView v = e.particles();
  const DomainBox& box = e.config().domain;
  const double len[3] = {box.hi.x - box.lo.x, box.hi.y - box.lo.y, box.hi.z - box.lo.z};
  auto wrap = [&](double d, int a) {
    if (!box.periodic[a]) return d;
    if (d > 0.5 * len[a]) d -= len[a];
    if (d < -0.5 * len[a]) d += len[a];
    return d;
  };
  std::vector<std::pair<ParticleId, ParticleId>> out;
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j) {
      const double dx = wrap(v.x[i] - v.x[j], 0), dy = wrap(v.y[i] - v.y[j], 1), dz = wrap(v.z[i] - v.z[j], 2);
      const double cut = v.radius(static_cast<ParticleIndex>(i)) + v.radius(static_cast<ParticleIndex>(j)) + extra;
      if (dx * dx + dy * dy + dz * dz < cut * cut)
        out.emplace_back(std::min(v.id[i], v.id[j]), std::max(v.id[i], v.id[j]));
    }
  std::sort(out.begin(), out.end());
  return out;
}

/// Random gas of n spheres in a box of edge L (periodic flags as given); optionally polydisperse.
Engine random_gas(std::size_t n, double edge, std::array<bool, 3> periodic, bool poly, unsigned seed) {
  EngineConfig c = elastic_config();
  c.domain.lo = {0.0, 0.0, 0.0};
  c.domain.hi = {edge, 0.8 * edge, 1.2 * edge};
  c.domain.periodic = periodic;
  c.polydisperse = poly;
  c.particle_radius_m = 5e-3;
  c.skin_m = 2e-3;
  c.dt_s = 2e-6;  // 0.17 T_R of the smallest (3 mm) ball
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(0.0, 1.0), uv(-2.0, 2.0), ur(3e-3, 5e-3);
  std::vector<ParticleInit> p;
  while (p.size() < n) {  // rejection sampling: no initial overlaps (the guards would refuse them)
    ParticleInit q{{0.006 + ux(rng) * (edge - 0.012), 0.006 + ux(rng) * (0.8 * edge - 0.012), 0.006 + ux(rng) * (1.2 * edge - 0.012)},
                   {uv(rng), uv(rng), uv(rng)}, {}, poly ? ur(rng) : 5e-3};
    bool free = true;
    for (const ParticleInit& o : p) free = free && norm(o.position_m - q.position_m) > o.radius_m + q.radius_m;
    if (free) p.push_back(q);
  }
  return Engine(c, p);
}

}  // namespace

TEST(Neighbours, EqualBruteForceOnRandomConfigurations) {
  // overlapping random positions are fine here: only the list is compared, no step is taken
  int case_number = 0;
  for (const std::array<bool, 3> periodic : {std::array<bool, 3>{true, true, true}, std::array<bool, 3>{false, false, true},
                                              std::array<bool, 3>{true, false, false}, std::array<bool, 3>{false, false, false}})
    for (bool poly : {false, true}) {
      const Engine e = random_gas(500, 0.15, periodic, poly, 7u + case_number++);
      const auto pairs = e.neighbour_pairs();
      EXPECT_GT(pairs.size(), 50u);
      EXPECT_EQ(pairs, brute_force_pairs(e, e.config().skin_m)) << "periodic " << periodic[0] << periodic[1] << periodic[2]
                                                                 << " poly " << poly;
    }
}

TEST(Neighbours, EqualBruteForceAfterMotionAndResort) {
  // a dilute elastic gas moving at ~2 m/s crosses the periodic boundaries and triggers rebuilds (re-sorts)
  Engine e = random_gas(300, 0.2, {true, true, true}, false, 3u);
  // between rebuilds the list must contain every pair that can touch: distance < r_i + r_j
  for (int k = 0; k < 40; ++k) {
    e.step(25);
    const auto list = e.neighbour_pairs();
    for (const auto& pair : brute_force_pairs(e, 0.0))
      ASSERT_TRUE(std::binary_search(list.begin(), list.end(), pair)) << pair.first << "-" << pair.second;
  }
  EXPECT_GT(e.neighbour_rebuild_count(), 5u);
  // a fresh rebuild of the moved, re-sorted system equals brute force exactly
  e.remove_particles(std::vector<ParticleId>{0});
  e.step(0);
  EXPECT_EQ(e.neighbour_pairs(), brute_force_pairs(e, e.config().skin_m));
}

TEST(Neighbours, PairHistorySurvivesRebuildsAndResorts) {
  // A bed in a drum turning at 3 rad/s with a 0.3 mm skin: after 800 steps many contacts carry a tangential
  // spring, and neighbour rebuilds (with re-sorts) have happened while they persisted. Then force one more rebuild and
  // re-sort (removing an unrelated particle, step(0)): every surviving spring must be bitwise unchanged.
  EngineConfig c = millsound::kernels::test::drum_config(3.0);
  c.skin_m = 3e-4;
  Engine e(c, millsound::kernels::test::drum_lattice(c, 600, 12));
  e.step(800);
  EXPECT_GT(e.neighbour_rebuild_count(), 1u);
  std::vector<std::pair<std::pair<ParticleId, ParticleId>, Vec3>> springs;
  for (const auto& pr : e.neighbour_pairs()) {
    const Vec3 h = e.pair_tangential_history(pr.first, pr.second);
    if (norm(h) > 0.0 && pr.first != 599 && pr.second != 599) springs.push_back({pr, h});
  }
  EXPECT_GT(springs.size(), 20u);
  const std::size_t rebuilds = e.neighbour_rebuild_count();
  e.remove_particles(std::vector<ParticleId>{599});
  e.step(0);
  EXPECT_EQ(e.neighbour_rebuild_count(), rebuilds + 1);
  for (const auto& [pr, h] : springs) {
    EXPECT_EQ(e.pair_tangential_history(pr.first, pr.second), h) << pr.first << "-" << pr.second;
    EXPECT_EQ(e.pair_tangential_history(pr.second, pr.first), -h);  // seen from the other particle
  }
}
