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
