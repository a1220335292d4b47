// Engine-level tests: energy, co-rotation, reference equality, variants, determinism, checkpoints, refusal
// of a too-large dt, run-time guards, insertion/removal.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <sstream>
#include <vector>

#include <tbb/global_control.h>
#include <tbb/task_arena.h>

#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/reference.hpp"
#include "scenes.hpp"

using namespace millsound::kernels;
using millsound::kernels::test::drum_config;
using millsound::kernels::test::drum_lattice;
using millsound::kernels::test::elastic_config;

namespace {

std::string snapshot(const Engine& e) {
  std::ostringstream out;
  e.save(out);
  return out.str();
}

/// Hertz elastic energy (8/15) E* sqrt(R*) delta^{5/2} of all overlapping pairs (brute force, min image).
double pair_elastic_energy(const Engine& e) {
  const ParticleView v = e.particles();
  const EngineConfig& c = e.config();
  const double len = c.domain.hi.x - c.domain.lo.x;
  const double e_star = effective_modulus(c.particle_material, c.particle_material);
  double u = 0.0;
  auto wrap = [&](double d) { return d > 0.5 * len ? d - len : (d < -0.5 * len ? d + len : d); };
  for (std::size_t i = 0; i < v.size(); ++i)
    for (std::size_t j = i + 1; j < v.size(); ++j) {
      const double d = std::sqrt(std::pow(wrap(v.x[i] - v.x[j]), 2) + std::pow(wrap(v.y[i] - v.y[j]), 2) +
                                 std::pow(wrap(v.z[i] - v.z[j]), 2));
      const double delta = 2.0 * v.mono_radius_m - d;
      if (delta > 0.0) u += 8.0 / 15.0 * e_star * std::sqrt(0.5 * v.mono_radius_m) * std::pow(delta, 2.5);
    }
  return u;
}

/// 400 steps of both engines (the fast one step by step, counting its contacts) and their worst difference in
/// position (periodic z) and velocity (spin as R w) afterwards.
struct AgainstReference {
  double worst_x = 0.0, worst_v = 0.0;
  std::size_t pair_contacts = 0, wall_contacts = 0;
};
AgainstReference step_against_reference(Engine& fast, ReferenceEngine& ref) {
  const EngineConfig& c = fast.config();
  AgainstReference out;
  for (int k = 0; k < 8; ++k) {
    for (int q = 0; q < 50; ++q) {
      fast.step(1);
      out.pair_contacts += fast.monitors().pair_contacts;
      out.wall_contacts += fast.monitors().wall_contacts;
    }
    ref.step(50);
  }
  const ParticleView v = fast.particles();
  const double len = c.domain.hi.z - c.domain.lo.z;
  for (const ReferenceEngine::Particle& q : ref.particles()) {
    const ParticleIndex i = fast.index_of(q.id);
    const double dz = std::remainder(v.z[i] - q.x.z, len);
    out.worst_x = std::max({out.worst_x, std::fabs(v.x[i] - q.x.x), std::fabs(v.y[i] - q.x.y), std::fabs(dz)});
    out.worst_v = std::max({out.worst_v, std::fabs(v.vx[i] - q.v.x), std::fabs(v.vy[i] - q.v.y), std::fabs(v.vz[i] - q.v.z),
                            std::fabs(v.wx[i] - q.w.x) * c.particle_radius_m});
  }
  return out;
}

/// Settled-ish drum scene: lattice, a few hundred steps, with all features (lifters, events) on.
EngineConfig busy_drum_config() {
  EngineConfig c = drum_config(4.71);  // 45 rpm
  CylinderWall& cy = *c.cylinder;
  cy.lifters = {6, 0.02, 0.015, 0.3};
  c.record_wall_events = true;
  return c;
}

}  // namespace

