// The exit-code and message contract of every command (issue 15): a table of bad inputs per command, each run
// through the real `millsound` executable. Each row checks the documented exit code (2 bad usage or input,
// 3 numerical failure), fragments of the message (the bad thing as typed, the allowed values in words, the
// closest valid name), and that nothing was written: the scratch directory holds exactly the row's inputs.
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <regex>
#include <set>
#include <sstream>

#include "millsound/acoustics/signal.hpp"
#include "millsound/acoustics/signal_io.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/suggest.hpp"

#include "robustness_util.hpp"

namespace {

using namespace millsound::robustness;
using millsound::testutil::contains;

/// A 5 kHz tone decaying at 300 /s (0.1 s at 48 kHz), or white noise, as a float WAV.
void write_wav(const fs::path& p, bool noise) {
  millsound::acoustics::Signal s;
  s.sample_rate_hz = 48000.0;
  s.samples = 4800;
  s.channels = {"ch0"};
  s.data.resize(s.samples);
  std::mt19937 rng(7);
  std::normal_distribution<double> white(0.0, 0.3);
  for (std::size_t n = 0; n < s.samples; ++n) {
    const double t = static_cast<double>(n) / s.sample_rate_hz;
    s.data[n] = noise ? white(rng) : 0.8 * std::exp(-300.0 * t) * std::sin(2.0 * 3.14159265358979 * 5000.0 * t + 0.3);
  }
  millsound::acoustics::write_signal_wav(p, s);
}

const std::string kSensor = "[[acoustics.sensors]]\nname = \"bottom\"\ntheta_rad = -1.5707963267948966\n";
const std::string kImpacts = "t_s,theta_rad,axial_m,vn_mps,counted\n0.01,0,0,1.0,1\n0.02,1,0,0.05,0\n0.03,2,0,1.2,1\n";

struct Case {
  const char* name;
  std::function<void(const ScratchDir&)> setup;  ///< writes the row's inputs
  std::string args;                              ///< "{D}" = the scratch directory
  int exit_code;
  std::vector<std::string> fragments;            ///< each must appear on stderr
  std::vector<std::string> absent = {};          ///< none may appear on stderr
};

std::string expand(std::string args, const fs::path& dir) {
  for (std::size_t at; (at = args.find("{D}")) != std::string::npos;) args.replace(at, 3, dir.string());
  return args;
}

void scene(const ScratchDir& d, const std::string& extra = "") { write_file(d / "scene.toml", tiny_drum_scene(extra)); }

const std::vector<Case>& cases() {
  static const std::vector<Case> table = {
      // run
      {"RunDirectoryAsScene", [](const ScratchDir& d) { fs::create_directory(d / "sdir"); }, "run {D}/sdir -q --out {D}/out", 2,
       {"sdir: is a directory, not a scene file"}},
      {"RunEmptySceneFile", [](const ScratchDir& d) { write_file(d / "empty.toml", ""); }, "run {D}/empty.toml -q --out {D}/out", 2,
       {"empty.toml: the scene file is empty"}},
      {"RunCommentsOnlyScene", [](const ScratchDir& d) { write_file(d / "c.toml", "# a scene to come\n\n"); }, "run {D}/c.toml -q --out {D}/out", 2,
       {"the scene file is empty"}},
      {"RunZeroBallsFixedSteady", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml -q --out {D}/out --set drum.fill_level=0.0001", 2,
       {"command line '--set drum.fill_level=0.0001': drum.fill_level:", "gives 0 ball(s)", "at least 10 balls"}},
      {"RunZeroBallsAutoSteady", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml -q --out {D}/out --set drum.fill_level=0.0001 --set time.steady=auto", 2,
       {"drum.fill_level:", "at least 10 balls"}, {"no steady state"}},
      {"RunTooFewPinnedBalls", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set drum.particle_count=3", 2,
       {"drum.particle_count:", "3 ball(s)"}},
      {"RunUnknownKeySuggestsTheClosest", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set drum.rmp=45", 2,
       {"command line '--set drum.rmp=45'", "did you mean `drum.rpm`?"}},
      {"RunUnknownKeyInTheFile", [](const ScratchDir& d) { write_file(d / "s.toml", "[drum]\nfill_levle = 0.3\n"); },
       "run {D}/s.toml -q --out {D}/out", 2, {"s.toml:2:", "did you mean `drum.fill_level`?"}},
      {"RunUnknownSectionSuggestsTheClosest", [](const ScratchDir& d) { write_file(d / "s.toml", "[drun]\nrpm = 45\n"); },
       "run {D}/s.toml -q --out {D}/out", 2, {"unknown section", "did you mean `drum`?"}},
      {"RunBadSetIsBlamedOnTheSet", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml -q --out {D}/out --set particles.diameter_m=0.05", 2,
       {"command line '--set particles.diameter_m=0.05': particles.diameter_m:", "need d < D/4"}, {"scene.toml"}},
      {"RunThreadsInWords", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --threads -1", 2,
       {"--threads", "expected a whole number >= 0, got '-1'"}, {"179769", "not in range"}},
      {"RunRecordingWindowAboveTheSignalLimit", [](const ScratchDir& d) { scene(d, kSensor); },
       "run {D}/scene.toml -q --out {D}/out --set time.record_s=1000 --set acoustics.sample_rate_hz=2e5", 2,
       {"command line '--set time.record_s=1000': time.record_s:", "is above the limit of 100000000"}},
      {"RunResumeRefusesAnotherOut", [](const ScratchDir& d) { fs::create_directory(d / "ck"); }, "run --resume {D}/ck --out {D}/elsewhere", 2,
       {"--resume", "drop --out"}},
      {"RunResponseWithoutFile", [](const ScratchDir& d) { scene(d, kSensor); },
       "run {D}/scene.toml -q --out {D}/out --set acoustics.method=response", 2, {"command line '--set acoustics.method=response': acoustics.method:", "acoustics.response_file"}},
      // the command itself
      {"UnknownCommandSuggestsTheClosest", [](const ScratchDir&) {}, "rn", 2, {"unknown command 'rn'", "did you mean `run`?", "commands: run, synth"},
       {"A subcommand is required"}},
      {"UnknownCommandFarFromAll", [](const ScratchDir&) {}, "frobnicate", 2, {"unknown command 'frobnicate'; commands:"}, {"did you mean"}},
      // synth
      {"SynthResponseNamesTheSceneKey", [](const ScratchDir& d) { write_file(d / "impacts.csv", kImpacts); },
       "synth {D}/impacts.csv --method response --out {D}/out", 2,
       {"command line '--method response'", "acoustics.response_file"}, {"response_path"}},
      {"SynthWindowAboveTheLimit", [](const ScratchDir& d) { write_file(d / "impacts.csv", kImpacts); },
       "synth {D}/impacts.csv --start 0 --end 1e6 --out {D}/out --set 'acoustics.sensors=[{name=\"b\",theta_rad=0.0}]'", 2,
       {"above the limit of 1e+08", "shorten the window"}, {"bad_alloc"}},
      {"SynthEndBeforeStart", [](const ScratchDir& d) { write_file(d / "impacts.csv", kImpacts); },
       "synth {D}/impacts.csv --start 1 --end 0.5 --out {D}/out", 2, {"--end", "must be after --start"}},
      // calibrate
      {"CalibrateMissingFile", [](const ScratchDir&) {}, "calibrate {D}/none.wav --out {D}/out", 2, {"none.wav", "does not exist"}},
      {"CalibrateEmptyFile", [](const ScratchDir& d) { write_file(d / "e.wav", ""); }, "calibrate {D}/e.wav --out {D}/out", 2, {"e.wav"}},
      {"CalibrateNotAWav", [](const ScratchDir& d) { write_file(d / "t.wav", "this is text, not audio\n"); },
       "calibrate {D}/t.wav --out {D}/out", 2, {"t.wav"}},
      {"CalibrateTruncatedWav",
       [](const ScratchDir& d) {
         write_wav(d / "full.wav", false);
         const std::string bytes = read_file(d / "full.wav");
         write_file(d / "cut.wav", bytes.substr(0, 1000));
         fs::remove(d / "full.wav");
       },
       "calibrate {D}/cut.wav --out {D}/out", 2, {"cut.wav' is truncated", "the file holds"}},
      {"CalibrateWhiteNoiseLeavesTheBound", [](const ScratchDir& d) { write_wav(d / "noise.wav", true); },
       "calibrate {D}/noise.wav --out {D}/out", 3, {"noise.wav", "residual_rel", "--max-residual", "nothing written"}},
      {"CalibrateModesInWords", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --modes 0",
       2, {"--modes", "expected a whole number >= 1, got '0'"}},
      // report
      {"ReportEmptyDirectory", [](const ScratchDir& d) { fs::create_directory(d / "sw"); }, "report {D}/sw --no-plots", 2,
       {"no finished condition", "millsound sweep"}},
      {"ReportRunDirectory", [](const ScratchDir& d) {
         fs::create_directory(d / "run");
         write_file(d / "run" / "summary.json", "{\"kind\": \"drum\", \"e80_J\": 1e-4}\n");
       },
       "report {D}/run --no-plots", 2, {"one run's summary.json, not a sweep"}},
      {"ReportMissingDirectory", [](const ScratchDir&) {}, "report {D}/nowhere --no-plots", 2, {"nowhere", "no such file or directory"}},
      // predict
      {"PredictPlateSummary",
       [](const ScratchDir& d) {
         fs::copy_file(fs::path(MILLSOUND_SOURCE_DIR) / "drum/study/report/paper_sweep/eq6_fit.json", d / "fit.json");
         write_file(d / "summary.json", "{\"kind\": \"plate_impact\", \"peak_force_N\": 870.0}\n");
       },
       "predict {D}/fit.json {D}/summary.json", 2, {"summary.json", "\"plate_impact\" run's summary", "drum run's summary.json"}},
      {"PredictMissingFit", [](const ScratchDir&) {}, "predict {D}/fit.json {D}", 2, {"fit.json", "no such file"}},
      // sweep: every condition is checked before the first runs
      {"SweepBadGridValueBeforeAnyRun",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.fill_level\" = [0.3, 0.0001]\n");
       },
       "sweep {D}/sw.toml --out {D}/out -q", 2, {"1 of 2 condition(s) refused before any runs", "sw.toml: [grid] drum.fill_level = 1e-04",
                                                  "at least 10 balls"}},
      {"SweepMisspeltGridKey",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.rmp\" = [30.0, 45.0]\n");
       },
       "sweep {D}/sw.toml --out {D}/out -q", 2, {"[grid] drum.rmp = 30", "did you mean `drum.rpm`?"}},
      {"SweepJobsInWords", [](const ScratchDir& d) { scene(d); write_file(d / "sw.toml", "scene = \"scene.toml\"\n"); },
       "sweep {D}/sw.toml --out {D}/out --jobs 0", 2, {"--jobs", "expected a whole number >= 1, got '0'"}},
  };
  return table;
}

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }  // ctest lists the row by its name

