// Synthesis against Eq. 3 in closed form, and the methods against each other.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <cstring>
#include <numbers>
#include <random>

#include <tbb/task_arena.h>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/model.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {
namespace {

using testing::max_relative_error;
using testing::one_sensor_config;
using testing::reference_impact;

// Eq. 3 for one reference impact at distance 0, written independently of the library.
double eq3(double t) {
  const double A[] = {4.05, 3.38, 7.17, 5.68, 2.63, 5.61};
  const double f[] = {5.81e3, 7.18e3, 11.6e3, 13.5e3, 15.9e3, 21.3e3};
  const double phi[] = {2.24, 1.79, 3.13, -2.48, 1.71, -1.62};
  double p = 0.0;
  for (int i = 0; i < 6; ++i) p += A[i] * std::exp(-57.0 * t) * std::sin(2.0 * std::numbers::pi * f[i] * t + phi[i]);
  return p;
}

TEST(Synthesis, SingleImpactAtSensorReproducesEq3SampleBySample) {
  AcousticsConfig config = one_sensor_config();
  config.end_s = 0.1;
  ImpactList impacts;
  impacts.push_back(reference_impact(0.0));
  for (SynthesisMethod method : {SynthesisMethod::modal, SynthesisMethod::direct}) {
    config.method = method;
    config.direct_window_s = std::numeric_limits<double>::infinity();
    const Signal signal = synthesise(impacts, config);
    ASSERT_EQ(signal.samples, 10001u);
    double err = 0.0, scale = 0.0;
    for (std::size_t n = 0; n < signal.samples; ++n) {
      const double expected = eq3(static_cast<double>(n) / 1e5);
      err = std::max(err, std::abs(signal.channel(0)[n] - expected));
      scale = std::max(scale, std::abs(expected));
    }
    // 1e-12: the recursion's rounding grows ~ n eps (1e4 steps x 1.1e-16 ~ 1e-12 worst case, ~1e-14 typical).
    EXPECT_LE(err / scale, 1e-12) << to_string(method);
  }
}

TEST(Synthesis, SubSampleImpactTimeIsExact) {
  AcousticsConfig config = one_sensor_config();
  config.start_s = 0.0;
  config.end_s = 0.02;
  const double t_impact = 3.3e-3 + 0.37e-5;  // 0.37 of a sample after a grid point
  ImpactList impacts;
  impacts.push_back(reference_impact(t_impact));
  const Signal signal = synthesise(impacts, config);
  double err = 0.0, scale = 0.0;
  for (std::size_t n = 0; n < signal.samples; ++n) {
    const double t = static_cast<double>(n) / 1e5;
    const double expected = t >= t_impact ? eq3(t - t_impact) : 0.0;
    err = std::max(err, std::abs(signal.channel(0)[n] - expected));
    scale = std::max(scale, std::abs(expected));
  }
  // 1e-12: exact sub-sample phasor (table + Taylor, ~1e-16) plus the rounding of t - t_k (~1e-15 relative).
  EXPECT_LE(err / scale, 1e-12);
}

TEST(Synthesis, DeltaHalvesEvery50mmAlongShellAndPlate) {
  AcousticsConfig config = one_sensor_config();
  config.end_s = 0.01;
  const double R = config.geometry.radius_m;
  config.sensors = {Sensor{"at", SensorMount::shell, 0.0, 0.0, 0, 0}, Sensor{"axial50", SensorMount::shell, 0.0, 0.05, 0, 0},
                    Sensor{"arc50", SensorMount::shell, 0.05 / R, 0.0, 0, 0}, Sensor{"arc100", SensorMount::shell, -0.1 / R, 0.0, 0, 0}};
  ImpactList impacts;
  impacts.push_back(reference_impact(0.0));
  const Signal signal = synthesise(impacts, config);
  for (std::size_t n = 0; n < signal.samples; n += 97) {
    const double p0 = signal.channel(0)[n];
    // 1e-12: delta = exp(-ln2/0.05 x) evaluated in double; the modes are identical per channel.
    EXPECT_NEAR(signal.channel(1)[n], 0.5 * p0, 1e-12 * 20);
    EXPECT_NEAR(signal.channel(2)[n], 0.5 * p0, 1e-12 * 20);
    EXPECT_NEAR(signal.channel(3)[n], 0.25 * p0, 1e-12 * 20);
  }
  EXPECT_NEAR(spatial_attenuation(config.alpha_per_m, 0.05), 0.5, 1e-15);

  AcousticsConfig plate = config;
  plate.geometry.kind = GeometryKind::plate;
  plate.sensors = {Sensor{"p0", SensorMount::plate, 0, 0, 0.0, 0.0}, Sensor{"p50", SensorMount::plate, 0, 0, 0.03, 0.04}};
  Impact at_origin = reference_impact(0.0);
  ImpactList plate_impacts;
  plate_impacts.push_back(at_origin);
  const Signal plate_signal = synthesise(plate_impacts, plate);
  for (std::size_t n = 0; n < plate_signal.samples; n += 97)
    EXPECT_NEAR(plate_signal.channel(1)[n], 0.5 * plate_signal.channel(0)[n], 1e-12 * 20);  // hypot(30, 40) = 50 mm
}

TEST(Synthesis, PeriodicImageLabMountAndThreshold) {
  AcousticsConfig config = one_sensor_config();
  config.geometry.length_m = 0.2;
  config.geometry.omega_rad_per_s = 2.0;
  config.geometry.drum_angle0_rad = 0.1;
  const double t = 0.25;
  config.start_s = t;
  config.end_s = t + 0.005;
  config.sensors = {Sensor{"image", SensorMount::shell, 0.0, 0.01, 0, 0},         // nearest image: 0.18 apart -> 0.02
                    Sensor{"lab", SensorMount::lab, 0.1 + 2.0 * t, 0.19, 0, 0},  // the lab angle of the impact at t
                    Sensor{"far", SensorMount::shell, std::numbers::pi, 0.19, 0, 0}};
  config.delta_threshold = 1e-3;
  ImpactList impacts;
  impacts.push_back(reference_impact(t, 0.0, 0.19));
  SourceTerms sources;
  const Signal signal = synthesise(impacts, config, &sources);
  ASSERT_EQ(sources.impacts_used, 1u);
  EXPECT_NEAR(sources.amplitude[0], std::pow(0.5, 0.02 / 0.05), 1e-12);  // 20 mm to the image
  EXPECT_NEAR(sources.amplitude[1], 1.0, 1e-12);                          // lab sensor under the impact
  EXPECT_EQ(sources.amplitude[2], 0.0);  // pi R = 1 m away: delta = 2^-20 < 1e-3, skipped
  EXPECT_EQ(sources.pairs_skipped_far, 1u);
  for (std::size_t n = 0; n < signal.samples; ++n) EXPECT_EQ(signal.channel(2)[n], 0.0);
}

TEST(Synthesis, LinearityTwoImpactsEqualSumOfEach) {
  AcousticsConfig config = one_sensor_config();
  config.start_s = 0.0;
  config.end_s = 0.03;
  Impact first = reference_impact(1.234567e-3, 0.01, 0.02);
  Impact second = reference_impact(7.654321e-3, -0.02, 0.0);
  second.vn_mps = 2.1;
  ImpactList one, two, both;
  one.push_back(first);
  two.push_back(second);
  both.push_back(second);  // order in the list must not matter
  both.push_back(first);
  for (SynthesisMethod method : {SynthesisMethod::modal, SynthesisMethod::direct}) {
    config.method = method;
    const Signal a = synthesise(one, config), b = synthesise(two, config), ab = synthesise(both, config);
    Signal sum = a;
    for (std::size_t i = 0; i < sum.data.size(); ++i) sum.data[i] += b.data[i];
    EXPECT_LE(max_relative_error(ab, sum), 1e-13) << to_string(method);  // only rounding of the sum order
  }
}

ImpactList random_impacts(std::size_t count, double t0, double t1, unsigned seed, bool on_grid = false) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> time(t0, t1), angle(-0.3, 0.3), axial(-0.05, 0.05), speed(0.2, 3.0);
  ImpactList impacts;
  for (std::size_t k = 0; k < count; ++k) {
    Impact impact;
    impact.t_s = on_grid ? std::round(time(rng) * 1e5) / 1e5 : time(rng);
    impact.theta_rad = angle(rng);
    impact.axial_m = axial(rng);
    impact.vn_mps = speed(rng);
    impacts.push_back(impact);
  }
  return impacts;
}

