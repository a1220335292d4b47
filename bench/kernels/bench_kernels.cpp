// Kernels micro-benchmarks on settled drum beds (paper Table 2 / LIGGGHTS anchor scene).
//
//   build-*/bench/kernels/kernels_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Every benchmark reports particle_steps_per_s (rate). BM_FullStep also splits the step into its parts:
// ns_per_pair_contact (thread time in the pair kernel / contacts evaluated), ns_per_particle_pass (thread
// time in walls + gravity + integration per particle), us_per_rebuild, and the memory bytes_per_particle;
// where a step's wall time goes on several threads: us_stepping_per_step (wall), us_item_waits_per_step and
// us_step_waits_per_step (thread time spinning for an item of lower colour / for the next step),
// us_serial_per_step and items_taken_fraction (items run by a thread that did not own them). The pair and
// particle times and the waits are sampled on the steps numbered a multiple of 8 (PhaseTimes). BM_CoreToCoreRoundTrip
// times a cache line's round trip between two threads' cores, BM_SlabHandoff a boundary slab's state handed
// between them and back, BM_PrefetchOverrun what one core's streams ending at the boundary cost the lines past
// it that only the other core uses, BM_TwoThreadItems where the 2-thread items lose
// time against 1 thread, item by item (bench/kernels/two_threads.sh runs both beside BM_FullStep). BM_Size
// (cost against size, up to 1e6 balls) builds its beds first, which takes minutes: filter it out unless wanted.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <utility>
#include <string>
#include <thread>
#include <vector>

#include <tbb/global_control.h>

#include "millsound/kernels/engine.hpp"
#include "millsound/kernels/laws.hpp"
#include "millsound/kernels/reference.hpp"
#include "scenes.hpp"  // tests/kernels: the anchor drum and its lattice

using namespace millsound::kernels;