TEST(Engine, ElasticFrictionlessGasConservesEnergy) {
  // 150 balls in a periodic 0.12 m box at ~1 m/s, elastic and frictionless: velocity Verlet is symplectic
  // here (forces depend on positions only), so the total energy (kinetic + Hertz) has no drift and errs by
  // O((dt/t_c)^2) of the energy in the contacts at any instant. dt = 5e-6 s is ~1/25 of t_c at 1 m/s;
  // tolerance 1e-4 of the total over 20000 steps (~1000 collisions).
  EngineConfig c = elastic_config();
  c.domain.lo = {0.0, 0.0, 0.0};
  c.domain.hi = {0.12, 0.12, 0.12};
  c.domain.periodic = {true, true, true};
  c.dt_s = 5e-6;
  std::mt19937 rng(11);
  std::normal_distribution<double> g(0.0, 0.6);
  std::vector<ParticleInit> p;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 5; ++j)
      for (int k = 0; k < 5; ++k)
        p.push_back({{0.01 + 0.02 * i, 0.012 + 0.024 * j, 0.012 + 0.024 * k}, {g(rng), g(rng), g(rng)}, {}, 0.0});
  Engine e(c, p);
  e.step(1);
  const double e0 = e.monitors().translational_kinetic_energy_j + pair_elastic_energy(e);
  std::size_t contacts_seen = 0;
  double worst = 0.0;
  for (int k = 0; k < 100; ++k) {
    e.step(200);
    contacts_seen += e.monitors().pair_contacts;
    const double total = e.monitors().translational_kinetic_energy_j + pair_elastic_energy(e);
    worst = std::max(worst, std::fabs(total / e0 - 1.0));
  }
  EXPECT_GT(contacts_seen, 0u);
  EXPECT_LT(worst, 1e-4);
  EXPECT_EQ(e.monitors().rotational_kinetic_energy_j, 0.0);  // frictionless: nothing spins
}