class CliContract : public ::testing::TestWithParam<Case> {};

TEST_P(CliContract, ExitCodeMessageAndNothingWritten) {
  const Case& c = GetParam();
  ScratchDir dir;
  c.setup(dir);
  const std::vector<std::string> inputs = dir.entries();
  const CliResult r = run_cli(expand(c.args, dir.path()), dir.path());
  EXPECT_EQ(r.exit_code, c.exit_code) << r.err;
  EXPECT_TRUE(contains(r.err, "millsound: error: ")) << r.err;
  for (const auto& f : c.fragments) EXPECT_TRUE(contains(r.err, f)) << "missing '" << f << "' in: " << r.err;
  for (const auto& f : c.absent) EXPECT_FALSE(contains(r.err, f)) << "unexpected '" << f << "' in: " << r.err;
  EXPECT_EQ(dir.entries(), inputs) << "something was written (or a staging directory left): " << r.err;
}

INSTANTIATE_TEST_SUITE_P(EveryCommand, CliContract, ::testing::ValuesIn(cases()),
                         [](const ::testing::TestParamInfo<Case>& info) { return std::string(info.param.name); });

TEST(DidYouMean, ClosestNameWithinATypo) {
  using millsound::drum::closest_match;
  EXPECT_EQ(millsound::drum::edit_distance("rmp", "rpm"), 1u) << "a swap of neighbours is one edit";
  EXPECT_EQ(millsound::drum::edit_distance("kitten", "sitting"), 3u);
  EXPECT_EQ(closest_match("rmp", {"diameter_m", "rpm", "ramp_s"}), "rpm");
  EXPECT_EQ(closest_match("fill_levle", {"fill_level", "rpm"}), "fill_level");
  EXPECT_EQ(closest_match("frobnicate", {"run", "synth", "sweep"}), "") << "nothing close: no suggestion";
  EXPECT_EQ(closest_match("RUN", {"run"}), "run") << "case-insensitive";
}

