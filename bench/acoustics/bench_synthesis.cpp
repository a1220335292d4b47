// Synthesis (modal / direct / response) over a 0.2 s window at 100 kHz for 1e3..1e6 impacts and 1..16 sensors,
// with each method's relative L2 error against the exact signal as a counter beside its time, and FFT sizes.
// Run: build-*/bench/acoustics/acoustics_bench --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
// (the side-by-side ratio alone: --benchmark_filter=BM_ModalVsDirectRatio)
#include <benchmark/benchmark.h>
#include <tbb/task_arena.h>
#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <complex>
#include <limits>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include "millsound/acoustics/spectrum.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace ma = millsound::acoustics;

namespace {

constexpr double kWindowS = 0.2;       // paper: 0.2 s of impacts after steady state
constexpr double kSampleRate = 1e5;    // paper: 100 kHz

// Impacts spread uniformly over the window near the sensors (every pair audible), sensors 1..16 on the shell.
struct Case {
  ma::AcousticsConfig config;
  ma::SourceTerms sources;
  ma::SampleGrid grid;
  ma::ImpactList list;         // the impacts the sources were prepared from (random time order)
  ma::ImpactList sorted_list;  // the same impacts in time order, as `millsound run` writes them
  ma::Signal exact;  // modal (validated against the plain Eq. 3 reference in tests/acoustics)
};

ma::AcousticsConfig bench_config(int sensors) {
  ma::AcousticsConfig config;
  config.delta_threshold = 0.0;
  config.start_s = 0.0;
  config.end_s = kWindowS;
  for (int s = 0; s < sensors; ++s)
    config.sensors.push_back({std::string("s").append(std::to_string(s)), ma::SensorMount::shell, 0.01 * s, 0.005 * s, 0, 0});
  return config;
}

Case& get_case(std::size_t impacts, int sensors) {
  static std::map<std::pair<std::size_t, int>, Case> cache;
  auto found = cache.find({impacts, sensors});
  if (found != cache.end()) return found->second;
  Case c;
  c.config = bench_config(sensors);
  std::mt19937_64 rng(1234 + impacts);
  std::uniform_real_distribution<double> time(0.0, kWindowS), angle(-0.1, 0.1), axial(-0.05, 0.05), speed(0.1, 3.0);
  ma::ImpactList list;
  list.reserve(impacts);
  for (std::size_t k = 0; k < impacts; ++k) {
    ma::Impact impact;
    impact.t_s = time(rng);
    impact.theta_rad = angle(rng);
    impact.axial_m = axial(rng);
    impact.vn_mps = speed(rng);
    list.push_back(impact);
  }
  c.sources = ma::prepare_sources(list, c.config);
  c.grid = ma::signal_grid(c.sources, c.config);
  std::vector<std::size_t> by_time(list.size());
  for (std::size_t k = 0; k < by_time.size(); ++k) by_time[k] = k;
  std::sort(by_time.begin(), by_time.end(), [&](std::size_t a, std::size_t b) { return list.t_s[a] < list.t_s[b]; });
  for (std::size_t k : by_time) c.sorted_list.push_back(list.row(k));
  c.list = std::move(list);
  c.exact = ma::synthesise_modal(c.sources, c.config.modes, c.grid);
  return cache.emplace(std::make_pair(impacts, sensors), std::move(c)).first->second;
}

void report(benchmark::State& state, const Case& c, const ma::Signal& signal, double terms_per_run) {
  state.counters["rel_l2_err"] = ma::relative_l2_error(signal, c.exact);
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * c.sources.impacts()));  // impacts/s
  if (terms_per_run > 0)  // seconds per impact x mode x sample (x sensor)
    state.counters["s_per_term"] = benchmark::Counter(terms_per_run, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Modal(benchmark::State& state) {
  const Case& c = get_case(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(1)));
  ma::Signal signal;
  for (auto _ : state) {
    signal = ma::synthesise_modal(c.sources, c.config.modes, c.grid);
    benchmark::DoNotOptimize(signal.data.data());
  }
  // modal is its own exact signal here; its error against the direct unbounded sum is reported where affordable
  if (c.sources.impacts() <= 10000 && state.range(1) == 1) {
    const ma::Signal direct = ma::synthesise_direct(c.sources, c.config.modes, c.grid, std::numeric_limits<double>::infinity());
    state.counters["rel_l2_err"] = ma::relative_l2_error(signal, direct);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * c.sources.impacts()));
}

void BM_Direct50ms(benchmark::State& state) {
  const Case& c = get_case(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(1)));
  ma::Signal signal;
  for (auto _ : state) {
    signal = ma::synthesise_direct(c.sources, c.config.modes, c.grid, 0.05);
    benchmark::DoNotOptimize(signal.data.data());
  }
  report(state, c, signal, static_cast<double>(c.sources.impacts()) * static_cast<double>(c.config.modes.size()) * 0.05 * kSampleRate);
}

void BM_Response50ms(benchmark::State& state) {
  const Case& c = get_case(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(1)));
  const std::vector<double> h = ma::modal_impulse_response(c.config.modes, kSampleRate, static_cast<std::size_t>(0.05 * kSampleRate));
  ma::Signal signal;
  for (auto _ : state) {
    signal = ma::synthesise_response(c.sources, h, c.grid);
    benchmark::DoNotOptimize(signal.data.data());
  }
  report(state, c, signal, 0.0);  // error: 50 ms response length + impact times rounded to the sample grid
}