// The fast preparation equals the plain reference: same impacts and order, amplitudes to 1e-13 (see
// test_sources.cpp for the bound).
void expect_same_prepared(const SourceTerms& fast, const SourceTerms& reference) {
  ASSERT_EQ(fast.t_s, reference.t_s);
  ASSERT_EQ(fast.amplitude.size(), reference.amplitude.size());
  for (std::size_t i = 0; i < fast.amplitude.size(); ++i)
    EXPECT_NEAR(fast.amplitude[i], reference.amplitude[i], 1e-13 * std::abs(reference.amplitude[i])) << i;
}

AcousticsConfig three_sensor_config() {
  AcousticsConfig config = one_sensor_config();
  config.sensors = {Sensor{"a", SensorMount::shell, 0.0, 0.0, 0, 0}, Sensor{"b", SensorMount::shell, 0.2, 0.03, 0, 0},
                    Sensor{"c", SensorMount::lab, -0.1, -0.02, 0, 0}};
  config.geometry.omega_rad_per_s = 4.7;
  config.start_s = 0.0;
  return config;
}

TEST(Synthesis, ModalDirectAndReferenceAgree) {
  AcousticsConfig config = three_sensor_config();
  config.end_s = 0.04;
  const ImpactList impacts = random_impacts(40, -0.01, 0.035, 7);  // some before the start: their ring-down counts
  const SourceTerms sources = prepare_sources(impacts, config);
  const SampleGrid grid = signal_grid(sources, config);
  const Signal modal = synthesise_modal(sources, config.modes, grid);
  const Signal direct = synthesise_direct(sources, config.modes, grid, std::numeric_limits<double>::infinity());
  const Signal reference = synthesise_reference(sources, config.modes, grid);
  EXPECT_LE(relative_l2_error(modal, direct), 1e-9);     // issue 4 requirement; both are exact up to rounding
  EXPECT_LE(relative_l2_error(modal, reference), 1e-11);  // reference uses std::exp/sin per term
  EXPECT_LE(relative_l2_error(direct, reference), 1e-11);
  const Signal windowed = synthesise_direct(sources, config.modes, grid, 0.02);
  const Signal windowed_reference = synthesise_reference(sources, config.modes, grid, 0.02);
  EXPECT_LE(relative_l2_error(windowed, windowed_reference), 1e-11);  // same truncation rule in both
}

