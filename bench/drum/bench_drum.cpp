// Full-step throughput of the drum on the LIGGGHTS anchor scene (../shared/anchors/liggghts: FL 0.35, 3150
// balls, D = 635 mm, L = 4d periodic, dt = 5e-6 s, skin 2 mm, 45 rpm, rotating state), with impact recording
// (engine wall events + ImpactRecorder) on and off. Counters: particle-steps per second.
//
//   build-*/bench/drum/bench_drum --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
//
// Setup (once per variant): fill, settle 0.3 s, spin up and rotate 0.5 s at 45 rpm (the anchor rotates 1.0 s
// before its timed steps; MILLSOUND_BENCH_ROTATE_S overrides). On and off run the same trajectory side by side.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <sstream>

#include <tbb/global_control.h>

#include "drum/src/adapters.hpp"
#include "drum/src/bed.hpp"
#include "drum/src/fill.hpp"
#include "drum/src/impact_recorder.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/scene.hpp"

namespace {

using namespace millsound;

const drum::Scene& anchor_scene() {
  static const drum::Scene s = drum::parse_scene(
      "[drum]\nfill_level = 0.35\nrpm = 45\n[time]\ndt_s = 5e-6\nskin_m = 0.002\n", "anchor");
  return s;
}

/// The rotating anchor bed, as a saved engine state of the variant with (record) or without wall events.
/// Engine::load refuses a state of another variant, so each variant prepares its own (same trajectory: the
/// events do not change the physics).
std::string prepare_rotating_state(bool record) {
  {
    const drum::Scene& s = anchor_scene();
    kernels::Engine e(drum::engine_config(s, record));
    e.add_particles(drum::fill_sites(s, drum::fill_particle_count(s)));
    e.step(static_cast<kernels::StepCount>(0.3 / s.time.dt_s));
    const double omega = drum::omega_from_rpm(s.drum.rpm);
    const char* env = std::getenv("MILLSOUND_BENCH_ROTATE_S");
    const double rotate_s = env ? std::atof(env) : 0.5;
    const auto ramp = static_cast<kernels::StepCount>(0.1 / s.time.dt_s);
    for (kernels::StepCount k = 0; k < ramp; k += 10) {
      e.set_cylinder_angular_velocity(omega * static_cast<double>(k) / static_cast<double>(ramp));
      e.step(10);
    }
    e.set_cylinder_angular_velocity(omega);
    e.step(static_cast<kernels::StepCount>(rotate_s / s.time.dt_s));
    std::stringstream ss;
    e.save(ss);
    return ss.str();
  }
}

const std::string& rotating_state(bool record) {
  static const std::string off = prepare_rotating_state(false);
  static const std::string on = prepare_rotating_state(true);
  return record ? on : off;
}

/// range(0): impact recording off/on; range(1): threads.
void BM_AnchorRotatingStep(benchmark::State& state) {
  const bool record = state.range(0) != 0;
  const auto threads = static_cast<std::size_t>(state.range(1));
  tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
  const drum::Scene& s = anchor_scene();
  const std::string& saved = rotating_state(record);
  kernels::Engine e(drum::engine_config(s, record));
  std::stringstream in(saved);
  e.load(in);
  drum::ImpactRecorder rec(s.impacts.min_normal_velocity_mps, s.drum.length_m);
  constexpr kernels::StepCount chunk = 200;  // the driver's monitor interval
  for (auto _ : state) {
    e.step(chunk);
    if (record) rec.observe(e);
  }
  const double n = static_cast<double>(e.particles().size());
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * chunk * n));
  state.counters["particle_steps_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * chunk * n, benchmark::Counter::kIsRate);
  state.counters["particles"] = n;
  if (record) state.counters["onsets_per_sim_s"] = static_cast<double>(rec.impacts().size()) /
                                                   (static_cast<double>(state.iterations() * chunk) * s.time.dt_s);
}
BENCHMARK(BM_AnchorRotatingStep)
    ->ArgNames({"impacts", "threads"})
    ->Args({0, 1})->Args({1, 1})->Args({0, 2})->Args({1, 2})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0)
    ->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