// modal and direct timed side by side in one process at 1e5 impacts over 0.2 s at 100 kHz, for 1 and 16
// sensors. Each iteration prepares the sources from the impact list (prepare_sources + signal_grid; the
// list in time order as `millsound run` writes it, order:0, or shuffled as another code's export may be,
// order:1, which adds the sort) and then runs both methods on them, so
//   direct_over_modal           = direct / modal                    (synthesis alone)
//   direct_over_modal_with_prep = (prep + direct) / (prep + modal)  (what `synthesise` / `millsound synth` waits for)
// threads:1 runs everything in a one-thread TBB arena and times the thread's CPU (robust on a shared
// machine); threads:0 uses every core and wall time.
double thread_cpu_s() {
  timespec t{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

void BM_ModalVsDirectRatio(benchmark::State& state) {
  const Case& c = get_case(100000, static_cast<int>(state.range(0)));
  const bool one_thread = state.range(1) == 1;
  const ma::ImpactList& list = state.range(2) == 0 ? c.sorted_list : c.list;
  double prep_s = 0, modal_s = 0, direct_s = 0;
  auto clock = [&] {
    return one_thread ? thread_cpu_s() : std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
  };
  tbb::task_arena arena(one_thread ? 1 : tbb::task_arena::automatic);
  for (auto _ : state) {
    arena.execute([&] {
      const double t0 = clock();
      const ma::SourceTerms sources = ma::prepare_sources(list, c.config);
      const ma::SampleGrid grid = ma::signal_grid(sources, c.config);
      const double t1 = clock();
      ma::Signal a = ma::synthesise_modal(sources, c.config.modes, grid);
      const double t2 = clock();
      ma::Signal b = ma::synthesise_direct(sources, c.config.modes, grid, 0.05);
      const double t3 = clock();
      benchmark::DoNotOptimize(a.data.data());
      benchmark::DoNotOptimize(b.data.data());
      prep_s += t1 - t0;
      modal_s += t2 - t1;
      direct_s += t3 - t2;
    });
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["prep_s"] = prep_s / n;
  state.counters["modal_s"] = modal_s / n;
  state.counters["direct_s"] = direct_s / n;
  state.counters["direct_over_modal"] = direct_s / modal_s;
  state.counters["direct_over_modal_with_prep"] = (prep_s + direct_s) / (prep_s + modal_s);
  state.counters["direct_s_per_term"] = direct_s / n / (1e5 * 6.0 * 0.05 * kSampleRate);  // per impact x mode x sample
}

// order:0 impacts in time order (no sort), order:1 shuffled (bucket sort + gathers).
void BM_PrepareSources(benchmark::State& state) {
  const Case& c = get_case(static_cast<std::size_t>(state.range(0)), static_cast<int>(state.range(1)));
  const ma::ImpactList& list = state.range(2) == 0 ? c.sorted_list : c.list;
  for (auto _ : state) benchmark::DoNotOptimize(ma::prepare_sources(list, c.config).amplitude.data());
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void BM_FftForward(benchmark::State& state) {
  const std::size_t n = static_cast<std::size_t>(state.range(0));
  std::vector<double> x(n);
  std::mt19937_64 rng(9);
  std::normal_distribution<double> g;
  for (double& v : x) v = g(rng);
  std::vector<std::complex<double>> out(n / 2 + 1);
  ma::fft_forward(n, x.data(), out.data());  // plan once, outside the timing
  for (auto _ : state) {
    ma::fft_forward(n, x.data(), out.data());
    benchmark::DoNotOptimize(out.data());
  }
  state.SetItemsProcessed(state.iterations() * state.range(0));
}

void SynthesisArgs(benchmark::internal::Benchmark* b, bool include_1e6) {
  for (int64_t impacts : {1000, 10000, 100000, 1000000})
    for (int64_t sensors : {1, 4, 16}) {
      if (impacts == 1000000 && !include_1e6) continue;
      b->Args({impacts, sensors});
    }
  // Process CPU time (all TBB threads): on a shared machine it tracks the work done, wall time tracks the wait.
  b->ArgNames({"impacts", "sensors"})->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
}

}  // namespace

BENCHMARK(BM_Modal)->Apply([](auto* b) { SynthesisArgs(b, true); });
BENCHMARK(BM_Direct50ms)->Apply([](auto* b) { SynthesisArgs(b, false); });  // 1e6 x 16 sensors ~ minutes: skipped
BENCHMARK(BM_Response50ms)->Apply([](auto* b) { SynthesisArgs(b, true); });
BENCHMARK(BM_ModalVsDirectRatio)->ArgsProduct({{1, 16}, {1, 0}, {0, 1}})->ArgNames({"sensors", "threads", "order"})->MinWarmUpTime(1.0)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_PrepareSources)->ArgsProduct({{100000}, {1, 16}, {0, 1}})->ArgNames({"impacts", "sensors", "order"})->Unit(benchmark::kMillisecond)->MeasureProcessCPUTime();
BENCHMARK(BM_FftForward)->RangeMultiplier(4)->Range(1 << 12, 1 << 20)->Arg(20000)->Arg(20011)->Arg(100000)->Arg(1000000)->Unit(benchmark::kMicrosecond);

BENCHMARK_MAIN();
