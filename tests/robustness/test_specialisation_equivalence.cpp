// Leaving out what a scene does not need must not change what it computes (issue 6): at the level of a whole
// run, switching impact recording or the AE sensors off gives bitwise the same mechanics. (Kernel variants vs
// the full model where the left-out term is zero are tested in tests/kernels: EachVariantEqualsFullModel...)
#include "millsound/drum/api.hpp"
#include "millsound/drum/scene.hpp"
#include "robustness_util.hpp"

namespace {

using namespace millsound::robustness;

nlohmann::json run_tiny(const ScratchDir& dir, const std::string& name, const std::vector<millsound::drum::Override>& sets) {
  millsound::RunOptions o;
  o.out_dir = dir / name;
  o.threads = 1;
  return millsound::run(millsound::drum::parse_scene(tiny_drum_scene(), "tiny.toml", sets), o);
}

const char* kMechanics[] = {"particles", "fill_level", "steps", "power_W", "torque_N_m", "kinetic_energy_J",
                            "bed_angular_velocity_rad_s"};

TEST(SpecialisationEquivalence, ImpactRecordingOffLeavesTheMechanicsBitwiseEqual) {
  ScratchDir dir;
  // long enough for the compacted bed to be set tumbling against the shell, so that impacts occur
  const std::vector<millsound::drum::Override> flow = {{"drum.rpm", "60"}, {"time.steady_s", "0.1"}, {"time.record_s", "0.05"}};
  auto with = [&](const char* enabled) { auto v = flow; v.push_back({"impacts.enabled", enabled}); return v; };
  const auto on = run_tiny(dir, "on", with("true"));
  const auto off = run_tiny(dir, "off", with("false"));
  for (const char* k : kMechanics) EXPECT_EQ(on.at(k), off.at(k)) << k;
  EXPECT_GT(on.at("onsets").get<long long>(), 0) << "the scene must produce impacts for the comparison to mean something";
  EXPECT_EQ(off.at("onsets").get<long long>(), 0);
}

TEST(SpecialisationEquivalence, SensorsOffLeaveImpactsAndMechanicsBitwiseEqual) {
  ScratchDir dir;
  const auto with = run_tiny(dir, "with", {{"impacts.enabled", "true"}, {"acoustics.sensors", "[{theta_rad = -1.5708}]"}});
  const auto without = run_tiny(dir, "without", {{"impacts.enabled", "true"}});
  for (const char* k : kMechanics) EXPECT_EQ(with.at(k), without.at(k)) << k;
  EXPECT_EQ(read_file(dir / "with" / "impacts.csv"), read_file(dir / "without" / "impacts.csv"));
  EXPECT_TRUE(with.contains("acoustics"));
  EXPECT_FALSE(without.contains("acoustics"));
}

}  // namespace