TEST(Engine, BallOnRotatingCylinderWallCoRotates) {
  // No gravity, a ball placed at rest relative to the shell (v = Omega x r, w = Omega, equilibrium overlap
  // under its centripetal load): it must stay co-rotating. After half a revolution its angle follows the wall
  // within 1e-3 rad, its spin stays Omega within 1e-6 and no contact is lost; an omitted or wrong wall
  // velocity Omega x r would let friction brake it within milliseconds.
  EngineConfig c = drum_config();
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  const double r = c.particle_radius_m, rc = c.cylinder->radius_m, rr = rc - r;
  const double omega = 10.0;
  c.cylinder->angular_velocity_rad_s = omega;
  const double m = sphere_mass(r, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  const double delta = std::pow(m * omega * omega * rr / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  const double r0 = rr + delta;
  std::vector<ParticleInit> p = {{{0.0, -r0, 0.02}, {omega * r0, 0.0, 0.0}, {0.0, 0.0, omega}, 0.0}};
  Engine e(c, p);
  const StepCount steps = static_cast<StepCount>(std::numbers::pi / omega / c.dt_s);  // half a revolution
  e.step(steps);
  const ParticleView v = e.particles();
  const double ball_angle = std::atan2(v.y[0], v.x[0]);
  const double wall_angle = -0.5 * std::numbers::pi + e.cylinder_angle_rad();
  EXPECT_NEAR(std::remainder(ball_angle - wall_angle, 2.0 * std::numbers::pi), 0.0, 1e-3);
  EXPECT_NEAR(v.wz[0] / omega, 1.0, 1e-6);
  EXPECT_NEAR(std::hypot(v.x[0], v.y[0]), r0, 1e-6);
  EXPECT_EQ(e.monitors().wall_contacts, 1u);
}

TEST(Engine, BallOnSlowRotatingCylinderRollsWithoutSlip) {
  // Gravity on, drum at 1 rad/s (far below critical), ball dropped at rest at the bottom: friction removes
  // the initial slip within milliseconds; afterwards the ball surface moves with the shell at the contact
  // (v + w x (p - x) = Omega x p). Tolerance 1e-3 of the shell speed: Mindlin spring creep only.
  EngineConfig c = drum_config(1.0);
  const double r = c.particle_radius_m, rc = c.cylinder->radius_m;
  std::vector<ParticleInit> p = {{{0.0, -(rc - r) + 1e-6, 0.02}, {}, {}, 0.0}};
  Engine e(c, p);
  e.step(40000);  // 0.2 s
  const ParticleView v = e.particles();
  const Vec3 x = v.position(0), outward = Vec3{x.x, x.y, 0.0} * (1.0 / std::hypot(x.x, x.y));
  const Vec3 contact = outward * rc;
  const Vec3 slip = v.velocity(0) + cross(v.angular_velocity(0), contact - x) - cross(Vec3{0.0, 0.0, 1.0}, contact);
  EXPECT_LT(norm(slip), 1e-3 * rc);
  EXPECT_GT(v.wz[0], 0.5 * rc / r);  // spinning with the drum at ~ Omega R_c / R
  EXPECT_EQ(e.monitors().wall_contacts, 1u);
}

TEST(Engine, FastKernelsEqualReferenceImplementation) {
  // Drum with lifters at 45 rpm, all terms on, 500 balls, 400 steps, a 0.3 mm skin so that the list is
  // rebuilt (and re-sorted) during the run. Fast and reference sum forces in a
  // different order, so they agree to rounding that the dense packing amplifies (chaotic contact network);
  // tolerance 1e-9 m on positions and 1e-6 m/s on velocities after 400 steps (measured ~1e-13 m).
  EngineConfig c = busy_drum_config();
  c.skin_m = 3e-4;
  const auto init = drum_lattice(c, 500, 5);
  Engine fast(c, init);
  ReferenceEngine ref(c, init);
  const AgainstReference d = step_against_reference(fast, ref);
  EXPECT_GT(d.pair_contacts, 10000u);
  EXPECT_GT(d.wall_contacts, 1000u);
  EXPECT_GT(fast.neighbour_rebuild_count(), 1u);
  EXPECT_LT(d.worst_x, 1e-9);
  EXPECT_LT(d.worst_v, 1e-6);
}

TEST(Engine, BallComesToRestOnLifterBar) {
  // Still drum, one lifter bar at the bottom (height 30 mm, width 50 mm): a ball dropped 0.1 mm above the
  // bar's inner face bounces (e = 0.9) and comes to rest on it, at y = -(R_c - h) + R - delta_static with
  // delta_static = (m g / (4/3 E* sqrt(R)))^{2/3} ~ 1e-6 m; tolerance 1e-7 m (the residual bounce after
  // 0.3 s is 0.9^(2n) of 0.1 mm with n ~ 100 bounces). Its contacts are reported as lifter contacts.
  EngineConfig c = drum_config();
  c.record_wall_events = true;
  c.cylinder->lifters = {1, 0.03, 0.05, -0.5 * std::numbers::pi};
  const double r = c.particle_radius_m, face = -(c.cylinder->radius_m - 0.03);
  std::vector<ParticleInit> p = {{{0.0, face + r + 1e-4, 0.02}, {}, {}, 0.0}};
  Engine e(c, p);
  std::size_t lifter_onsets = 0;
  for (int k = 0; k < 600; ++k) {
    e.step(100);
    for (const WallContactOnset& o : e.wall_contact_onsets()) lifter_onsets += e.wall_info(o.wall).kind == WallKind::lifter;
  }
  const double m = sphere_mass(r, 7800.0);
  const double e_star = effective_modulus(c.particle_material, c.wall_material);
  const double delta = std::pow(m * 9.81 / (4.0 / 3.0 * e_star * std::sqrt(r)), 2.0 / 3.0);
  EXPECT_NEAR(e.particles().y[0], face + r - delta, 1e-7);
  EXPECT_NEAR(e.particles().x[0], 0.0, 1e-9);
  EXPECT_GT(lifter_onsets, 0u);
  EXPECT_EQ(e.monitors().wall_contacts, 1u);
}

TEST(Engine, PolydisperseFastKernelsEqualReference) {
  EngineConfig c = drum_config(3.0);
  c.polydisperse = true;
  c.dt_s = 3e-6;  // 0.17 T_R of the smallest ball
  c.skin_m = 3e-4;
  auto init = drum_lattice(c, 400, 9);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(0.7, 1.0);
  for (ParticleInit& p : init) p.radius_m = c.particle_radius_m * u(rng);
  Engine fast(c, init);
  ReferenceEngine ref(c, init);
  fast.step(400);
  ref.step(400);
  const ParticleView v = fast.particles();
  double worst = 0.0;
  for (const ReferenceEngine::Particle& q : ref.particles()) {
    const ParticleIndex i = fast.index_of(q.id);
    worst = std::max({worst, std::fabs(v.x[i] - q.x.x), std::fabs(v.y[i] - q.x.y), std::fabs(v.vx[i] - q.v.x) * 1e-3});
    EXPECT_EQ(v.radius(i), q.radius);
  }
  EXPECT_LT(worst, 1e-9);  // same reasoning as above
}

TEST(Engine, SeveralMaterialsFastKernelsEqualReference) {
  // A turning drum with lifters, polydisperse, three particle materials (steel; a softer, lighter one; a stiffer,
  // denser one) and each pair of two its own e, mu, mu_r (LIGGGHTS' per-type-pair values): the per-particle-
  // material variant against the reference, which takes every contact's law from its pair (particle_pair_law).
  // Same tolerances and reasoning as the one-material comparison. One law for all pairs (the old engine) or the
  // wrong material's density for a ball moves the balls by far more (the contacts' stiffness differs by 2-5x).
  EngineConfig c = busy_drum_config();
  c.skin_m = 3e-4;
  c.polydisperse = true;
  Material soft = c.particle_material, hard = c.particle_material;
  soft.youngs_modulus_pa = 0.3 * c.particle_material.youngs_modulus_pa;
  soft.density_kg_m3 = 2500.0;
  soft.restitution = 0.6;
  hard.youngs_modulus_pa = 2.0 * c.particle_material.youngs_modulus_pa;
  hard.poisson_ratio = 0.2;
  hard.density_kg_m3 = 15000.0;
  hard.friction = 0.5;
  c.extra_particle_materials = {soft, hard};
  c.pair_contacts = {{0, 1, 0.7, 0.2, 1e-5, {}}, {2, 0, 0.8, 0.4, 0.0, {}}, {1, 2, 0.5, 0.1, 2e-6, {}}};
  auto init = drum_lattice(c, 500, 5);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.995, 1.0);  // the lattice's balls still touch within ~0.1 ms
  for (std::size_t k = 0; k < init.size(); ++k) {
    init[k].radius_m = c.particle_radius_m * u(rng);
    init[k].material = static_cast<int>(k % 3);
  }
  Engine fast(c, init);
  ReferenceEngine ref(c, init);
  EXPECT_TRUE(fast.features().materials);
  EXPECT_NE(fast.variant_name().find("+materials"), std::string::npos);
  const AgainstReference d = step_against_reference(fast, ref);
  const ParticleView v = fast.particles();
  for (const ReferenceEngine::Particle& q : ref.particles()) {
    EXPECT_EQ(v.material(fast.index_of(q.id)), q.material);
    EXPECT_EQ(v.mass(fast.index_of(q.id)), q.mass);
  }
  EXPECT_GT(d.pair_contacts, 10000u);
  EXPECT_GT(fast.neighbour_rebuild_count(), 1u);
  EXPECT_LT(d.worst_x, 1e-9);
  EXPECT_LT(d.worst_v, 1e-6);
  // the checkpoint carries the materials: a restored engine continues bitwise as the original
  std::stringstream saved;
  fast.save(saved);
  Engine back(c, init);
  back.load(saved);
  fast.step(100);
  back.step(100);
  EXPECT_EQ(snapshot(fast), snapshot(back));
}

TEST(Engine, SeveralMaterialsNeedTheirPairsAndPerBallMasses) {
  EngineConfig c = drum_config();
  Material soft = c.particle_material;
  soft.youngs_modulus_pa *= 0.5;
  c.extra_particle_materials = {soft};
  const std::vector<ParticleInit> one = {{{0.0, -0.2, 0.02}, {}, {}, 0.0, 1}};
  auto message = [&](const EngineConfig& cfg, const std::vector<ParticleInit>& p) {
    try {
      Engine e(cfg, p);
    } catch (const std::invalid_argument& err) {
      return std::string(err.what());
    }
    return std::string();
  };
  EXPECT_NE(message(c, one).find("polydisperse = true"), std::string::npos);  // per-ball masses
  c.polydisperse = true;
  EXPECT_NE(message(c, one).find("pair_contacts: no entry for particle materials 0 and 1"), std::string::npos);
  c.pair_contacts = {{0, 1, 0.9, 0.3, 0.0, {}}};
  EXPECT_EQ(message(c, one), "");
  std::vector<ParticleInit> bad = one;
  bad[0].material = 2;
  EXPECT_NE(message(c, bad).find("has material 2"), std::string::npos);
  c.pair_contacts.push_back({1, 0, 0.5, 0.3, 0.0, {}});
  EXPECT_NE(message(c, one).find("already has an entry"), std::string::npos);
  EngineConfig mono = drum_config();
  EXPECT_NE(message(mono, one).find("has material 1"), std::string::npos);  // one material: index 0 only
  // no extra materials: the one-material variant, whatever the rest (drum scenes pay nothing)
  std::vector<ParticleInit> zero = one;
  zero[0].material = 0;
  EXPECT_FALSE(Engine(mono, zero).features().materials);
}

TEST(Engine, EachVariantEqualsFullModelWhereItsTermIsZero) {
  // With the left-out term's coefficient zero the full model adds exact zeros (mu_r = 0: torque -= 0;
  // e = 1: beta = 0, gamma = 0; mu = 0: F_t scaled by 0), so the states must be bitwise equal.
  const Features full{true, true, true, false, false, false};
  auto run = [](EngineConfig c, std::optional<Features> f) {
    c.force_features = f;
    Engine e(c, drum_lattice(c, 500, 4));
    e.step(300);
    std::vector<double> out;
    const ParticleView v = e.particles();
    for (std::size_t k = 0; k < v.size(); ++k)
      for (double q : {v.x[k], v.y[k], v.z[k], v.vx[k], v.vy[k], v.vz[k], v.wx[k], v.wy[k], v.wz[k]}) out.push_back(q);
    return std::make_pair(out, e.features());
  };
  struct Case { const char* name; EngineConfig config; Features expect; };
  std::vector<Case> cases;
  {
    EngineConfig c = drum_config(3.0);
    c.particle_material.rolling_friction = c.wall_material.rolling_friction = 0.0;
    cases.push_back({"rolling", c, {false, true, true, false, false, false}});
  }
  {
    EngineConfig c = drum_config(3.0);
    c.particle_material.friction = c.wall_material.friction = 0.0;
    cases.push_back({"tangential", c, {true, false, true, false, false, false}});
  }
  {
    EngineConfig c = drum_config(3.0);
    c.particle_material.restitution = c.wall_material.restitution = 1.0;
    cases.push_back({"damping", c, {true, true, false, false, false, false}});
  }
  for (const Case& k : cases) {
    const auto minimal = run(k.config, std::nullopt);
    const auto complete = run(k.config, full);
    EXPECT_EQ(minimal.second, k.expect) << k.name;
    EXPECT_EQ(complete.second, full) << k.name;
    EXPECT_TRUE(minimal.first == complete.first) << k.name;
  }
  // events on/off and polydisperse with equal radii leave the physics bitwise unchanged
  {
    EngineConfig c = drum_config(3.0);
    const auto base = run(c, std::nullopt);
    c.record_wall_events = true;
    EXPECT_TRUE(run(c, std::nullopt).first == base.first) << "events";
    c.record_wall_events = false;
    c.polydisperse = true;
    EXPECT_TRUE(run(c, std::nullopt).first == base.first) << "polydisperse";
    // one lifter at the top of the shell, not reaching the bed within 300 steps at 3 rad/s (0.005 rad)
    c.polydisperse = false;
    c.cylinder->lifters = {1, 0.02, 0.01, 0.5 * std::numbers::pi};
    const auto with_lifters = run(c, std::nullopt);
    EXPECT_TRUE(with_lifters.second.lifters);
    EXPECT_TRUE(with_lifters.first == base.first) << "lifters";
  }
}

TEST(Engine, BitwiseIdenticalForOneTwoAndFourThreads) {
  const EngineConfig c = busy_drum_config();
  const auto init = drum_lattice(c, 1200, 3);
  std::vector<std::string> states;
  std::vector<std::size_t> onsets;
  // In an arena of that many slots, so 4 gives a step team of 4 (kernels/src/step_team.hpp) even on a
  // 2-core machine: more team members than cores, whose chunks the running threads take over when the OS
  // deschedules their owners.
  for (int threads : {1, 2, 4}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(threads);
    arena.execute([&] {
      Engine e(c, init);
      std::size_t n = 0;
      for (int k = 0; k < 30; ++k) {
        e.step(10);
        n += e.wall_contact_onsets().size();
      }
      states.push_back(snapshot(e));
      onsets.push_back(n);
    });
  }
  EXPECT_GT(onsets[0], 0u);
  EXPECT_TRUE(states[0] == states[1]);
  EXPECT_TRUE(states[0] == states[2]);
  EXPECT_EQ(onsets[0], onsets[1]);
  EXPECT_EQ(onsets[0], onsets[2]);
}

// The first step of every step(n) call opens with the team's prologue (each thread kicks and drifts its own
// slabs, then the rebuild test); later steps kick and drift inside the particle pass. Cutting a run into
// calls of 1, 7 or 23 steps (so prologues meet due rebuilds) must give bitwise the trajectory of one call,
// on one, two and four threads.
TEST(Engine, StepCallSizesDoNotChangeTheTrajectory) {
  EngineConfig c = busy_drum_config();
  c.skin_m = 3e-4;  // with random speeds up to 0.5 m/s, a rebuild every few tens of steps
  const auto init = drum_lattice(c, 800, 5, 0.5);
  // 4 on this 2-core machine: team members whose owners are descheduled, whose runs (batches and the items
  // after them) the running threads take over
  for (int threads : {1, 2, 4}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(threads);
    arena.execute([&] {
      Engine straight(c, init);
      straight.step(230);
      EXPECT_GT(straight.neighbour_rebuild_count(), 2u) << "the run must cross rebuilds";
      for (StepCount chunk : {1, 7, 23}) {
        Engine cut(c, init);
        for (StepCount done = 0; done < 230; done += chunk) cut.step(std::min<StepCount>(chunk, 230 - done));
        EXPECT_EQ(cut.step_count(), straight.step_count());
        EXPECT_EQ(cut.neighbour_rebuild_count(), straight.neighbour_rebuild_count()) << "chunk " << chunk;
        EXPECT_TRUE(snapshot(cut) == snapshot(straight)) << threads << " threads, calls of " << chunk << " steps";
      }
    });
  }
}

// The pass times are sampled on one step in eight and scaled by 8 (PhaseTimes): the sampled steps must be
// exactly one in eight whatever the call sizes and rebuilds cut the run into. Sampling the stretch's own 8th,
// 16th, ... steps sampled 2 of every 20 steps when a benchmark stepped 20 at a time, so its per-contact and
// per-particle times read 20 % low.
TEST(Engine, PhaseTimesSampleOneStepInEight) {
  EngineConfig c = busy_drum_config();
  c.skin_m = 3e-4;  // rebuilds every few tens of steps: stretches of every length
  const auto init = drum_lattice(c, 400, 5, 0.5);
  for (int threads : {1, 2}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(threads);
    arena.execute([&] {
      for (StepCount chunk : {1, 7, 20, 23}) {
        Engine e(c, init);
        for (StepCount done = 0; done < 184; done += chunk) e.step(std::min<StepCount>(chunk, 184 - done));
        const PhaseTimes& t = e.phase_times();
        EXPECT_EQ(t.steps, 184u);
        EXPECT_GT(t.rebuilds, 1u) << "the run must cross rebuilds";
        EXPECT_EQ(t.sampled_steps, 184u / 8) << threads << " threads, calls of " << chunk << " steps";
        EXPECT_GT(t.pairs_s, 0.0);
        // every sampled step runs each slab's item once; the per-item times add up to the sampled totals
        ASSERT_FALSE(t.item_times.empty());
        std::uint64_t runs = 0, taken = 0;
        double pair_s = 0.0;
        int owners = 0;
        for (const ItemTimes& it : t.item_times) {
          runs += it.runs;
          taken += it.taken;
          pair_s += it.pair_s;
          owners = std::max(owners, it.owner + 1);
        }
        EXPECT_EQ(runs, t.sampled_steps * t.item_times.size());
        EXPECT_NEAR(pair_s * 8, t.pairs_s, 1e-9 * t.pairs_s);
        EXPECT_EQ(owners, threads) << "each thread owns a run of slabs";
        if (threads == 1) {
          EXPECT_EQ(taken, 0u);
        }
      }
    });
  }
}

// The step team cuts the slabs into one contiguous run per thread, and every run but the first starts at a slab
// of colour 0 (kernels/src/step_team.hpp, cut_team_runs): that slab's item waits for no other, so a thread's
// first item needs nothing of its left neighbour's step, and the neighbour's last item, which waits for it,
// comes at the end of that neighbour's walk. The cut by work alone starts runs at odd slabs as often as at
// even ones; then both threads wrote the boundary slab's lines at the start of every step. The drum's slab
// axis is across it (not periodic): two colours, colour 0 = even slabs. Bed sizes from 300 to 1100 balls move
// the balance point across several slabs.
TEST(Engine, TeamRunsStartAtSlabsOfColourZero) {
  const EngineConfig c = busy_drum_config();
  for (int threads : {2, 3}) {
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
    tbb::task_arena arena(threads);
    arena.execute([&] {
      for (std::size_t n : {300u, 500u, 700u, 900u, 1100u}) {
        Engine e(c, drum_lattice(c, n, 2));
        e.step(1);  // the cut records every slab's owner
        const std::vector<ItemTimes>& items = e.phase_times().item_times;
        ASSERT_GE(items.size(), static_cast<std::size_t>(2 * threads)) << n << " balls";
        std::vector<int> first(static_cast<std::size_t>(threads), -1);
        for (std::size_t slab = 0; slab < items.size(); ++slab) {
          const int r = items[slab].owner;
          ASSERT_TRUE(r >= 0 && r < threads);
          if (slab > 0) {
            ASSERT_GE(r, items[slab - 1].owner) << "runs are contiguous, in thread order";
          }
          if (first[r] < 0) first[r] = static_cast<int>(slab);
        }
        for (int r = 1; r < threads; ++r) {
          EXPECT_GT(first[r], 0) << n << " balls, " << threads << " threads: thread " << r << " owns a run";
          EXPECT_EQ(first[r] % 2, 0) << n << " balls, " << threads << " threads: thread " << r << "'s run starts at slab "
                                     << first[r];
        }
      }
    });
  }
}

TEST(Engine, CheckpointContinuationIsBitwiseIdentical) {
  const EngineConfig c = busy_drum_config();
  const auto init = drum_lattice(c, 800, 8);
  Engine straight(c, init);
  straight.step(300);
  Engine first(c, init);
  first.step(150);
  std::stringstream file;
  first.save(file);
  Engine resumed(c);
  resumed.load(file);
  EXPECT_EQ(resumed.step_count(), 150u);
  EXPECT_EQ(resumed.cylinder_angle_rad(), first.cylinder_angle_rad());
  resumed.step(150);
  EXPECT_TRUE(snapshot(resumed) == snapshot(straight));
  EXPECT_EQ(resumed.time_s(), straight.time_s());
  // a checkpoint of another config is refused
  EngineConfig other = c;
  other.dt_s = 4e-6;
  Engine wrong(other);
  std::stringstream again(snapshot(straight));
  EXPECT_THROW(wrong.load(again), std::runtime_error);
}

TEST(Engine, RefusesTooLargeTimeStepWithLimitAndSuggestion) {
  EngineConfig c = drum_config();
  c.dt_s = 1e-5;  // 0.40 T_R
  try {
    Engine e(c);
    FAIL() << "dt accepted";
  } catch (const std::invalid_argument& err) {
    const std::string what = err.what();
    EXPECT_NE(what.find("Rayleigh time"), std::string::npos) << what;
    EXPECT_NE(what.find("6.22"), std::string::npos) << what;  // limit 0.25 T_R = 6.225e-6 s
    EXPECT_NE(what.find("4.98"), std::string::npos) << what;  // suggestion 0.2 T_R = 4.98e-6 s
  }
  c.dt_s = 5e-6;
  c.max_impact_speed_m_s = 100.0;  // pair t_c(100 m/s) ~ 40 us = 8 steps < 10
  try {
    Engine e(c);
    FAIL() << "dt accepted";
  } catch (const std::invalid_argument& err) {
    EXPECT_NE(std::string(err.what()).find("min_steps_per_contact"), std::string::npos) << err.what();
  }
  c.max_impact_speed_m_s = 5.0;
  EXPECT_NO_THROW(Engine e(c));
}

TEST(Engine, GuardsFireWithStepParticleAndQuantity) {
  EngineConfig c = drum_config();
  // deep overlap: delta/R = 0.2 > 0.05
  std::vector<ParticleInit> overlap = {{{0.0, -0.25, 0.02}, {}, {}, 0.0}, {{0.0, -0.25 + 1.6 * c.particle_radius_m, 0.02}, {}, {}, 0.0}};
  try {
    Engine e(c, overlap);
    e.step(5);
    FAIL() << "no guard";
  } catch (const NumericalError& err) {
    EXPECT_NE(std::string(err.what()).find("overlap ratio"), std::string::npos) << err.what();
    EXPECT_NE(std::string(err.what()).find("reduce dt_s"), std::string::npos) << err.what();
  }
  // escaped: a ball fired through the shell at 2000 m/s
  std::vector<ParticleInit> fast = {{{0.0, -0.29, 0.02}, {0.0, -2000.0, 0.0}, {}, 0.0}};
  try {
    Engine e(c, fast);
    e.step(50);
    FAIL() << "no guard";
  } catch (const NumericalError& err) {
    EXPECT_EQ(err.particle, 0u);
    EXPECT_GT(err.step, 0u);
    EXPECT_FALSE(err.quantity.empty());
  }
  // non-finite state: two coincident balls give an undefined contact normal (0/0)
  std::vector<ParticleInit> inf = {{{0.0, -0.1, 0.02}, {}, {}, 0.0}, {{0.0, -0.1, 0.02}, {}, {}, 0.0}};
  try {
    Engine e(c, inf);
    e.step(2);
    FAIL() << "no guard";
  } catch (const NumericalError& err) {
    EXPECT_NE(err.quantity.find("NaN or Inf"), std::string::npos) << err.what();
  }
}

TEST(Engine, AddAndRemoveParticlesKeepIdsAndHistories) {
  EngineConfig c = drum_config(2.0);
  auto init = drum_lattice(c, 400, 6);
  std::vector<ParticleInit> first(init.begin(), init.begin() + 200), second(init.begin() + 200, init.end());
  Engine e(c, first);
  e.step(100);
  const auto ids = e.add_particles(second);
  ASSERT_EQ(ids.size(), 200u);
  EXPECT_EQ(ids.front(), 200u);
  e.step(200);
  EXPECT_EQ(e.particles().size(), 400u);
  // find a pair in contact with a non-zero spring, remove an unrelated particle, the spring is unchanged
  const auto pairs = e.neighbour_pairs();
  std::pair<ParticleId, ParticleId> held{0, 0};
  Vec3 h;
  for (const auto& pr : pairs)
    if (norm(e.pair_tangential_history(pr.first, pr.second)) > 0.0) { held = pr; h = e.pair_tangential_history(pr.first, pr.second); break; }
  ASSERT_GT(norm(h), 0.0);
  const ParticleId victim = held.first == 399 || held.second == 399 ? 398 : 399;
  e.remove_particles(std::vector<ParticleId>{victim});
  e.step(0);
  EXPECT_EQ(e.index_of(victim), kInvalidIndex);
  EXPECT_EQ(e.particles().size(), 399u);
  EXPECT_EQ(e.pair_tangential_history(held.first, held.second), h);
  for (std::size_t k = 0; k < e.particles().size(); ++k) EXPECT_EQ(e.index_of(e.particles().id[k]), k);
  EXPECT_THROW(e.remove_particles(std::vector<ParticleId>{victim}), std::invalid_argument);
  e.step(10);
}
