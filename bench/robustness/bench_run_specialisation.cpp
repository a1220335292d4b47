// What leaving out an unused feature saves at the level of a whole `millsound run` (issue 6): the same small
// drum scene end to end (fill, settle, rotate, record, outputs) with impact recording and AE sensors on or
// off, and with the terms the kernel variants drop (rolling friction, friction, damping) set to zero.
// Kernel-level variant timings (step only, variants vs the full model on the same bed) are in bench/kernels
// (BM_Variant) and recording on/off at step level in bench/drum (BM_AnchorRotatingStep); not repeated here.
//
//   build-*/bench/robustness/bench_robustness --benchmark_repetitions=3 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <unistd.h>

#include <filesystem>
#include <string>
#include <vector>

#include "millsound/drum/api.hpp"
#include "millsound/drum/scene.hpp"

namespace {

using namespace millsound;

struct Case {
  const char* name;
  std::vector<drum::Override> sets;
};

// The small drum: D = 0.2 m, FL 0.35 (~310 balls of 12.7 mm), 45 rpm, 0.05 + 0.1 + 0.1 s phases.
const char* kScene =
    "[drum]\ndiameter_m = 0.2\nfill_level = 0.35\nrpm = 45\nramp_s = 0.02\n"
    "[time]\nsettle_s = 0.05\nsteady = \"fixed\"\nsteady_s = 0.1\nrecord_s = 0.1\n"
    "[output]\nsnapshots = false\n";

const std::vector<Case>& cases() {
  static const std::vector<Case> c = {
      {"full: impacts + 1 sensor", {{"acoustics.sensors", "[{theta_rad = -1.5708}]"}}},
      {"impacts, no sensors", {}},
      {"no impacts, no sensors", {{"impacts.enabled", "false"}}},
      {"no impacts, mu_r = 0", {{"impacts.enabled", "false"}, {"particles.rolling_friction", "0"}}},
      {"no impacts, e = 1 (no damping)", {{"impacts.enabled", "false"}, {"particles.restitution", "1.0"}}},
      {"no impacts, mu = 0 (no tangential history)",
       {{"impacts.enabled", "false"}, {"particles.friction", "0"}, {"particles.rolling_friction", "0"}}},
  };
  return c;
}

void BM_Run(benchmark::State& state) {
  const Case& c = cases()[static_cast<std::size_t>(state.range(0))];
  const drum::Scene scene = drum::parse_scene(kScene, "bench_small_drum", c.sets);
  const auto dir = std::filesystem::temp_directory_path() / ("millsound-bench-rb-" + std::to_string(::getpid()));
  double steps = 0, particles = 0, step_wall = 0, wall = 0;
  for (auto _ : state) {
    std::filesystem::remove_all(dir);
    RunOptions o;
    o.out_dir = dir;
    o.threads = 1;
    const nlohmann::json s = run(scene, o);
    steps += s.at("steps").get<double>();
    particles = s.at("particles").get<double>();
    wall += s.at("wall_s").get<double>();
    step_wall += s.at("steps").get<double>() * particles / s.at("particle_steps_per_s").get<double>();
  }
  std::filesystem::remove_all(dir);
  state.SetLabel(c.name);
  state.counters["particles"] = particles;
  state.counters["particle_steps_per_s"] = steps * particles / step_wall;
  state.counters["run_wall_s"] = wall / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Run)->DenseRange(0, 5)->ArgName("case")->Iterations(1)->Unit(benchmark::kMillisecond)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