namespace {

constexpr double kOmega45Rpm = 45.0 * 2.0 * 3.141592653589793 / 60.0;  // 4.712 rad/s
constexpr double kDiameter = 12.7e-3;

/// The anchor drum of the kernels tests (tests/kernels/scenes.hpp): D = 635 mm, dt 5e-6 s, skin 2 mm, steel
/// E = 1.5e10, nu = 0.27, e = 0.9, mu = 0.3, mu_r = 1e-6 (wall the same material); periodic axial length
/// 4 d for <= 5000 balls, 12 d above.
EngineConfig anchor_config(std::size_t n) {
  EngineConfig c = test::drum_config();
  c.domain.hi.z = (n > 5000 ? 12.0 : 4.0) * kDiameter;
  return c;
}

/// Ring lattice in the lower drum, lowest points first (spacing 1.0005 d), random velocities up to
/// 0.5 m/s so the metastable lattice collapses into a random dense bed.
std::vector<ParticleInit> lattice(const EngineConfig& c, std::size_t n) { return test::drum_lattice(c, n, 1, 0.5); }

/// Particle states of an engine (histories are rebuilt by whoever starts from them).
std::vector<ParticleInit> states_of(const Engine& e) {
  std::vector<ParticleInit> bed;
  const ParticleView v = e.particles();
  for (std::size_t i = 0; i < v.size(); ++i)
    bed.push_back({v.position(static_cast<ParticleIndex>(i)), v.velocity(static_cast<ParticleIndex>(i)),
                   v.angular_velocity(static_cast<ParticleIndex>(i)), 0.0});
  return bed;
}

/// Settled, rotating bed of n balls, built once per size: 0.15 s settling in the still drum, then 0.1 s at
/// 45 rpm. Stored as particle states (histories are rebuilt by each benchmark's warm-up).
const std::vector<ParticleInit>& settled_bed(std::size_t n) {
  static std::mutex mutex;
  static std::map<std::size_t, std::vector<ParticleInit>> cache;
  std::lock_guard lock(mutex);
  auto it = cache.find(n);
  if (it != cache.end()) return it->second;
  EngineConfig c = anchor_config(n);
  Engine e(c, lattice(c, n));
  e.step(30000);
  e.set_cylinder_angular_velocity(kOmega45Rpm);
  e.step(20000);
  return cache.emplace(n, states_of(e)).first->second;
}

/// Engine on the settled bed, rotating at 45 rpm, after a 400-step warm-up (springs, list, caches).
std::unique_ptr<Engine> rotating_engine(EngineConfig c, std::size_t n) {
  c.cylinder->angular_velocity_rad_s = kOmega45Rpm;
  auto e = std::make_unique<Engine>(c, settled_bed(n));
  e->step(400);
  e->reset_phase_times();
  return e;
}

void run_and_count(benchmark::State& state, Engine& e, StepCount steps_per_iteration) {
  for (auto _ : state) e.step(steps_per_iteration);
  const double particle_steps = static_cast<double>(state.iterations() * steps_per_iteration) * e.particles().size();
  state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
  state.SetItemsProcessed(static_cast<std::int64_t>(particle_steps));
}

void add_phase_counters(benchmark::State& state, const Engine& e) {
  const PhaseTimes& t = e.phase_times();
  const double n = static_cast<double>(e.particles().size());
  if (t.pair_contacts) state.counters["ns_per_pair_contact"] = 1e9 * t.pairs_s / t.pair_contacts;
  if (t.steps) state.counters["ns_per_particle_pass"] = 1e9 * t.particles_s / (t.steps * n);
  if (t.rebuilds) state.counters["us_per_rebuild"] = 1e6 * t.rebuild_s / t.rebuilds;
  if (t.steps) {  // where a step's wall time goes: stepping (all threads' passes and waits) and the team's waits
    const double steps = static_cast<double>(t.steps);
    state.counters["us_stepping_per_step"] = 1e6 * t.stepping_s / steps;
    state.counters["us_item_waits_per_step"] = 1e6 * t.item_waits_s / steps;   // thread time
    state.counters["us_step_waits_per_step"] = 1e6 * t.step_waits_s / steps;   // thread time
    state.counters["us_serial_per_step"] = 1e6 * t.serial_s / steps;
    state.counters["us_team_per_step"] = 1e6 * t.team_s / steps;  // thread time: claims, marks, leftover scans, reports
    if (t.items) state.counters["items_taken_fraction"] = static_cast<double>(t.items_taken) / t.items;
  }
  if (t.steps) state.counters["steps_per_rebuild"] = static_cast<double>(t.steps) / std::max<std::uint64_t>(t.rebuilds, 1);
  if (t.steps) state.counters["pair_contacts_per_particle"] = t.pair_contacts / (t.steps * n);
  if (t.steps) state.counters["wall_contacts_per_particle"] = t.wall_contacts / (t.steps * n);
  state.counters["bytes_per_particle"] = e.bytes_per_particle();
  state.counters["list_pairs_per_particle"] = e.neighbour_pair_count() / n;
}

/// Full step (all phases) on 1k / 3150 / 10k settled beds, 1 and 2 threads. Args: particles, threads.
void BM_FullStep(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  settled_bed(n);  // build outside the thread limit
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
  auto e = rotating_engine(anchor_config(n), n);
  run_and_count(state, *e, 20);
  add_phase_counters(state, *e);
}
BENCHMARK(BM_FullStep)->ArgsProduct({{1000, 3150, 10000}, {1, 2}})->ArgNames({"particles", "threads"})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

/// The anchor bed (3150 balls) stepped in calls of 20, 200 or 2000 steps: what a step(n) call adds per step
/// (each call opens a stretch with its prologue and ends with the monitors' sums in slab order), on 1 and 2
/// threads; BM_FullStep uses calls of 20, the drum runs calls of one monitor interval. Args: threads, steps.
void BM_StepCallSize(benchmark::State& state) {
  settled_bed(3150);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  auto e = rotating_engine(anchor_config(3150), 3150);
  const StepCount steps = static_cast<StepCount>(state.range(1));
  run_and_count(state, *e, steps);
  state.counters["us_per_step"] = benchmark::Counter(static_cast<double>(state.iterations() * steps),
                                                     benchmark::Counter::kIsRate | benchmark::Counter::kInvert,
                                                     benchmark::Counter::kIs1000);
}
BENCHMARK(BM_StepCallSize)->ArgsProduct({{1, 2}, {20, 200, 2000}})->ArgNames({"threads", "steps"})
    ->Unit(benchmark::kMillisecond)->UseRealTime();

/// Wall-event recording on vs off on the anchor scene (3150 balls, 2 threads). Arg: 0 off, 1 on.
void BM_AnchorWallEvents(benchmark::State& state) {
  settled_bed(3150);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  EngineConfig c = anchor_config(3150);
  c.record_wall_events = state.range(0) != 0;
  auto e = rotating_engine(c, 3150);
  std::size_t onsets = 0;
  for (auto _ : state) {
    e->step(20);
    onsets += e->wall_contact_onsets().size();
  }
  const double particle_steps = static_cast<double>(state.iterations() * 20) * 3150.0;
  state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
  state.counters["onsets_per_step"] = static_cast<double>(onsets) / (state.iterations() * 20);
  state.counters["bytes_per_particle"] = e->bytes_per_particle();
  state.SetLabel(c.record_wall_events ? "events on" : "events off");
}
BENCHMARK(BM_AnchorWallEvents)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Each compile-time variant vs the full model on the anchor scene with the left-out term's coefficient
/// zero. Args: term (0 rolling, 1 tangential, 2 damping), 0 minimal variant / 1 forced full model.
void BM_Variant(benchmark::State& state) {
  settled_bed(3150);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
  EngineConfig c = anchor_config(3150);
  const char* term = "";
  switch (state.range(0)) {
    case 0: c.particle_material.rolling_friction = c.wall_material.rolling_friction = 0.0; term = "rolling"; break;
    case 1: c.particle_material.friction = c.wall_material.friction = 0.0; term = "tangential"; break;
    default: c.particle_material.restitution = c.wall_material.restitution = 1.0; term = "damping"; break;
  }
  if (state.range(1)) c.force_features = Features{true, true, true, false, false, false};
  auto e = rotating_engine(c, 3150);
  run_and_count(state, *e, 20);
  state.SetLabel(std::string(term) + " = 0, " + e->variant_name());
}
BENCHMARK(BM_Variant)->ArgsProduct({{0, 1, 2}, {0, 1}})->ArgNames({"term", "full"})->Unit(benchmark::kMillisecond)->UseRealTime();

/// Fast kernels vs the O(N^2) reference on a 300-ball settled bed, 1 thread. Arg: 0 fast, 1 reference.
void BM_FastVsReference(benchmark::State& state) {
  settled_bed(300);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
  EngineConfig c = anchor_config(300);
  c.cylinder->angular_velocity_rad_s = kOmega45Rpm;
  if (state.range(0) == 0) {
    auto e = rotating_engine(c, 300);
    run_and_count(state, *e, 20);
    state.SetLabel("fast");
  } else {
    ReferenceEngine ref(c, settled_bed(300));
    for (auto _ : state) ref.step(20);
    const double particle_steps = static_cast<double>(state.iterations() * 20) * 300.0;
    state.counters["particle_steps_per_s"] = benchmark::Counter(particle_steps, benchmark::Counter::kIsRate);
    state.SetLabel("reference");
  }
}
BENCHMARK(BM_FastVsReference)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond)->UseRealTime();

