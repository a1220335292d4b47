#pragma once
// Helpers of the robustness suite: scratch directories, running the real `millsound` executable, tiny scenes.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "../common/test_util.hpp"

namespace millsound::robustness {

namespace fs = std::filesystem;

/// A fresh empty directory per test (removed at the end), named after the running test.
class ScratchDir : public testutil::ScratchDir {
 public:
  ScratchDir() : testutil::ScratchDir("rb_" + test_name()) {}
  /// Names in the directory (hidden staging directories included), sorted.
  std::vector<std::string> entries() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(path())) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }

 private:
  static std::string test_name() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = info ? info->name() : "x";
    std::replace(name.begin(), name.end(), '/', '_');  // parameterised tests are named Suite/Name/0
    return name;
  }
};

inline void write_file(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary | std::ios::trunc);
  f << text;
}

inline std::string read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

struct CliResult {
  int exit_code = -1;  // 128 + signal when killed by a signal
  std::string out, err;
};

/// Runs `millsound ARGS` (args are passed to /bin/sh; quote paths with q()) with stdout/stderr captured;
/// `env` ("NAME=value ...") is set for that one command.
inline CliResult run_cli(const std::string& args, const fs::path& scratch, const std::string& env = "") {
  const fs::path out = scratch / ".stdout", err = scratch / ".stderr";
  const std::string cmd = (env.empty() ? std::string() : "env " + env + " ") + "'" + MILLSOUND_CLI + "' " + args + " >'" +
                          out.string() + "' 2>'" + err.string() + "' </dev/null";
  const int rc = std::system(cmd.c_str());
  CliResult r;
  r.exit_code = WIFEXITED(rc) ? WEXITSTATUS(rc) : 128 + (WIFSIGNALED(rc) ? WTERMSIG(rc) : 0);
  r.out = read_file(out);
  r.err = read_file(err);
  fs::remove(out);
  fs::remove(err);
  return r;
}

/// Shell-quotes a path.
inline std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// A drum scene small and soft enough to run end to end in well under a second: D = 0.12 m, L = 4 d,
/// FL 0.3 (about 70 balls of 12.7 mm), E = 1e8 Pa (Rayleigh time 0.3 ms, dt 60 us), 0.02 s per phase.
/// Impact recording is off (tests that need it pass --set impacts.enabled=true), so each test checks one thing.
inline std::string tiny_drum_scene(const std::string& extra = "") {
  return "[particles]\n"
         "diameter_m = 0.0127\n"
         "youngs_modulus_pa = 1e8\n"
         "[drum]\n"
         "diameter_m = 0.12\n"
         "fill_level = 0.3\n"
         "rpm = 30.0\n"
         "ramp_s = 0.01\n"
         "[time]\n"
         "settle_s = 0.02\n"
         "steady = \"fixed\"\n"
         "steady_s = 0.02\n"
         "record_s = 0.02\n"
         "[impacts]\n"
         "enabled = false\n"
         "[output]\n"
         "snapshots = false\n" +
         extra;
}

}  // namespace millsound::robustness
