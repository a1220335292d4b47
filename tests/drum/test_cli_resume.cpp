// `millsound run --resume` through the real command line: a damaged or truncated checkpoint is refused with
// the file and what is wrong (exit 2, nothing written), and SIGINT end to end (exit 4, checkpoint, resume to
// a byte-identical impacts.csv).
#include <gtest/gtest.h>

#include "../common/test_util.hpp"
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

std::string read(const fs::path& p) { return millsound::testutil::read_file(p); }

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

TEST(CliResume, SigintWritesACheckpointAndResumeGivesTheIdenticalImpacts) {
  const fs::path scene = scene_file();
  const fs::path whole = scratch() / "whole", cut = scratch() / "cut";
  fs::remove_all(whole);
  fs::remove_all(cut);
  {
    const auto [code, err] = cli("run " + scene.string() + " --out " + whole.string() + " --quiet --threads 2");
    ASSERT_EQ(code, 0) << err;
  }
  // the interrupted run: a child process, SIGINT once its first snapshot shows that it is stepping
  const std::string cli_path = MILLSOUND_CLI, log = (scratch() / "cut.log").string();
  std::vector<std::string> args = {cli_path, "run", scene.string(), "--out", cut.string(), "--quiet", "--threads", "2"};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDERR_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, cli_path.c_str(), &fa, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  bool stepping = false;
  const auto t0 = std::chrono::steady_clock::now();
  while (!stepping && std::chrono::steady_clock::now() - t0 < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
    for (const auto& e : fs::directory_iterator(scratch()))
      if (e.path().filename().string().rfind(".cut.partial-", 0) == 0 && fs::exists(e.path() / "snapshots") &&
          !fs::is_empty(e.path() / "snapshots"))
        stepping = true;
  }
  ASSERT_TRUE(stepping) << "no snapshot within 20 s";
  ASSERT_EQ(::kill(pid, SIGINT), 0);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status)) << "killed by signal " << WTERMSIG(status);
  EXPECT_EQ(WEXITSTATUS(status), 4) << read(log);  // README: 4 = interrupted (resumable)
  EXPECT_NE(read(log).find("millsound run --resume " + cut.string()), std::string::npos) << read(log);
  EXPECT_TRUE(fs::exists(cut / "checkpoint" / "manifest.json"));
  for (const char* f : {"summary.json", "impacts.csv", "monitors.csv", "final.vtp", "spectrum.csv"}) EXPECT_FALSE(fs::exists(cut / f)) << f;
  EXPECT_FALSE(hidden_leftovers(cut));
  {
    const auto [code, err] = cli("run --resume " + cut.string() + " --quiet --threads 1");
    ASSERT_EQ(code, 0) << err;
  }
  const std::string a = read(whole / "impacts.csv"), b = read(cut / "impacts.csv");
  EXPECT_GT(a.size(), 200u);
  EXPECT_TRUE(a == b) << "impacts.csv differs after resume";
  EXPECT_TRUE(read(whole / "monitors.csv") == read(cut / "monitors.csv"));
  EXPECT_FALSE(fs::exists(cut / "checkpoint"));
  EXPECT_FALSE(hidden_leftovers(cut));
  fs::remove_all(whole);
  fs::remove_all(cut);
}