/// Neighbour rebuild alone: the settled 3150 bed with a skin so small that every step rebuilds, minus the
/// same run with the usual skin, is what counters us_per_rebuild isolates; here the rebuild-every-step
/// rate is reported for the record. Arg: threads.
void BM_RebuildEveryStep(benchmark::State& state) {
  settled_bed(3150);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  EngineConfig c = anchor_config(3150);
  c.skin_m = 1e-9;
  auto e = rotating_engine(c, 3150);
  run_and_count(state, *e, 20);
  add_phase_counters(state, *e);
}
BENCHMARK(BM_RebuildEveryStep)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

/// Integration without walls: the settled 3150 bed's particles in a periodic box, no walls, no gravity;
/// ns_per_particle_pass here is the integrator alone, BM_FullStep's minus this is the wall kernel.
void BM_IntegrationNoWalls(benchmark::State& state) {
  settled_bed(3150);
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(0)));
  EngineConfig c = anchor_config(3150);
  c.cylinder.reset();
  c.gravity_m_s2 = {0.0, 0.0, 0.0};
  c.domain.periodic = {true, true, true};
  auto e = std::make_unique<Engine>(c, settled_bed(3150));
  e->step(100);
  e->reset_phase_times();
  run_and_count(state, *e, 20);
  add_phase_counters(state, *e);
}
BENCHMARK(BM_IntegrationNoWalls)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMillisecond)->UseRealTime();

