// Calibration cost (matrix pencil + Levenberg-Marquardt) against recording length, mode count and pencil size,
// with the accuracy of the recovered modes printed beside each time (error against run time).
//   acoustics_bench --benchmark_filter=Calibrat --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "millsound/acoustics/calibration.hpp"

namespace ma = millsound::acoustics;

namespace {

constexpr double fs = 1e5;  // Hz, paper section 4

// Table 1 for m <= 6; beyond that, extra modes above Table 1's 21.3 kHz, 3.1 kHz apart (below Nyquist for m <= 12).
std::vector<ma::Mode> bench_modes(std::size_t m) {
  std::vector<ma::Mode> modes = ma::table1_modes();
  modes.resize(std::min<std::size_t>(m, modes.size()));
  for (std::size_t k = modes.size(); k < m; ++k)
    modes.push_back({24.4e3 + 3.1e3 * static_cast<double>(k - 6), 3.0, 0.5 * static_cast<double>(k), 57.0});
  return modes;
}

// Eq. 2 summed, plus white noise of 5 % of the signal RMS (the acceptance test's noise level).
std::vector<double> noisy_recording(const std::vector<ma::Mode>& modes, std::size_t samples) {
  std::vector<double> y = ma::damped_sinusoid_sum(modes, fs, samples, 0.0);
  double ss = 0.0;
  for (double v : y) ss += v * v;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05 * std::sqrt(ss / static_cast<double>(samples)));
  for (double& v : y) v += noise(rng);
  return y;
}

void report_accuracy(benchmark::State& state, const std::vector<ma::Mode>& truth, const ma::CalibrationResult& r) {
  double f_err = 0.0, a_err = 0.0, b_err = 0.0;
  for (const ma::Mode& t : truth) {
    const ma::Mode& m = *std::min_element(r.modes.begin(), r.modes.end(), [&](const ma::Mode& a, const ma::Mode& b) {
      return std::abs(a.f_hz - t.f_hz) < std::abs(b.f_hz - t.f_hz);
    });
    f_err = std::max(f_err, std::abs(m.f_hz / t.f_hz - 1.0));
    a_err = std::max(a_err, std::abs(m.amplitude_pa / t.amplitude_pa - 1.0));
    b_err = std::max(b_err, std::abs(m.beta_per_s / t.beta_per_s - 1.0));
  }
  state.counters["f_err_rel_max"] = f_err;
  state.counters["amp_err_rel_max"] = a_err;
  state.counters["beta_err_rel_max"] = b_err;
  state.counters["residual_rel"] = r.residual_rel;
  state.counters["initial_residual_rel"] = r.initial_residual_rel;
  state.counters["lm_iterations"] = static_cast<double>(r.iterations);
}

// Args: recording samples (at 100 kHz), modes m, pencil samples.
void BM_Calibrate(benchmark::State& state) {
  const auto samples = static_cast<std::size_t>(state.range(0));
  const auto m = static_cast<std::size_t>(state.range(1));
  const std::vector<ma::Mode> truth = bench_modes(m);
  const std::vector<double> y = noisy_recording(truth, samples);
  ma::CalibrationOptions opt;
  opt.modes = m;
  opt.t0_s = 0.0;
  opt.pencil_samples = static_cast<std::size_t>(state.range(2));
  ma::CalibrationResult r;
  for (auto _ : state) {
    r = ma::calibrate(y, fs, opt);
    benchmark::DoNotOptimize(r.residual_rel);
  }
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations() * samples));  // recording samples fitted / s
  state.counters["recording_ms"] = 1e3 * static_cast<double>(samples) / fs;
  report_accuracy(state, truth, r);
}

}  // namespace

// Recording length at the paper's 6 modes (1 ms ... 200 ms).
BENCHMARK(BM_Calibrate)->ArgsProduct({{1000, 2000, 5000, 10000, 20000}, {6}, {400}})->Unit(benchmark::kMillisecond);
// Mode count at 50 ms.
BENCHMARK(BM_Calibrate)->ArgsProduct({{5000}, {1, 2, 4, 8, 12}, {400}})->Unit(benchmark::kMillisecond);
// Pencil size (the O(N^3) SVD) at 50 ms, 6 modes: initial_residual_rel shows what the larger SVD buys.
BENCHMARK(BM_Calibrate)->ArgsProduct({{5000}, {6}, {150, 800, 1600}})->Unit(benchmark::kMillisecond);