// The modal kernel's other shapes: per-mode beta, <= 4 modes (4 slots), > 8 modes (runtime loops), sensor
// tiles of 4 plus single sensors; and the baseline (non-AVX2) kernels via MILLSOUND_NO_AVX2.
TEST(Synthesis, ModalKernelShapesAndBaselineIsaMatchReference) {
  AcousticsConfig config = three_sensor_config();
  config.end_s = 0.02;
  config.sensors.push_back(Sensor{"d", SensorMount::shell, -0.2, 0.01, 0, 0});
  config.sensors.push_back(Sensor{"e", SensorMount::shell, 0.1, -0.03, 0, 0});  // 5 sensors: a tile of 4 + 1
  const ImpactList impacts = random_impacts(20, -0.005, 0.018, 17);
  std::vector<std::vector<Mode>> tables;
  tables.push_back({{9e3, 3.0, 0.4, 40.0}, {4.1e3, 5.0, -1.0, 90.0}, {17e3, 2.0, 2.0, 300.0}});  // per-mode beta
  std::vector<Mode> many;
  for (int i = 0; i < 10; ++i) many.push_back({2e3 + 1.7e3 * i, 1.0 + 0.3 * i, 0.2 * i, 50.0 + 5.0 * i});
  tables.push_back(many);
  tables.push_back(table1_modes());
  for (const bool baseline : {false, true}) {
    if (baseline) setenv("MILLSOUND_NO_AVX2", "1", 1);
    for (const std::vector<Mode>& modes : tables) {
      config.modes = modes;
      const SourceTerms sources = prepare_sources(impacts, config);
      expect_same_prepared(sources, prepare_sources_reference(impacts, config));
      const SampleGrid grid = signal_grid(sources, config);
      // 1e-11 as ModalDirectAndReferenceAgree: both exact up to rounding (the reference per term)
      EXPECT_LE(relative_l2_error(synthesise_modal(sources, modes, grid), synthesise_reference(sources, modes, grid)), 1e-11)
          << modes.size() << " modes" << (baseline ? ", baseline ISA" : "");
    }
    if (baseline) unsetenv("MILLSOUND_NO_AVX2");
  }
}