/// The size-scaling scenes. Kind 0, the paper's drum made longer along its periodic axis: the settled rotating
/// 3150-ball anchor bed (L = 4 d) repeated `tiles` times along z, each copy's velocities perturbed by up to
/// 1 mm/s so the copies part; 1000 balls is the 1000-ball bed in the 4 d drum (FL ~0.13, the shortest
/// periodic length the cell list allows, 2 x cutoff, holds fewer than 3150 balls only at a lower fill).
/// Kind 1, an industrial-size drum: D = 2.0 m, periodic L = 1.6 m, ~1e6 balls (FL ~0.35) poured as the
/// ring lattice, 0.02 s of collapse in the still drum, then 0.01 s at 25.4 rpm (85 % of critical speed, as
/// 45 rpm is in the paper's drum) before measuring: a dense, moving bed, not a settled steady state (that would
/// take ~30 min to make here); its contacts per particle are reported beside its rate.
struct SizeScene {
  EngineConfig config;
  std::vector<ParticleInit> bed;
};
const SizeScene& size_scene(int kind, std::size_t n) {
  static std::mutex mutex;
  static std::map<std::pair<int, std::size_t>, SizeScene> cache;
  std::lock_guard lock(mutex);
  auto it = cache.find({kind, n});
  if (it != cache.end()) return it->second;
  SizeScene scene;
  if (kind == 0) {
    if (n <= 1000) {
      scene.config = anchor_config(n);
      scene.bed = settled_bed(n);
    } else {
      const std::size_t tiles = std::max<std::size_t>(1, (n + 1575) / 3150);
      scene.config = anchor_config(3150);
      const double length = scene.config.domain.hi.z - scene.config.domain.lo.z;
      scene.config.domain.hi.z = scene.config.domain.lo.z + static_cast<double>(tiles) * length;
      std::mt19937 rng(7);
      std::uniform_real_distribution<double> jitter(-1e-3, 1e-3);
      for (std::size_t t = 0; t < tiles; ++t)
        for (ParticleInit q : settled_bed(3150)) {
          q.position_m.z += static_cast<double>(t) * length;
          q.velocity_m_s = q.velocity_m_s + Vec3{jitter(rng), jitter(rng), jitter(rng)};
          scene.bed.push_back(q);
        }
    }
    scene.config.cylinder->angular_velocity_rad_s = kOmega45Rpm;
  } else {
    EngineConfig c = test::drum_config();
    c.cylinder->radius_m = 1.0;
    c.domain.lo = {-1.02, -1.02, 0.0};
    c.domain.hi = {1.02, 1.02, 1.6};
    Engine e(c, test::drum_lattice(c, n, 1, 0.5));
    e.step(4000);
    const double omega = 0.85 * 42.3 / std::sqrt(2.0) * 2.0 * 3.141592653589793 / 60.0;  // 85 % of critical
    e.set_cylinder_angular_velocity(omega);
    e.step(2000);
    c.cylinder->angular_velocity_rad_s = omega;
    scene.config = c;
    scene.bed = states_of(e);
  }
  return cache.emplace(std::make_pair(kind, n), std::move(scene)).first->second;
}

/// Cost against size: particle-steps/s and bytes per ball of the two size-scaling scenes on 1 and 2 threads.
/// Every size runs the same window, 300 steps after a 100-step warm-up from the same bed state (through two
/// neighbour rebuilds, every ~150 steps), so the work per particle-step is the same at every size of a kind
/// (the bed just after its restart changes its contacts over thousands of steps; a window scaled with 1/N
/// compared different beds). seconds_per_particle_step is wall time; on a loaded machine compare the 1-thread
/// rows' CPU time per particle-step as well. Args: particles (1e3 .. 1e6), threads, kind (0 long paper drum,
/// 1 industrial drum).
///   kernels_bench --benchmark_filter=BM_Size --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
void BM_Size(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  const int kind = static_cast<int>(state.range(2));
  const SizeScene& scene = size_scene(kind, n);  // built outside the thread limit
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, static_cast<std::size_t>(state.range(1)));
  Engine e(scene.config, scene.bed);
  e.step(100);
  e.reset_phase_times();
  constexpr StepCount steps = 300;
  run_and_count(state, e, steps);
  add_phase_counters(state, e);
  state.counters["particles"] = static_cast<double>(scene.bed.size());
  state.counters["seconds_per_particle_step"] = benchmark::Counter(
      static_cast<double>(state.iterations() * steps) * static_cast<double>(scene.bed.size()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert, benchmark::Counter::kIs1000);
  state.SetLabel(kind == 0 ? "long paper drum" : "industrial drum D = 2 m");
}
BENCHMARK(BM_Size)->ArgsProduct({{1000, 10000, 100000, 1000000}, {1, 2}, {0}})
    ->Args({1000000, 1, 1})->Args({1000000, 2, 1})->ArgNames({"particles", "threads", "kind"})
    ->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime()->Iterations(1);