TEST(StaleStaging, DirectoriesOfDeadProcessesAreRemovedLiveOnesKept) {
  ScratchDir dir;
  // pid 2^22 + 1 is above Linux's pid_max limit (4194304), so no process has it; our own pid is alive
  const fs::path dead = dir / ".out.partial-4194305-0", live = dir / (".out.partial-" + std::to_string(::getpid()) + "-99"),
                 other = dir / ".other.partial-4194305-0";
  for (const auto& p : {dead, live, other}) fs::create_directories(p / "checkpoint");
  const auto removed = millsound::drum::remove_stale_staging(dir / "out");
  ASSERT_EQ(removed.size(), 1u);
  EXPECT_FALSE(fs::exists(dead));
  EXPECT_TRUE(fs::exists(live)) << "a live process's staging directory is never touched";
  EXPECT_TRUE(fs::exists(other)) << "only the target's own staging directories";
}

}  // namespace

namespace {

/// The long options of `millsound CMD --help` (the Options section's lines) or of a README usage text.
std::set<std::string> options_in(const std::string& text, bool help) {
  std::set<std::string> out;
  const std::regex line_opt(R"(^\s+(?:-[A-Za-z],)?(--[a-z][a-z-]*))"), any_opt(R"(--[a-z][a-z-]*)");
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (help) {
      std::smatch m;
      if (std::regex_search(line, m, line_opt) && m[1] != "--help") out.insert(m[1]);
    } else {
      for (auto it = std::sregex_iterator(line.begin(), line.end(), any_opt); it != std::sregex_iterator(); ++it) out.insert(it->str());
    }
  }
  return out;
}

