// The fast source preparation (bucket sort, vectorised amplitude law / distance / delta) against the plain
// reference (std::sort, model.hpp's laws with std::exp, std::pow, std::remainder, std::hypot per pair).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {
namespace {

// Impacts in random time order with ties, some not counted, some with a given peak force or energy,
// angles several turns away (wrapped), axial positions beyond half the period (nearest image).
ImpactList mixed_impacts(std::size_t count, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> time(0.0, 0.2), angle(-20.0, 20.0), axial(-0.3, 0.3), plane(-0.2, 0.2),
      speed(0.05, 4.0), unit(0.0, 1.0);
  ImpactList impacts;
  for (std::size_t k = 0; k < count; ++k) {
    Impact impact;
    impact.t_s = k % 7 == 3 && k > 0 ? impacts.t_s[k - 1] : time(rng);  // equal times: list order must decide
    impact.theta_rad = angle(rng);
    impact.axial_m = axial(rng);
    impact.x_m = plane(rng);
    impact.y_m = plane(rng);
    impact.vn_mps = speed(rng);
    impact.peak_force_N = unit(rng) < 0.3 ? 50.0 + 500.0 * unit(rng) : 0.0;
    impact.energy_J = unit(rng) < 0.3 ? 1e-3 * unit(rng) : 0.0;
    impact.counted = unit(rng) < 0.9 ? 1 : 0;
    impacts.push_back(impact);
  }
  return impacts;
}

AcousticsConfig mixed_config() {
  AcousticsConfig config = testing::one_sensor_config();
  config.geometry.length_m = 0.4;
  config.geometry.omega_rad_per_s = 3.1;
  config.geometry.drum_angle0_rad = 0.7;
  config.delta_threshold = 1e-3;
  config.sensors = {Sensor{"shell", SensorMount::shell, 0.3, 0.02, 0, 0}, Sensor{"lab", SensorMount::lab, -1.0, -0.1, 0, 0},
                    Sensor{"plate", SensorMount::plate, 0, 0, 0.05, -0.02}, Sensor{"s3", SensorMount::shell, 3.0, 0.19, 0, 0},
                    Sensor{"s4", SensorMount::shell, -2.0, -0.15, 0, 0}};
  return config;
}

void expect_same_sources(const SourceTerms& fast, const SourceTerms& reference) {
  ASSERT_EQ(fast.impacts_used, reference.impacts_used);
  ASSERT_EQ(fast.impacts_in_list, reference.impacts_in_list);
  ASSERT_EQ(fast.t_s, reference.t_s);  // same impacts in the same (t, row) order, bit for bit
  ASSERT_EQ(fast.amplitude.size(), reference.amplitude.size());
  EXPECT_EQ(fast.pairs_skipped_far, reference.pairs_skipped_far);
  double worst = 0.0;
  for (std::size_t i = 0; i < fast.amplitude.size(); ++i) {
    if (reference.amplitude[i] == 0.0) {
      EXPECT_EQ(fast.amplitude[i], 0.0) << i;
      continue;
    }
    worst = std::max(worst, std::abs(fast.amplitude[i] - reference.amplitude[i]) / reference.amplitude[i]);
  }
  // 1e-13: delta = e^{-alpha x} turns an absolute error in alpha x into a relative one, and alpha x reaches
  // ~20 here (x ~ 1.5 m), so a few ulp in the distance (FMA contraction of the drum angle and of dx^2 + dy^2
  // on the AVX2 path, sqrt(dx^2 + dy^2) for hypot) give ~1e-14; the fast exp/log add ~1-2 ulp and
  // pow(v, 1.2) = e^{1.2 ln v} about |1.2 ln v| ulp.
  EXPECT_LE(worst, 1e-13);
}

TEST(Sources, FastPreparationMatchesReferenceForEveryLawAndMount) {
  const ImpactList impacts = mixed_impacts(3000, 21);
  AcousticsConfig config = mixed_config();
  for (AmplitudeLaw law : {AmplitudeLaw::peak_force, AmplitudeLaw::energy, AmplitudeLaw::sqrt_energy})
    for (bool counted_only : {true, false}) {
      config.amplitude_law = law;
      config.counted_only = counted_only;
      SCOPED_TRACE(std::string(to_string(law)) + (counted_only ? " counted_only" : " all rows"));
      expect_same_sources(prepare_sources(impacts, config), prepare_sources_reference(impacts, config));
    }
}

TEST(Sources, TimeOrderEqualsComparisonSortForSortedClusteredAndTiedTimes) {
  AcousticsConfig config = mixed_config();
  config.delta_threshold = 0.0;
  ImpactList sorted, clustered, tied;
  for (std::size_t k = 0; k < 500; ++k) {
    Impact impact = testing::reference_impact(1e-4 * static_cast<double>(k));
    sorted.push_back(impact);  // already in time order: no sort
    // most impacts in one bucket-sized cluster plus a far outlier: the large-bucket path
    impact.t_s = k == 0 ? 5.0 : 1.0 + 1e-9 * static_cast<double>((k * 7919) % 500);
    clustered.push_back(impact);
    impact.t_s = static_cast<double>((k * 31) % 5);  // five distinct times, 100 rows each
    tied.push_back(impact);
  }
  for (const ImpactList* list : {&sorted, &clustered, &tied})
    expect_same_sources(prepare_sources(*list, config), prepare_sources_reference(*list, config));
}

TEST(Sources, FarImpactsBeyondTheFastExpRangeUseLibm) {
  AcousticsConfig config = testing::one_sensor_config();  // threshold 0: every pair kept
  config.geometry.kind = GeometryKind::plate;
  config.sensors = {Sensor{"p", SensorMount::plate, 0, 0, 0.0, 0.0}};
  ImpactList impacts;
  Impact near = testing::reference_impact(0.0);
  Impact far = testing::reference_impact(0.001);
  far.x_m = 53.0;  // alpha x = 735 > 708: delta = e^{-735} is subnormal, outside the vector exp's range
  impacts.push_back(near);
  impacts.push_back(far);
  const double fast = prepare_sources(impacts, config).amplitude[1];
  const double reference = prepare_sources_reference(impacts, config).amplitude[1];
  EXPECT_GT(reference, 0.0);
  EXPECT_NEAR(fast, reference, 1e-3 * reference);  // a subnormal holds ~15 bits: 1e-3 is its resolution
}

}  // namespace
}  // namespace millsound::acoustics