/// Each benchmark iteration runs `mine` on the benchmark's thread, hands a token (one atomic counter) to a
/// partner thread, which runs `theirs` and hands it back: two line transfers between the cores the OS runs
/// the two threads on, plus whatever lines the two bodies share.
template <class Mine, class Theirs>
void ping_pong(benchmark::State& state, Mine mine, Theirs theirs) {
  alignas(64) std::atomic<std::uint64_t> ball{0};
  std::atomic<bool> stop{false};
  std::thread partner([&] {
    for (std::uint64_t expect = 1; !stop.load(std::memory_order_relaxed);)
      if (ball.load(std::memory_order_acquire) == expect) {
        theirs();
        ball.store(expect + 1, std::memory_order_release);
        expect += 2;
      }
  });
  std::uint64_t next = 0;
  for (auto _ : state) {
    mine();
    ball.store(next + 1, std::memory_order_release);
    while (ball.load(std::memory_order_acquire) != next + 2) {
    }
    next += 2;
  }
  stop.store(true);
  partner.join();
}

/// Core-to-core cache-line round trip: two threads hand one atomic counter back and forth (each waits for
/// the other's increment), so one iteration (the time column, ns) is two line transfers between the cores the
/// OS runs them on.
/// The team's cost on two threads is mostly such transfers (the slabs at the runs' boundary, the items'
/// flags, the per-slab sums the serial part reads), so run this beside BM_FullStep: on this VM the same
/// binary gave two threads 1.5x and 1.9x one thread, with the host placing the two vCPUs far apart or near.
void BM_CoreToCoreRoundTrip(benchmark::State& state) {
  ping_pong(state, [] {}, [] {});
}
BENCHMARK(BM_CoreToCoreRoundTrip)->Unit(benchmark::kNanosecond)->UseRealTime();  // time = one round trip

/// A slab's state as a step reads and writes it, 15 arrays of doubles (x, v, w, F, T), `length` long
/// (BM_SlabHandoff, BM_PrefetchOverrun).
std::vector<std::vector<double>> step_state_arrays(std::size_t length) {
  return std::vector<std::vector<double>>(15, std::vector<double>(length, 1.0));
}

/// What the slab on the two runs' boundary costs to hand between the cores, at least: the state of `balls`
/// balls in 15 arrays of doubles (x, v, w, F, T: what a step reads and writes of a slab), read-modified-written
/// by one thread, handed to the other, which does the same, and handed back (two handoffs an iteration, as in
/// a step: to the right run as its step begins, back as the left one's ends); with threads:1 one thread makes
/// both passes, so the difference is what moving the lines costs. The anchor bed's slabs near the middle of
/// the drum hold ~100 balls (the 3150-ball bed after 200 steps at 45 rpm: 91–106 in slabs 20–30 of 44).
/// two_threads.sh prints it beside BM_TwoThreadItems' boundary excess.
void BM_SlabHandoff(benchmark::State& state) {
  const std::size_t balls = static_cast<std::size_t>(state.range(0));
  std::vector<std::vector<double>> arrays = step_state_arrays(balls);
  auto pass = [&] {
    for (std::vector<double>& a : arrays)
      for (double& v : a) v += 1.0;
    benchmark::ClobberMemory();
  };
  if (state.range(1) == 2) {
    ping_pong(state, pass, pass);
  } else {
    for (auto _ : state) {
      pass();
      pass();
    }
  }
  state.counters["lines"] = static_cast<double>(arrays.size() * ((balls * sizeof(double) + 63) / 64));
}
BENCHMARK(BM_SlabHandoff)->ArgsProduct({{100}, {1, 2}})->ArgNames({"balls", "threads"})
    ->Unit(benchmark::kMicrosecond)->UseRealTime();  // time = the two passes (and, on 2 threads, two handoffs)

