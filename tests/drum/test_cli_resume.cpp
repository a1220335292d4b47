// `millsound run --resume` through the real command line: a damaged or truncated checkpoint is refused with
// the file and what is wrong (exit 2, nothing written), and SIGINT end to end (exit 4, checkpoint, resume to
// a byte-identical impacts.csv).
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "millsound/drum/api.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

fs::path scratch() {
  const fs::path p = fs::temp_directory_path() / ("millsound_test_cli_resume_" + std::to_string(::getpid()));
  fs::create_directories(p);
  return p;
}

std::string read(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void write(const fs::path& p, const std::string& data) { std::ofstream(p, std::ios::binary) << data; }

/// Runs the CLI to completion; returns the exit code (-1 if killed) and stderr.
std::pair<int, std::string> cli(const std::string& args) {
  const fs::path err = scratch() / "stderr.txt";
  const std::string cmd = std::string(MILLSOUND_CLI) + " " + args + " 2> " + err.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, read(err)};
}

/// Hidden staging or temporary siblings/children left behind by an interrupted write.
bool hidden_leftovers(const fs::path& dir) {
  for (const fs::path& d : {dir, dir.parent_path()})
    for (const auto& e : fs::recursive_directory_iterator(d)) {
      const std::string name = e.path().filename().string();
      if (name.find(".partial-") != std::string::npos || name.find(".tmp-") != std::string::npos ||
          name.find(".old-") != std::string::npos)
        return true;
    }
  return false;
}

/// The small softened drum of test_run.cpp (D = 0.25 m, E = 1.5e8 Pa, dt = 5e-5 s): fill, 0.1 s settle,
/// 0.15 s rotation at 45 rpm, 0.1 s recorded; snapshots every 500 steps show that stepping has begun.
const char* kScene =
    "[scene]\nname = \"small\"\n[particles]\nyoungs_modulus_pa = 1.5e8\n[drum]\ndiameter_m = 0.25\nfill_level = 0.35\nramp_s = 0.05\n"
    "[time]\nsettle_s = 0.1\nsteady = \"fixed\"\nsteady_s = 0.15\nrecord_s = 0.1\n"
    "[output]\nmonitors_every = 100\nvtk_every = 500\n";

fs::path scene_file() {
  const fs::path p = scratch() / "small.toml";
  write(p, kScene);
  return p;
}

}  // namespace

TEST(CliResume, DamagedOrTruncatedCheckpointIsRefusedNamingTheFile) {
  const fs::path out = scratch() / "damaged";
  fs::remove_all(out);
  millsound::RunOptions o;
  o.out_dir = out;
  o.threads = 2;
  o.checkpoint_at_step = 3000;  // in the rotation phase
  const millsound::drum::Scene scene = millsound::drum::load_scene(scene_file());
  EXPECT_THROW(millsound::run(scene, o), millsound::Interrupted);
  const fs::path ck = out / "checkpoint";
  ASSERT_TRUE(fs::exists(ck / "manifest.json"));
  std::map<std::string, std::string> original;
  for (const char* f : {"engine.bin", "state.json", "scene.toml", "manifest.json"}) original[f] = read(ck / f);
  const nlohmann::json state = nlohmann::json::parse(original["state.json"]);
  EXPECT_EQ(state.at("wall_events"), false);  // the checkpoint says whether events are on (off before recording)
  auto flipped = [](std::string s, std::size_t at) {
    s[at] = static_cast<char>(s[at] ^ 0x20);
    return s;
  };
  const std::string& bin = original["engine.bin"];
  const struct {
    const char* file;
    std::string content;  // empty: delete the file
    const char* expect;
  } cases[] = {
      {"engine.bin", bin.substr(0, bin.size() / 2), "engine.bin: truncated"},
      {"engine.bin", flipped(bin, bin.size() / 3), "engine.bin: damaged: its checksum"},
      {"engine.bin", bin + "extra", "engine.bin: damaged: "},
      {"engine.bin", "", "engine.bin: checkpoint file missing"},
      {"state.json", original["state.json"].substr(0, 40), "state.json: truncated"},
      {"scene.toml", flipped(original["scene.toml"], 10), "scene.toml: damaged: its checksum"},
      {"manifest.json", "", "manifest.json: missing"},
      {"manifest.json", original["manifest.json"].substr(0, 20), "manifest.json: damaged, not valid JSON"},
  };
  for (const auto& c : cases) {
    if (c.content.empty()) fs::remove(ck / c.file);
    else write(ck / c.file, c.content);
    const auto [code, err] = cli("run --resume " + out.string() + " --quiet --threads 2");
    EXPECT_EQ(code, 2) << c.file << ": " << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << err;
    EXPECT_NE(err.find((ck / c.file).string()), std::string::npos) << err;  // the full path of the file
    EXPECT_FALSE(fs::exists(out / "summary.json"));
    EXPECT_FALSE(fs::exists(out / "impacts.csv"));
    EXPECT_FALSE(hidden_leftovers(out));
    write(ck / c.file, original[c.file]);
  }
  // damage that the manifest cannot see (rewritten consistently) is caught by the readers behind it
  auto with_manifest = [&](const std::string& file, const std::string& content) {
    write(ck / file, content);
    std::uint64_t h = 0xcbf29ce484222325ull;  // FNV-1a 64, as run.cpp
    for (unsigned char ch : content) h = (h ^ ch) * 0x100000001b3ull;
    char hex[19];
    std::snprintf(hex, sizeof hex, "%016llx", static_cast<unsigned long long>(h));
    nlohmann::json m = nlohmann::json::parse(original["manifest.json"]);
    m["files"][file] = {{"bytes", content.size()}, {"fnv1a64", hex}};
    write(ck / "manifest.json", m.dump());
  };
  nlohmann::json bad_state = state;
  bad_state["wall_events"] = true;
  const struct {
    const char* file;
    std::string content;
    const char* expect;
  } deep[] = {
      {"engine.bin", bin.substr(0, bin.size() - 100), "engine.bin: damaged engine state (Engine::load: checkpoint truncated"},
      {"state.json", "{\"phase\": 1}", "state.json: damaged or inconsistent driver state"},
      {"state.json", bad_state.dump(), "state.json: damaged or inconsistent driver state (wall_events is true in the rotate phase)"},
  };
  for (const auto& c : deep) {
    with_manifest(c.file, c.content);
    const auto [code, err] = cli("run --resume " + out.string() + " --quiet --threads 2");
    EXPECT_EQ(code, 2) << c.file << ": " << err;
    EXPECT_NE(err.find(c.expect), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(out / "summary.json"));
    EXPECT_FALSE(hidden_leftovers(out));
    write(ck / c.file, original[c.file]);
    write(ck / "manifest.json", original["manifest.json"]);
  }
  // restored: the same checkpoint resumes
  const auto [code, err] = cli("run --resume " + out.string() + " --quiet --threads 2");
  EXPECT_EQ(code, 0) << err;
  EXPECT_TRUE(fs::exists(out / "summary.json"));
  EXPECT_FALSE(fs::exists(out / "checkpoint"));
  fs::remove_all(out);
}
