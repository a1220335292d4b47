// Amplitude laws (Hertz peak force, energy, sqrt energy) and the config's validation messages.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>

#include "acoustics_test_util.hpp"
#include "millsound/acoustics/model.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {
namespace {

TEST(Model, HertzPeakForceConservesEnergy) {
  // Elastic work to maximum overlap, int_0^dmax (4/3) E* sqrt(R*) d^{3/2} dd = (8/15) E* sqrt(R*) dmax^{5/2},
  // must equal the kinetic energy 1/2 m v^2; with F = (4/3) E* sqrt(R*) dmax^{3/2} that is (2/5) F dmax.
  const ContactBody body;
  const double v = 1.7;
  const double F = hertz_peak_force(body, v);
  const double e_star = effective_modulus(body), sqrt_r = std::sqrt(effective_radius(body));
  const double dmax = std::pow(F / (4.0 / 3.0 * e_star * sqrt_r), 2.0 / 3.0);
  EXPECT_NEAR(0.4 * F * dmax, impact_energy(sphere_mass(body), v), 1e-12 * impact_energy(sphere_mass(body), v));
  // F scales as v^{6/5} (dmax ~ v^{4/5}): 1e-12 for pow rounding.
  EXPECT_NEAR(hertz_peak_force(body, 2 * v) / F, std::pow(2.0, 1.2), 1e-12);
}

double signal_ratio(AcousticsConfig config, double vn, double peak_force = 0.0, double energy = 0.0) {
  config.start_s = 0.0;
  config.end_s = 0.002;
  ImpactList ref, hit;
  ref.push_back(testing::reference_impact(0.0));
  Impact impact = testing::reference_impact(0.0);
  impact.vn_mps = vn;
  impact.peak_force_N = peak_force;
  impact.energy_J = energy;
  hit.push_back(impact);
  const Signal a = synthesise(hit, config), b = synthesise(ref, config);
  return a.channel(0)[10] / b.channel(0)[10];
}

TEST(Model, AmplitudeLawsScaleAsDocumented) {
  AcousticsConfig config = testing::one_sensor_config();
  const double v_ref = config.reference.speed_mps;
  // 1e-12: the ratio of two synthesised signals differing only by the real factor a.
  config.amplitude_law = AmplitudeLaw::peak_force;
  EXPECT_NEAR(signal_ratio(config, 2 * v_ref), std::pow(2.0, 1.2), 1e-12);  // Hertz F ~ v^{6/5}
  const double f_ref = hertz_peak_force(config.reference.body, v_ref);
  EXPECT_NEAR(signal_ratio(config, v_ref, 3.0 * f_ref), 3.0, 1e-12);      // a recorded peak force wins
  config.amplitude_law = AmplitudeLaw::energy;
  EXPECT_NEAR(signal_ratio(config, 2 * v_ref), 4.0, 1e-12);               // E ~ v^2
  const double e_ref = impact_energy(sphere_mass(config.reference.body), v_ref);
  EXPECT_NEAR(signal_ratio(config, v_ref, 0.0, 0.5 * e_ref), 0.5, 1e-12);  // a recorded energy wins
  config.amplitude_law = AmplitudeLaw::sqrt_energy;
  EXPECT_NEAR(signal_ratio(config, 2 * v_ref), 2.0, 1e-12);               // sqrt(E) ~ v
  // A heavier ball (double radius) at the reference speed: the energy law scales with mass (8x), the
  // Hertz peak-force law as R^2 (delta_max ~ (m/sqrt R)^{2/5} ~ R, F ~ sqrt(R) delta_max^{3/2}): 4x.
  ImpactList one;
  one.push_back(testing::reference_impact(0.0));
  config.body.radius_m *= 2.0;
  config.amplitude_law = AmplitudeLaw::energy;
  EXPECT_NEAR(prepare_sources(one, config).amplitude[0], 8.0, 1e-12);
  config.amplitude_law = AmplitudeLaw::sqrt_energy;
  EXPECT_NEAR(prepare_sources(one, config).amplitude[0], std::sqrt(8.0), 1e-12);
  config.amplitude_law = AmplitudeLaw::peak_force;
  EXPECT_NEAR(prepare_sources(one, config).amplitude[0], 4.0, 1e-12);
}

TEST(Model, ReferencePeakForceOfTheContactLawIsTheUnitScale) {
  // the drum gives the reference impact's peak force under its own (damped) law: an impact recording exactly
  // that force is scale 1; an impact without a recorded force at the reference speed is scaled by the same
  // law-to-elastic ratio, so it is scale 1 too (1e-12: rounding of the ratio and pow)
  AcousticsConfig config = testing::one_sensor_config();
  const double elastic = hertz_peak_force(config.reference.body, config.reference.speed_mps);
  config.reference.peak_force_N = 0.943 * elastic;
  const AmplitudeReference ref = amplitude_reference(config);
  EXPECT_EQ(ref.peak_force_N, 0.943 * elastic);
  EXPECT_NEAR(amplitude_scale(AmplitudeLaw::peak_force, ref, 1.2, 0.0, 0.943 * elastic), 1.0, 1e-12);
  EXPECT_NEAR(amplitude_scale(AmplitudeLaw::peak_force, ref, 1.2, 0.0, 0.0), 1.0, 1e-12);
  // the fast source kernel agrees
  ImpactList one;
  one.push_back(testing::reference_impact(0.0));
  EXPECT_NEAR(prepare_sources(one, config).amplitude[0], 1.0, 1e-12);
  // not given (0): the elastic Hertz peak of reference.body, as before
  config.reference.peak_force_N = 0.0;
  EXPECT_EQ(amplitude_reference(config).peak_force_N, elastic);
}

void expect_invalid(const AcousticsConfig& config, const std::string& fragment) {
  try {
    config.validate();
    ADD_FAILURE() << "no exception; expected one mentioning " << fragment;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
  }
}

TEST(Model, ValidateNamesTheField) {
  AcousticsConfig config = testing::one_sensor_config();
  EXPECT_NO_THROW(config.validate());
  AcousticsConfig c = config;
  c.modes[2].f_hz = 60e3;
  expect_invalid(c, "modes[2].f_hz");
  c = config;
  c.modes[1].beta_per_s = -1;
  expect_invalid(c, "modes[1].beta_per_s");
  c = config;
  c.sensors.push_back(c.sensors[0]);
  expect_invalid(c, "sensors[1].name");
  c = config;
  c.sensors[0].mount = SensorMount::plate;
  expect_invalid(c, "sensors[0].mount");
  c = config;
  c.sample_rate_hz = 44100.5;
  expect_invalid(c, "sample_rate_hz");
  c = config;
  c.method = SynthesisMethod::response;
  expect_invalid(c, "response_path");
  c = config;
  c.start_s = 1.0;
  c.end_s = 0.5;
  expect_invalid(c, "end_s");
  c = config;
  c.body.poisson_ratio = 0.7;
  expect_invalid(c, "body.poisson_ratio");
  EXPECT_THROW(parse_synthesis_method("fast"), std::invalid_argument);
  EXPECT_EQ(parse_synthesis_method("direct"), SynthesisMethod::direct);
  EXPECT_EQ(parse_amplitude_law(to_string(AmplitudeLaw::sqrt_energy)), AmplitudeLaw::sqrt_energy);
}

// The two angle wraps of model.hpp: wrap_angle is exact (std::remainder: the angle itself on [-pi, pi]),
// wrap_angle_half_open is the recorder's fmod(a + pi, 2 pi) - pi in [-pi, pi), whose shift by pi rounds. They
// are the same angle to rounding and not the same bits, which is why both stay (ARCHITECTURE.md).
TEST(Model, AngleWrapsAgreeToRoundingAndKeepTheirOwnBits) {
  constexpr double pi = std::numbers::pi;
  int differ = 0;
  for (double a = -40.0; a <= 40.0; a += 0.0137) {
    const double exact = wrap_angle(a), half_open = wrap_angle_half_open(a);
    EXPECT_EQ(exact, std::remainder(a, 2.0 * pi)) << a;
    EXPECT_LE(std::abs(exact), pi) << a;
    EXPECT_GE(half_open, -pi) << a;
    EXPECT_LT(half_open, pi) << a;
    EXPECT_NEAR(std::remainder(half_open - exact, 2.0 * pi), 0.0, 1e-14) << a;
    differ += half_open != exact;
  }
  EXPECT_EQ(wrap_angle(0.1), 0.1);  // unchanged on [-pi, pi]
  EXPECT_NE(wrap_angle_half_open(0.1), 0.1);  // (0.1 + pi) - pi rounds
  EXPECT_GT(differ, 0);
  EXPECT_EQ(wrap_angle_half_open(pi), -pi);  // half open: pi maps to -pi
}

}  // namespace
}  // namespace millsound::acoustics
