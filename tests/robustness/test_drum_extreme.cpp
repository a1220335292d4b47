// Extreme drum conditions through millsound::run on tiny scenes (issue 6): FL 0.05 and 0.8, 100 rpm
// (centrifuging), real steel stiffness in the drum. Each either runs stably (finite summary, overlap guard
// silent) or stops at once with a SceneError/NumericalFailure naming the limit and the fix.
#include <cmath>
#include <numbers>

#include "millsound/drum/api.hpp"
#include "millsound/drum/scene.hpp"
#include "robustness_util.hpp"

namespace {

using namespace millsound::robustness;

millsound::drum::Scene tiny(const std::vector<millsound::drum::Override>& sets) {
  return millsound::drum::parse_scene(tiny_drum_scene(), "tiny.toml", sets);
}

nlohmann::json run_tiny(const ScratchDir& dir, const std::vector<millsound::drum::Override>& sets) {
  millsound::RunOptions o;
  o.out_dir = dir / "out";
  o.threads = 1;
  return millsound::run(tiny(sets), o);
}

bool all_numbers_finite(const nlohmann::json& j) {
  if (j.is_object() || j.is_array()) {
    for (const auto& v : j)
      if (!all_numbers_finite(v)) return false;
    return true;
  }
  return !j.is_number_float() || std::isfinite(j.get<double>());
}

TEST(DrumExtreme, VeryLowFillRunsStably) {
  // FL 0.05 in the 0.12 m drum: about a dozen balls sliding on a smooth shell
  ScratchDir dir;
  const auto s = run_tiny(dir, {{"drum.fill_level", "0.05"}});
  EXPECT_TRUE(all_numbers_finite(s));
  EXPECT_GT(s.at("particles").get<long long>(), 0);
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
}

TEST(DrumExtreme, VeryHighFillRunsOrIsRefusedNamingTheLimit) {
  ScratchDir dir;
  try {
    const auto s = run_tiny(dir, {{"drum.fill_level", "0.8"}});
    EXPECT_TRUE(all_numbers_finite(s));
    EXPECT_GT(s.at("fill_level").get<double>(), 0.5);
  } catch (const millsound::drum::SceneError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("drum.fill_level"), std::string::npos) << what;
    EXPECT_NE(what.find("lower"), std::string::npos) << "the fix is named: " << what;
    EXPECT_FALSE(fs::exists(dir / "out")) << "nothing half-written";
  }
}

TEST(DrumExtreme, CentrifugingAt100RpmRunsStably) {
  // 100 rpm in a 0.3 m drum is 1.14 x the critical speed 42.3/sqrt(D) = 77 rpm (Froude 1.68): the bed
  // centrifuges. The shell carries the balls, so the bed turns with it (rotation ratio near 1).
  ScratchDir dir;
  const auto s = run_tiny(dir, {{"drum.diameter_m", "0.3"}, {"drum.fill_level", "0.1"}, {"drum.rpm", "100"},
                                {"drum.ramp_s", "0.05"}, {"time.steady_s", "0.25"}, {"particles.friction", "0.6"}});
  EXPECT_TRUE(all_numbers_finite(s));
  EXPECT_GT(s.at("froude").get<double>(), 1.0);
  EXPECT_NEAR(s.at("froude").get<double>(), std::pow(100 * 2 * std::numbers::pi / 60, 2) * 0.15 / 9.81, 1e-9);
}

TEST(DrumExtreme, RealSteelStiffnessInTheDrum) {
  // E = 2.1e11 Pa shrinks dt with the Rayleigh time (x 1/sqrt(14)); the run is still stable.
  ScratchDir dir;
  const auto s = run_tiny(dir, {{"particles.youngs_modulus_pa", "2.1e11"}, {"time.settle_s", "0.01"},
                                {"time.steady_s", "0.005"}, {"time.record_s", "0.005"}, {"drum.ramp_s", "0.002"}});
  EXPECT_TRUE(all_numbers_finite(s));
  EXPECT_LT(s.at("dt_s").get<double>(), 2e-6);
}

TEST(DrumExtreme, TimeStepBeyondTheLimitIsRefusedBeforeAnyOutput) {
  ScratchDir dir;
  try {
    run_tiny(dir, {{"time.dt_rayleigh_fraction", "0.6"}});
    FAIL() << "dt = 0.6 T_R accepted";
  } catch (const millsound::drum::SceneError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("too large"), std::string::npos) << what;
    EXPECT_NE(what.find("dt_s"), std::string::npos) << what;
  }
  EXPECT_EQ(dir.entries(), std::vector<std::string>{}) << "no output or staging directory is left";
}

}  // namespace