TEST(Synthesis, ResponseMethodWithModalResponseMatchesModalOnGrid) {
  AcousticsConfig config = three_sensor_config();
  config.end_s = 0.05;
  const ImpactList impacts = random_impacts(60, 0.0, 0.045, 11, /*on_grid=*/true);
  const SourceTerms sources = prepare_sources(impacts, config);
  const SampleGrid grid = signal_grid(sources, config);
  const std::vector<double> h = modal_impulse_response(config.modes, grid.sample_rate_hz, grid.samples);
  const Signal response = synthesise_response(sources, h, grid);
  const Signal modal = synthesise_modal(sources, config.modes, grid);
  EXPECT_LE(relative_l2_error(response, modal), 1e-9);  // FFT rounding ~1e-15 x log N; impacts on the grid
}

TEST(Synthesis, ResponseMethodOffGridImpactsUseSubSamplePhases) {
  AcousticsConfig config = three_sensor_config();
  config.end_s = 0.05;
  const ImpactList impacts = random_impacts(60, 0.0, 0.045, 13);  // arbitrary sub-sample times
  const SourceTerms sources = prepare_sources(impacts, config);
  const SampleGrid grid = signal_grid(sources, config);
  const std::vector<double> h = modal_impulse_response(config.modes, grid.sample_rate_hz, grid.samples);
  const double error = relative_l2_error(synthesise_response(sources, h, grid), synthesise_modal(sources, config.modes, grid));
  // 16 phases quantise the delay to <= dt/32: phase error <= 2 pi 21.3 kHz dt/32 = 0.042 rad at the top mode,
  // plus the band-limited shift's ringing at each onset jump; rounding to whole samples instead gives ~25%.
  EXPECT_LT(error, 0.03);
  ::testing::Test::RecordProperty("response_subsample_relative_l2_error", std::to_string(error));
}

TEST(Synthesis, DirectFiftyMsWindowErrorIsExpMinusBetaW) {
  AcousticsConfig config = one_sensor_config();
  config.end_s = 0.25;
  ImpactList impacts;
  impacts.push_back(reference_impact(0.0));
  const SourceTerms sources = prepare_sources(impacts, config);
  const SampleGrid grid = signal_grid(sources, config);
  const Signal exact = synthesise_modal(sources, config.modes, grid);
  const Signal windowed = synthesise_direct(sources, config.modes, grid, 0.05);
  const double error = relative_l2_error(windowed, exact);
  // The energy after W is e^{-2 beta W} of the total (sin^2 averages to 1/2 over many periods), so the L2 error
  // is e^{-beta W} = 5.78%; 2% tolerance covers the sin^2 averaging (beta / 2 pi f ~ 0.2%) and mode cross terms.
  EXPECT_NEAR(error, std::exp(-57.0 * 0.05), 0.02 * std::exp(-57.0 * 0.05));
  ::testing::Test::RecordProperty("direct_50ms_relative_l2_error", std::to_string(error));
}

TEST(Synthesis, BitwiseIdenticalForOneAndTwoThreads) {
  AcousticsConfig config = three_sensor_config();
  config.end_s = 0.2;
  const ImpactList impacts = random_impacts(3000, 0.0, 0.2, 3);
  for (SynthesisMethod method : {SynthesisMethod::modal, SynthesisMethod::direct}) {
    config.method = method;
    Signal one, two;
    tbb::task_arena(1).execute([&] { one = synthesise(impacts, config); });
    tbb::task_arena(2).execute([&] { two = synthesise(impacts, config); });
    ASSERT_EQ(one.data.size(), two.data.size());
    EXPECT_EQ(std::memcmp(one.data.data(), two.data.data(), one.data.size() * sizeof(double)), 0) << to_string(method);
  }
}

TEST(Synthesis, CountedOnlyFiltersImpacts) {
  AcousticsConfig config = one_sensor_config();
  ImpactList impacts;
  impacts.push_back(reference_impact(0.0));
  Impact quiet = reference_impact(0.001);
  quiet.counted = 0;
  impacts.push_back(quiet);
  EXPECT_EQ(prepare_sources(impacts, config).impacts_used, 1u);
  config.counted_only = false;
  EXPECT_EQ(prepare_sources(impacts, config).impacts_used, 2u);
}

}  // namespace
}  // namespace millsound::acoustics