/// What a core's hardware prefetcher costs the other core at the runs' boundary: one thread read-modify-writes
/// 1200 elements (12 slabs of 100 balls) of 15 arrays of doubles in ascending order, ending `gap_lines` lines
/// of each array before the boundary, hands over, and the partner read-modify-writes the 300 elements (3 slabs)
/// right after the boundary, which the first thread never touches; us_partner_pass is the partner's pass
/// (mean). With gap_lines:0 the first thread's streams run past their end into the partner's lines, which
/// then come back one upgrade at a time; 4, 8 and 16 lines show how far the prefetcher runs ahead, 64 lines
/// (512 doubles) is more than it does. In
/// the engine the left run's last item streams through the boundary slab's arrays up to their end, so the
/// right run's next slabs lose their lines the same way (a far-placed pair of vCPUs, 3150 balls, an
/// experiment build touching the right run's second and third slabs as its step begins: 2.9 us a step, which
/// those items then no longer lose).
void BM_PrefetchOverrun(benchmark::State& state) {
  constexpr std::size_t kBoundary = 2048, kMine = 1200, kTheirs = 300, kLength = 4096;
  const std::size_t gap = static_cast<std::size_t>(state.range(0)) * 8;  // doubles
  std::vector<std::vector<double>> arrays = step_state_arrays(kLength);
  auto pass = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i)
      for (std::vector<double>& a : arrays) a[i] += 1.0;
    benchmark::ClobberMemory();
  };
  double theirs_s = 0.0;
  std::uint64_t theirs_n = 0;
  ping_pong(
      state, [&] { pass(kBoundary - gap - kMine, kBoundary - gap); },
      [&] {
        const auto t0 = std::chrono::steady_clock::now();
        pass(kBoundary, kBoundary + kTheirs);
        theirs_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++theirs_n;
      });
  state.counters["us_partner_pass"] = theirs_n > 0 ? 1e6 * theirs_s / static_cast<double>(theirs_n) : 0.0;
}
BENCHMARK(BM_PrefetchOverrun)->Arg(0)->Arg(4)->Arg(8)->Arg(16)->Arg(64)->ArgName("gap_lines")->Unit(benchmark::kMicrosecond)->UseRealTime();

/// Where two threads lose time against one, item by item: two engines start from the same state (the settled
/// bed after the same warm-up) and step the same 3000 steps in calls of 20, one on 1 thread and one on 2; the
/// trajectories are bitwise the same, so each slab's item does the same work in both, and the difference of
/// its sampled times (PhaseTimes::item_times) is what running beside the other thread costs it. Counters, us
/// of thread time per step: us_items_1t and us_items_2t (all items), the 2-thread excess of the 3 items on
/// each side of the runs' common boundary (us_excess_boundary), of the 8 items at each end of the slab range
/// (us_excess_run_ends: thread 0's first items and thread 1's last, where thread 0 takes leftovers), and of the rest
/// (us_excess_interior); items_taken_fraction (of the 2-thread run, as BM_FullStep's). Time = the 2-thread stepping.
void BM_TwoThreadItems(benchmark::State& state) {
  settled_bed(3150);
  auto items_per_step = [](const PhaseTimes& t) {
    std::vector<double> us(t.item_times.size());
    for (std::size_t c = 0; c < us.size(); ++c)
      us[c] = 1e6 * (t.item_times[c].pair_s + t.item_times[c].particles_s) / std::max<std::uint64_t>(t.sampled_steps, 1);
    return us;
  };
  std::vector<double> one, two;
  PhaseTimes two_times;
  for (auto _ : state) {
    state.PauseTiming();
    {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 1);
      auto e = rotating_engine(anchor_config(3150), 3150);
      for (int k = 0; k < 150; ++k) e->step(20);
      one = items_per_step(e->phase_times());
    }
    tbb::global_control limit(tbb::global_control::max_allowed_parallelism, 2);
    auto e = rotating_engine(anchor_config(3150), 3150);
    state.ResumeTiming();
    for (int k = 0; k < 150; ++k) e->step(20);
    two_times = e->phase_times();
    two = items_per_step(two_times);
  }
  if (one.size() != two.size() || two.empty()) {
    state.SkipWithError("the two runs have different slab grids");
    return;
  }
  const int slabs = static_cast<int>(two.size());
  int boundary = slabs;  // the first slab of thread 1's run
  for (int c = 0; c < slabs; ++c)
    if (two_times.item_times[c].owner == 1) { boundary = c; break; }
  double total1 = 0.0, total2 = 0.0, at_boundary = 0.0, at_ends = 0.0, interior = 0.0;
  for (int c = 0; c < slabs; ++c) {
    total1 += one[c];
    total2 += two[c];
    const double excess = two[c] - one[c];
    if (c >= boundary - 3 && c < boundary + 3) at_boundary += excess;
    else if (c < 8 || c >= slabs - 8) at_ends += excess;
    else interior += excess;
  }
  state.counters["us_items_1t"] = total1;
  state.counters["us_items_2t"] = total2;
  state.counters["us_excess_boundary"] = at_boundary;
  state.counters["us_excess_run_ends"] = at_ends;
  state.counters["us_excess_interior"] = interior;
  if (two_times.items) state.counters["items_taken_fraction"] = static_cast<double>(two_times.items_taken) / two_times.items;
  state.counters["boundary_slab"] = boundary;
}
BENCHMARK(BM_TwoThreadItems)->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