TEST(CliHelp, CommandsTableAndEveryHelpAgree) {
  const std::string readme = read_file(fs::path(MILLSOUND_SOURCE_DIR) / "README.md");
  ScratchDir dir;
  for (const std::string cmd : {"run", "synth", "calibrate", "sweep", "report", "windows", "predict", "convergence", "keys", "bed", "validate"}) {
    const std::size_t at = readme.find("| `millsound " + cmd + (cmd == "keys" ? "`" : " "));
    ASSERT_NE(at, std::string::npos) << "README's commands table has no row for " << cmd;
    const std::size_t end = readme.find("` |", at);
    const std::string usage = readme.substr(at, end - at);
    const CliResult r = run_cli(cmd + " --help", dir.path());
    ASSERT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(options_in(r.out, true), options_in(usage, false)) << cmd << ": README usage '" << usage << "' vs --help:\n" << r.out;
  }
}

TEST(CliHelp, DefaultsAreShown) {
  ScratchDir dir;
  const CliResult r = run_cli("run --help", dir.path());
  EXPECT_TRUE(std::regex_search(r.out, std::regex(R"(--threads[^\n]*=0 )"))) << r.out;
  const CliResult c = run_cli("calibrate --help", dir.path());
  EXPECT_TRUE(std::regex_search(c.out, std::regex(R"(--modes[^\n]*=6 )"))) << c.out;
  EXPECT_TRUE(std::regex_search(c.out, std::regex(R"(--max-residual[^\n]*=0\.5 )"))) << c.out;
}

}  // namespace

// ---- long runs and the terminal ---------------------------------------------------------------------------
namespace {

/// Starts `millsound ARGS...` with stdout/stderr in files (no terminal); returns its pid.
pid_t start_cli(const std::vector<std::string>& args, const fs::path& err_file) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    std::vector<char*> argv;
    std::string exe = MILLSOUND_CLI;
    argv.push_back(exe.data());
    std::vector<std::string> copy = args;
    for (auto& a : copy) argv.push_back(a.data());
    argv.push_back(nullptr);
    FILE* err = std::fopen(err_file.c_str(), "w");
    if (err) ::dup2(::fileno(err), STDERR_FILENO);
    FILE* out = std::fopen("/dev/null", "w");
    if (out) ::dup2(::fileno(out), STDOUT_FILENO);
    ::execv(exe.c_str(), argv.data());
    ::_exit(127);
  }
  return pid;
}

