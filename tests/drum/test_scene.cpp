// Scene parsing: defaults resolved, overrides, errors naming key/line/range, the generated key reference.
#include <gtest/gtest.h>

#include "../common/test_util.hpp"

#include <cmath>

#include "millsound/drum/scene.hpp"

using millsound::drum::parse_scene;
using millsound::drum::Scene;
using millsound::drum::SceneError;
using millsound::drum::SceneKind;
using millsound::drum::SteadyMode;

namespace {
std::string error_of(const std::string& text, const std::vector<millsound::drum::Override>& o = {}) {
  return millsound::testutil::error_of<SceneError>([&] { parse_scene(text, "s.toml", o); });
}
}  // namespace

TEST(Scene, DefaultsAreResolved) {
  const Scene s = parse_scene("", "dir/my_scene.toml");
  EXPECT_EQ(s.kind, SceneKind::drum);
  EXPECT_EQ(s.name, "my_scene");
  EXPECT_DOUBLE_EQ(s.drum.length_m, 4 * 0.0127);
  EXPECT_DOUBLE_EQ(s.wall.friction, s.particles.material.friction);
  // dt = 0.2 × Rayleigh time of a 12.7 mm Table-2 ball = 4.98e-6 s (anchor: 5e-6 s); 0.5% covers the rounding
  EXPECT_NEAR(s.time.dt_s, 4.98e-6, 0.005 * 4.98e-6);
  EXPECT_NEAR(s.time.skin_m, 2e-3, 1e-15);
  ASSERT_EQ(s.acoustics.modes.size(), 6u);  // paper Table 1
  EXPECT_DOUBLE_EQ(s.acoustics.modes[0].f_hz, 5810.0);
  EXPECT_DOUBLE_EQ(s.acoustics.modes[5].beta_per_s, 57.0);
}

TEST(Scene, WallInheritsOnlyMissingKeys) {
  const Scene s = parse_scene("[particles]\nfriction = 0.5\n[wall]\nrestitution = 0.7\n", "s.toml");
  EXPECT_DOUBLE_EQ(s.wall.friction, 0.5);
  EXPECT_DOUBLE_EQ(s.wall.restitution, 0.7);
  EXPECT_DOUBLE_EQ(s.particles.material.restitution, 0.9);
}

TEST(Scene, ParticleCountFormula) {
  // the anchor: N = FL·π(D/2)²·L·0.6/(πd³/6) = 9000·FL for D = 635 mm, L = 4d, d = 12.7 mm
  EXPECT_EQ(millsound::drum::fill_particle_count(parse_scene("[drum]\nfill_level = 0.35\n", "s")), 3150);
  EXPECT_EQ(millsound::drum::fill_particle_count(parse_scene("[drum]\nfill_level = 0.5\n", "s")), 4500);
}

TEST(Scene, OverridesParseAsToml) {
  const Scene s = parse_scene("[drum]\nrpm = 30\n", "s.toml",
                              {{"drum.rpm", "60"}, {"time.steady", "fixed"}, {"scene.name", "\"x y\""},
                               {"acoustics.sensors", "[{theta_rad = -1.5, mount = \"lab\"}]"}});
  EXPECT_DOUBLE_EQ(s.drum.rpm, 60.0);
  EXPECT_EQ(s.time.steady, SteadyMode::fixed);  // bare word -> string -> enum
  EXPECT_EQ(s.name, "x y");
  ASSERT_EQ(s.acoustics.sensors.size(), 1u);
  EXPECT_EQ(s.acoustics.sensors[0].mount, millsound::acoustics::SensorMount::lab);
  EXPECT_EQ(s.acoustics.sensors[0].name, "s0");
}

