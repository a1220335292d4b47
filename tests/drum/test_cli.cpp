// The `millsound` command line: bad scenes exit 2 with a message naming the key and leave no output behind;
// --set overrides reach the run; `keys` prints the reference.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <nlohmann/json.hpp>

namespace fs = std::filesystem;

namespace {

struct Result {
  int code;
  std::string err;
};

fs::path scratch() {
  const fs::path p = fs::temp_directory_path() / ("millsound_test_cli_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

Result cli(const std::string& args) {
  const fs::path err = scratch() / "stderr.txt";
  const std::string cmd = std::string(MILLSOUND_CLI) + " " + args + " 2> " + err.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  std::ifstream in(err);
  std::stringstream ss;
  ss << in.rdbuf();
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, ss.str()};
}

fs::path write_scene(const std::string& name, const std::string& text) {
  const fs::path p = scratch() / name;
  std::ofstream(p) << text;
  return p;
}

bool leftovers(const fs::path& out) {
  if (fs::exists(out)) return true;
  std::string staging = ".";  // built by append: g++ 12 flags "." + string&& with a false -Wrestrict
  staging += out.filename().string();
  staging += ".partial";
  for (const auto& e : fs::directory_iterator(out.parent_path()))
    if (e.path().filename().string().rfind(staging, 0) == 0) return true;
  return false;
}

}  // namespace

TEST(Cli, BadScenesExit2AndLeaveNothing) {
  const fs::path out = scratch() / "out_bad";
  const struct {
    const char* text;
    const char* expect;
  } cases[] = {
      {"[drum]\nrpm = 30\nfil_level = 0.3\n", "drum.fil_level: unknown key"},
      {"[drum]\nrpm = \"fast\"\n", "drum.rpm: expected a number"},
      {"[drum]\nfill_level = 1.5\n", "0 < fill_level < 0.9"},
      {"[drum\nrpm = 3\n", "malformed TOML"},
  };
  for (const auto& c : cases) {
    const fs::path scene = write_scene("bad.toml", c.text);
    const Result r = cli("run " + scene.string() + " --out " + out.string() + " --quiet");
    EXPECT_EQ(r.code, 2) << c.text << r.err;
    EXPECT_NE(r.err.find("millsound: error: "), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("bad.toml:"), std::string::npos) << r.err;
    EXPECT_FALSE(leftovers(out));
  }
  // (an empty scene file is itself refused since issue 15, so the scene says what it is)
  const Result r = cli("run " + write_scene("ok.toml", "[drum]\nrpm = 30\n").string() + " --set drum.rpm=-1 --out " + out.string());
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--set drum.rpm=-1"), std::string::npos) << r.err;
  EXPECT_EQ(cli("run --no-such-flag").code, 2);
  EXPECT_EQ(cli("run /no/such/scene.toml --out " + out.string()).code, 2);
  EXPECT_FALSE(leftovers(out));
}

TEST(Cli, SetOverridesReachTheRun) {
  const fs::path out = scratch() / "out_plate";
  fs::remove_all(out);
  const std::string scene = std::string(MILLSOUND_SOURCE_DIR) + "/drum/scenes/plate_impact.toml";
  const Result r = cli("run " + scene + " --out " + out.string() + " --quiet --threads 1 --set plate.impact_speed_mps=0.6 --set acoustics.enabled=false");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_NEAR(j["impact_speed_mps"].get<double>(), 0.6, 0.006);
  EXPECT_DOUBLE_EQ(j["scene"]["plate"]["impact_speed_mps"].get<double>(), 0.6);
  EXPECT_FALSE(j["scene"]["acoustics"]["enabled"].get<bool>());
  // an existing, non-empty output directory is refused
  EXPECT_EQ(cli("run " + scene + " --out " + out.string() + " --quiet").code, 2);
  fs::remove_all(out);
}

TEST(Cli, KeysPrintsTheReference) {
  const fs::path o = scratch() / "keys.md";
  const int status = std::system((std::string(MILLSOUND_CLI) + " keys > " + o.string()).c_str());
  EXPECT_EQ(WEXITSTATUS(status), 0);
  std::ifstream in(o);
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("`drum.fill_level`"), std::string::npos);
}

TEST(Cli, BedsInAndOut) {
  // a bed that does not fit the scene: exit 2, file:line and the fix on stderr, nothing written
  const fs::path out = scratch() / "out_bed";
  fs::remove_all(out);
  const fs::path bad = scratch() / "far.data";
  std::ofstream(bad) << "t\n\n1 atoms\n1 atom types\n\nAtoms # sphere\n\n1 1 0.0127 7800 0 -0.5 0.01\n";
  const std::string small = "[particles]\nyoungs_modulus_pa = 1.5e8\n[drum]\ndiameter_m = 0.25\nfill_level = 0.35\n[time]\nsettle_s = 0.01\n"
                            "steady = \"fixed\"\nsteady_s = 0\nrecord_s = 0\n[impacts]\nenabled = false\n";
  const fs::path scene = write_scene("bed.toml", small);
  Result r = cli("run " + scene.string() + " --set drum.initial_state=" + bad.string() + " --out " + out.string() + " --quiet");
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("far.data:8: ball id 1"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside the shell"), std::string::npos) << r.err;
  EXPECT_FALSE(leftovers(out));
  // `millsound bed` converts a run's snapshot (final.vtp) into a data file a run starts from; a bad bed exits 2
  r = cli("run " + scene.string() + " --set output.beds=data --out " + out.string() + " --quiet --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(out / "settled.data") && fs::exists(out / "final.data"));
  const fs::path converted = scratch() / "from_vtp.data";
  r = cli("bed " + scene.string() + " --from " + (out / "final.vtp").string() + " --out " + converted.string());
  ASSERT_EQ(r.code, 0) << r.err;
  const fs::path again = scratch() / "again";
  fs::remove_all(again);
  r = cli("run " + scene.string() + " --set drum.initial_state=" + converted.string() + " --out " + again.string() + " --quiet --threads 1");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(std::ifstream(again / "summary.json"));
  const auto j0 = nlohmann::json::parse(std::ifstream(out / "summary.json"));
  EXPECT_EQ(j["particles"], j0["particles"]);
  EXPECT_EQ(j["bed"]["format"], "LAMMPS data file");
  r = cli("bed " + scene.string() + " --from " + bad.string() + " --out " + (scratch() / "no.data").string());
  EXPECT_EQ(r.code, 2);
  EXPECT_FALSE(fs::exists(scratch() / "no.data"));
  fs::remove_all(out);
  fs::remove_all(again);
}