/// Waits up to `seconds` for `text` to appear in the file.
bool wait_for_text(const fs::path& file, const std::string& text, double seconds) {
  for (int i = 0; i < static_cast<int>(seconds * 20); ++i) {
    if (contains(read_file(file), text)) return true;
    ::usleep(50000);
  }
  return false;
}

/// Waits for the child to exit; returns its exit code (128 + signal when killed), -1 on timeout (then kills it).
int wait_exit(pid_t pid, double seconds, double* took_s = nullptr) {
  for (int i = 0; i < static_cast<int>(seconds * 20); ++i) {
    int status = 0;
    if (::waitpid(pid, &status, WNOHANG) == pid) {
      if (took_s) *took_s = i / 20.0;
      return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    }
    ::usleep(50000);
  }
  ::kill(pid, SIGKILL);
  ::waitpid(pid, nullptr, 0);
  return -1;
}

/// Shell-quotes a path (appending: g++ 12 flags `"'" + string&&` with a false -Wrestrict at -O2).
std::string quoted(const fs::path& p) {
  std::string s = "'";
  s += p.string();
  s += "'";
  return s;
}

std::vector<std::string> staging_dirs(const fs::path& dir) {
  std::vector<std::string> v;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().filename().string().find(".partial-") != std::string::npos) v.push_back(e.path().filename().string());
  return v;
}

// the 0.3 m quick drum's fill (1000+ balls, tens of thousands of steps) lasts seconds even on an idle machine
std::vector<std::string> long_fill_args(const fs::path& out) {
  return {"run", "--threads", "1", "--out", out.string(), "--set", "output.snapshots=false"};
}

}  // namespace

TEST(RunTerminal, ProgressLinesWithoutATerminal) {
  ScratchDir dir;
  scene(dir);
  const CliResult r = run_cli("run " + quoted(dir / "scene.toml") + " --threads 1 --out " + quoted(dir / "out"), dir.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
  for (const char* phase : {"millsound: fill ", "millsound: settle", "millsound: rotate", "millsound: record", "millsound: done"})
    EXPECT_TRUE(contains(r.err, phase)) << "no progress line for '" << phase << "' in:\n" << r.err;
  EXPECT_TRUE(contains(r.err, "particle-steps/s")) << r.err;
  EXPECT_TRUE(contains(r.err, "ETA")) << r.err;
  EXPECT_FALSE(contains(r.err, "\r")) << "no bar redraws in a log file";
}

TEST(RunTerminal, SignalDuringTheFillStopsItPromptlyWithNothingWritten) {
  ScratchDir dir;
  const pid_t pid = start_cli(long_fill_args(dir / "out"), dir / "err.txt");
  ASSERT_TRUE(wait_for_text(dir / "err.txt", "millsound: fill", 120.0)) << read_file(dir / "err.txt");
  ::kill(pid, SIGINT);
  double took = 0.0;
  const int code = wait_exit(pid, 60.0, &took);
  const std::string err = read_file(dir / "err.txt");
  if (contains(err, "millsound: settle")) GTEST_SKIP() << "the fill ended before the signal arrived (machine too fast)";
  EXPECT_EQ(code, 4) << err;
  EXPECT_TRUE(contains(err, "interrupted during the fill")) << err;
  EXPECT_LT(took, 10.0) << "the signal took effect only after " << took << " s";
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_TRUE(staging_dirs(dir.path()).empty());
}

TEST(RunTerminal, SecondSignalStopsAtOnceAndTheNextRunRemovesTheStagingDirectory) {
  ScratchDir dir;
  const pid_t pid = start_cli(long_fill_args(dir / "out"), dir / "err.txt");
  ASSERT_TRUE(wait_for_text(dir / "err.txt", "millsound: fill", 120.0)) << read_file(dir / "err.txt");
  ::kill(pid, SIGINT);
  ::kill(pid, SIGINT);
  const int code = wait_exit(pid, 30.0);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_EQ(code, 4) << err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing half-written";
  EXPECT_FALSE(fs::exists(dir / "out" / "checkpoint"));
  // whatever the second signal left (its hidden staging directory) goes with the next run into the same --out
  scene(dir);
  const CliResult r = run_cli("run " + quoted(dir / "scene.toml") + " -q --threads 1 --out " + quoted(dir / "out"), dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(staging_dirs(dir.path()).empty()) << "stale staging directory left";
}