TEST(Scene, UnknownKeyNamesKeyLineAndAlternatives) {
  const std::string e = error_of("[drum]\nrpm = 30\nfil_level = 0.3\n");
  EXPECT_NE(e.find("s.toml:3:"), std::string::npos) << e;
  EXPECT_NE(e.find("drum.fil_level"), std::string::npos) << e;
  EXPECT_NE(e.find("fill_level"), std::string::npos) << e;  // lists the allowed keys
  EXPECT_NE(error_of("[drums]\nrpm = 3\n").find("unknown section"), std::string::npos);
  EXPECT_NE(error_of("[[acoustics.sensors]]\nangle = 1\n").find("acoustics.sensors[0].angle"), std::string::npos);
}

TEST(Scene, WrongTypeAndOutOfRange) {
  std::string e = error_of("[drum]\nrpm = \"fast\"\n");
  EXPECT_NE(e.find("s.toml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("drum.rpm: expected a number"), std::string::npos) << e;
  e = error_of("[drum]\nfill_level = 1.2\n");
  EXPECT_NE(e.find("drum.fill_level"), std::string::npos) << e;
  EXPECT_NE(e.find("0 < fill_level < 0.9"), std::string::npos) << e;
  e = error_of("[drum.lifters]\ncount = 2.5\n");
  EXPECT_NE(e.find("expected an integer"), std::string::npos) << e;
  e = error_of("[time]\nsteady = \"sometimes\"\n");
  EXPECT_NE(e.find("\"auto\" | \"fixed\""), std::string::npos) << e;
  e = error_of("", {{"drum.rpm", "-5"}});
  EXPECT_NE(e.find("command line '--set drum.rpm=-5'"), std::string::npos) << e;
  e = error_of("[particles]\ndiameter_m = 0.2\n");
  EXPECT_NE(e.find("D/4"), std::string::npos) << e;
  e = error_of("[particles.size_distribution]\ndiameters_m = [0.01, 0.012]\nfractions = [1.0]\n");
  EXPECT_NE(e.find("one fraction per diameter"), std::string::npos) << e;
}

TEST(Scene, MalformedTomlNamesLine) {
  const std::string e = error_of("[drum]\nrpm = = 3\n");
  EXPECT_NE(e.find("s.toml:2:"), std::string::npos) << e;
  EXPECT_NE(e.find("malformed TOML"), std::string::npos) << e;
}

TEST(Scene, ResolvedTomlRoundTrips) {
  const Scene a = parse_scene("[drum]\nrpm = 37.5\n[[acoustics.sensors]]\ntheta_rad = 0.3\n", "a.toml");
  const Scene b = parse_scene(millsound::drum::scene_to_toml(a), "b.toml");
  EXPECT_EQ(millsound::drum::scene_to_json(a).dump(), millsound::drum::scene_to_json(b).dump());
  const auto j = millsound::drum::scene_to_json(a);
  EXPECT_DOUBLE_EQ(j["drum"]["rpm"].get<double>(), 37.5);
  EXPECT_TRUE(j["wall"].contains("friction"));  // every resolved key, defaults included
  EXPECT_EQ(j["acoustics"]["modes"].size(), 6u);
}

TEST(Scene, ShippedScenesParse) {
  for (const char* name : {"paper", "quick", "plate_impact", "chung_ooi_test1", "chung_ooi_test4", "chung_ooi_test8"}) {
    const std::string path = std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/" + name + ".toml";
    EXPECT_NO_THROW(millsound::drum::load_scene(path)) << path;
  }
  const Scene p = millsound::drum::load_scene(std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/paper.toml");
  EXPECT_EQ(millsound::drum::fill_particle_count(p), 4500);
}

TEST(Scene, GravityAndSingleContactKeys) {
  // gravity is a vector for every scene (default -9.81 y); a drum's must point along -y
  const Scene d = parse_scene("", "d.toml");
  EXPECT_EQ(d.gravity_m_s2, (std::vector<double>{0.0, -9.81, 0.0}));
  EXPECT_NO_THROW(parse_scene("[scene]\ngravity_m_s2 = [0, -3.7, 0]\n", "mars.toml"));
  auto contains = [](const std::string& text, const std::string& part) { return text.find(part) != std::string::npos; };
  std::string e = error_of("[scene]\ngravity_m_s2 = [1, -9.81, 0]\n");
  EXPECT_TRUE(contains(e, "scene.gravity_m_s2") && contains(e, "along −y")) << e;
  e = error_of("[scene]\ngravity_m_s2 = [0, -9.81]\n");
  EXPECT_TRUE(contains(e, "expected 3 components")) << e;
  // the plate: incident angle in [0, 90), spin a 3-vector; a single-contact scene takes any gravity
  const Scene p = parse_scene("[scene]\nkind = \"plate_impact\"\ngravity_m_s2 = [0, 0, 0]\n[plate]\nincident_angle_deg = 45\nspin_rad_s = [0, 0, 100]\n", "p.toml");
  EXPECT_EQ(p.plate.incident_angle_deg, 45.0);
  EXPECT_EQ(p.plate.spin_rad_s[2], 100.0);
  e = error_of("[scene]\nkind = \"plate_impact\"\n[plate]\nincident_angle_deg = 90\n");
  EXPECT_TRUE(contains(e, "plate.incident_angle_deg") && contains(e, "< 90")) << e;
  // two spheres: sphere 2 defaults to the particles' diameter; they must approach; no sensors (no wall)
  const Scene c = parse_scene("[scene]\nkind = \"sphere_collision\"\n[collision]\nvelocity_1_mps = [0, -1, 0]\n", "c.toml");
  EXPECT_EQ(c.collision.diameter_2_m, c.particles.diameter_m);
  e = error_of("[scene]\nkind = \"sphere_collision\"\n[collision]\nvelocity_1_mps = [0, 1, 0]\n");
  EXPECT_TRUE(contains(e, "collision.velocity_1_mps") && contains(e, "do not approach")) << e;
  e = error_of("[scene]\nkind = \"sphere_collision\"\n[[acoustics.sensors]]\nname = \"x\"\n");
  EXPECT_TRUE(contains(e, "acoustics.sensors") && contains(e, "no wall")) << e;
  // a smaller sphere 2 sets the Rayleigh time step
  const Scene small = parse_scene("[scene]\nkind = \"sphere_collision\"\n[collision]\ndiameter_2_m = 0.00635\n", "c4.toml");
  EXPECT_NEAR(small.time.dt_s / d.time.dt_s, 0.5, 1e-12);
}

TEST(Scene, KeyReferenceIsCurrent) {
  // drum/SCENE_KEYS.md is generated by `millsound keys > drum/SCENE_KEYS.md`; regenerate it when this fails
  EXPECT_EQ(millsound::testutil::read_file(std::string(MILLSOUND_SOURCE_DIR) + "/drum/SCENE_KEYS.md"), millsound::drum::scene_keys_markdown());
}

// A periodic length the neighbour search cannot take (L < 2 (d_max + skin)) is the scene's error, named by its
// key with both ways out, not the engine's "EngineConfig.domain" message (a 25.4 mm class in paper.toml's
// L = 50.8 mm drum was refused so: 2 x (25.4 + 4) mm = 58.8 mm).
TEST(Scene, PeriodicLengthShorterThanTheNeighbourSearchNeedsNamesTheKey) {
  const std::string mixture = "[particles.size_distribution]\ndiameters_m = [0.0127, 0.0254]\nfractions = [0.5, 0.5]\n";
  const std::string e = error_of("[drum]\nlength_m = 0.0508\n" + mixture);
  EXPECT_TRUE(e.find("s.toml: drum.length_m") != std::string::npos && e.find("0.0588") != std::string::npos &&
              e.find("raise drum.length_m") != std::string::npos && e.find("lower time.skin_m") != std::string::npos) << e;
  EXPECT_EQ(error_of("[drum]\nlength_m = 0.0588\n" + mixture), "");  // exactly the bound: accepted
}
