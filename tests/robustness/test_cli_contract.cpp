// The exit-code and message contract of every command (issue 15): a table of bad inputs per command, each run
// through the real `millsound` executable. Each row checks the documented exit code (2 bad usage or input,
// 3 numerical failure), fragments of the message (the bad thing as typed, the allowed values in words, the
// closest valid name), and that nothing was written: the scratch directory holds exactly the row's inputs.
#include <pty.h>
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
#include "millsound/drum/api.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/output_size.hpp"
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
  std::string env = {};                          ///< environment of the command ("NAME=value")
};

std::string expand(std::string args, const fs::path& dir) {
  for (std::size_t at; (at = args.find("{D}")) != std::string::npos;) args.replace(at, 3, dir.string());
  return args;
}

void scene(const ScratchDir& d, const std::string& extra = "") { write_file(d / "scene.toml", tiny_drum_scene(extra)); }

/// A finished two-condition sweep of the tiny drum (N30rpm, N45rpm; the sweep's default sensor `bottom`) in d/sw.
void finished_sweep(const ScratchDir& d) {
  scene(d);
  write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.rpm\" = [30.0, 45.0]\n");
  const CliResult r = run_cli("sweep " + (d / "sw.toml").string() + " -q --threads 1 --out " + (d / "sw").string(), d.path());
  ASSERT_EQ(r.exit_code, 0) << r.err;
}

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
      // refused before the first step (no progress line: the run never started) what a run met only once started
      {"RunModeAboveTheNyquistFrequency", [](const ScratchDir& d) { scene(d, kSensor); },
       "run {D}/scene.toml --out {D}/out --set acoustics.sample_rate_hz=10000", 2,
       {"command line '--set acoustics.sample_rate_hz=10000'", "acoustics.modes[0].f_hz = 5810", "Nyquist"}, {"millsound: fill"}},
      {"RunResponseFileMissing", [](const ScratchDir& d) { scene(d, kSensor); },
       "run {D}/scene.toml --out {D}/out --set acoustics.method=response --set acoustics.response_file={D}/none.wav", 2,
       {"acoustics.response_file:", "none.wav"}, {"millsound: fill"}},
      {"RunResponseAtAnotherRate", [](const ScratchDir& d) { scene(d, kSensor); write_wav(d / "ir.wav", false); },
       "run {D}/scene.toml --out {D}/out --set acoustics.method=response --set acoustics.response_file={D}/ir.wav", 2,
       {"acoustics.response_file:", "sampled at 48000", "acoustics.sample_rate_hz = 100000"}, {"millsound: fill"}},
      {"RunTimeStepAboveTheStableLimit", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml --out {D}/out --set time.dt_s=1e-3", 2,
       {"command line '--set time.dt_s=1e-3': time.dt_s: the DEM engine refuses", "too large", "the limit is"}, {"millsound: fill"}},
      {"RunTimeStepFractionAboveTheLimit", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml --out {D}/out --set time.dt_rayleigh_fraction=0.5", 2,
       {"'--set time.dt_rayleigh_fraction=0.5': time.dt_rayleigh_fraction:", "max_dt_rayleigh_fraction (0.25)"}, {"millsound: fill"}},
      {"RunMeansWindowLongerThanTheRun", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml --out {D}/out --set 'output.means_window_s=[0.0, 5.0]'", 2,
       {"output.means_window_s:", "the run turns 0.04 s"}, {"millsound: fill"}},
      {"RunLiftersTooCloseForTheBalls", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml --out {D}/out --set drum.lifters.count=12 --set drum.lifters.height_m=0.01 --set drum.lifters.width_m=0.01", 2,
       {"drum.lifters.count", "closer than two particle diameters"}, {"millsound: fill"}},
      // outputs the disk cannot hold: MILLSOUND_FREE_BYTES stands in for the free space (README "Limits")
      {"RunOutputsAboveTheFreeSpace", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml --out {D}/out --set output.vtk_every=1", 2,
       {"this run would write about", "snapshots", "0.002 GB free", "free space / 1.25", "output.vtk_every"}, {"millsound: fill"},
       "MILLSOUND_FREE_BYTES=2e6"},
      {"SweepOutputsAboveTheFreeSpace",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[set]\n\"output.vtk_every\" = 10\n[grid]\n\"drum.rpm\" = [30.0, 45.0]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2, {"the 2 condition(s) to run would write about", "snapshots", "--shard"}, {"running"},
       "MILLSOUND_FREE_BYTES=1e5"},
      {"SweepJobsAboveTheMemoryLimit",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.rpm\" = [30.0, 45.0, 60.0]\n");
       },
       "sweep {D}/sw.toml --out {D}/out --jobs 2", 2,
       {"--jobs 2 runs 2 conditions at once", "GB together", "above the limit of 80 % of this machine's memory", "lower --jobs"}, {"running"},
       "MILLSOUND_MEMORY_BYTES=1.5e5"},
      // issue 15, second round: more bad inputs of the same kinds, across the commands
      {"RunSetWithoutEquals", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set drum.rpm", 2,
       {"command line '--set drum.rpm': expected section.key=value"}},
      {"RunEnumValueInWords", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set time.steady=automatic", 2,
       {"'--set time.steady=automatic': time.steady: \"automatic\" is not allowed; use one of \"auto\" | \"fixed\""}},
      {"RunHugeNumber", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set drum.rpm=1e300", 2,
       {"drum.rpm: value 1e+300 is out of range; allowed 0 ≤ rpm ≤ 1000"}},
      {"RunWholeNumberKeyGivenAFloat", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --set drum.particle_count=1e12", 2,
       {"drum.particle_count: expected an integer"}},
      {"RunTwoSensorsOfOneName", [](const ScratchDir& d) { scene(d); },
       "run {D}/scene.toml --out {D}/out --set 'acoustics.sensors=[{name=\"a\",theta_rad=0.0},{name=\"a\",theta_rad=1.0}]'", 2,
       {"acoustics.sensors[1].name 'a' is used twice"}, {"millsound: fill"}},
      {"RunSampleRateNotWhole", [](const ScratchDir& d) { scene(d, kSensor); }, "run {D}/scene.toml --out {D}/out --set acoustics.sample_rate_hz=44100.5", 2,
       {"'--set acoustics.sample_rate_hz=44100.5'", "must be a whole number of Hz"}, {"millsound: fill"}},
      {"RunWavAsScene", [](const ScratchDir& d) { write_wav(d / "x.wav", false); }, "run {D}/x.wav -q --out {D}/out", 2, {"x.wav:1:", "malformed TOML"}},
      {"RunInitialStateIsADirectory", [](const ScratchDir& d) { scene(d); fs::create_directory(d / "bed"); },
       "run {D}/scene.toml -q --out {D}/out --set drum.initial_state={D}/bed", 2, {"bed: is a directory, not a bed file"}, {"empty file"}},
      {"RunResumeOfAFile", [](const ScratchDir& d) { scene(d); }, "run --resume {D}/scene.toml", 2,
       {"scene.toml: is a file; --resume takes the output directory of an interrupted run"}},
      {"RunUnknownOptionSuggestsTheClosest", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml -q --out {D}/out --thread 2", 2,
       {"run: unknown option '--thread' (did you mean `--threads`?)"}, {"were not expected"}},
      {"NoCommandListsTheCommands", [](const ScratchDir&) {}, "", 2, {"no command given; commands: run, synth"}, {"A subcommand is required"}},
      {"OptionBeforeTheCommand", [](const ScratchDir&) {}, "--threads 2 run", 2, {"'--threads' before the command"}, {"were not expected"}},
      {"SynthImpactsIsADirectory", [](const ScratchDir& d) { fs::create_directory(d / "imp"); }, "synth {D}/imp --out {D}/out", 2,
       {"imp' is not a file"}, {"empty"}},
      {"SynthImpactsWithoutRows", [](const ScratchDir& d) { write_file(d / "impacts.csv", "t_s,theta_rad,axial_m,vn_mps,counted\n"); },
       "synth {D}/impacts.csv --out {D}/out", 2, {"impacts.csv' has a header but no rows", "impacts.enabled"}},
      {"SynthWavAsImpacts", [](const ScratchDir& d) { write_wav(d / "x.wav", false); }, "synth {D}/x.wav --out {D}/out", 2,
       {"x.wav', line 1: missing required column 't_s'"}},
      {"SynthStartNaN", [](const ScratchDir& d) { write_file(d / "impacts.csv", kImpacts); }, "synth {D}/impacts.csv --out {D}/out --start nan", 2,
       {"--start: expected a finite time in s, got 'nan'"}},
      {"SynthEndInfinite", [](const ScratchDir& d) { write_file(d / "impacts.csv", kImpacts); }, "synth {D}/impacts.csv --out {D}/out --end inf", 2,
       {"--end: expected a finite time in s, got 'inf'"}, {"acoustics.end_s"}},
      {"CalibrateNegativeT0", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --t0 -1", 2,
       {"--t0: expected a time >= 0 s, got '-1'"}},
      {"CalibrateZeroDuration", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --duration 0", 2,
       {"--duration: expected a duration > 0 s, got '0'"}},
      {"CalibrateNegativeChannel", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --channel -1", 2,
       {"--channel: expected a whole number >= 0, got '-1'"}},
      {"CalibrateZeroScale", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --scale 0", 2,
       {"--scale: expected a non-zero number of Pa per unit, got '0'"}, {"read_recording"}},
      {"CalibrateMaxResidualNaN", [](const ScratchDir& d) { write_wav(d / "tone.wav", false); }, "calibrate {D}/tone.wav --out {D}/out --max-residual nan", 2,
       {"--max-residual: expected a number > 0, got 'nan'"}},
      {"CalibrateDirectory", [](const ScratchDir& d) { fs::create_directory(d / "rec"); }, "calibrate {D}/rec --out {D}/out", 2,
       {"rec' is not a file"}, {"Format not recognised"}},
      {"SweepFileIsADirectory", [](const ScratchDir& d) { fs::create_directory(d / "sw"); }, "sweep {D}/sw --out {D}/out", 2,
       {"sw: is a directory, not a sweep file"}, {"missing `scene"}},
      {"SweepGridValueNaN", [](const ScratchDir& d) { scene(d); write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.rpm\" = [30.0, nan]\n"); },
       "sweep {D}/sw.toml --out {D}/out", 2, {"sw.toml:3:", "[grid] drum.rpm = nan: not a finite number"}},
      {"SweepOutIsAFile",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[grid]\n\"drum.rpm\" = [30.0]\n");
         write_file(d / "outfile", "x");
       },
       "sweep {D}/sw.toml --out {D}/outfile -q", 2, {"outfile: exists and is not a directory; choose another --out"}, {"filesystem error"}},
      {"ReportSensorOutOfRange", finished_sweep, "report {D}/sw --no-plots --sensor 9", 2,
       {"--sensor 9: the conditions have 1 sensor(s) (0 = bottom); give an index from 0 to 0"}},
      {"ReportPeakOutOfRange", finished_sweep, "report {D}/sw --no-plots --peaks 9", 2, {"--peaks 9: sensor bottom has peaks P1..P6"}},
      {"ReportFeaturedSuggestsTheClosest", finished_sweep, "report {D}/sw --no-plots --featured N30rpmm", 2,
       {"--featured 'N30rpmm': no finished condition of that name (did you mean `N30rpm`?)", "conditions: N30rpm, N45rpm"}},
      {"ReportDamagedSummary",
       [](const ScratchDir& d) {
         finished_sweep(d);
         write_file(d / "sw" / "N45rpm" / "summary.json", "{\"e80_J\": 1.0, \"trunc");
       },
       "report {D}/sw --no-plots", 2, {"N45rpm/summary.json: damaged or not a finished drum run's summary", "rerun the sweep"}},
      {"PredictSummaryAsFit", finished_sweep, "predict {D}/sw/N30rpm/summary.json {D}/sw", 2,
       {"summary.json", "not an Eq. 6 fit file", "it is a run's summary.json", "eq6_fit.json that `millsound report DIR` writes"}},
      {"KeysExtraArgument", [](const ScratchDir&) {}, "keys extra", 2,
       {"keys: unexpected argument 'extra': `millsound keys` takes no arguments besides its options"}},
      {"RunTwoScenes", [](const ScratchDir& d) { scene(d); }, "run {D}/scene.toml {D}/other.toml -q --out {D}/out", 2,
       {"run: unexpected argument", "other.toml", "takes the arguments scene and its options"}},
      {"ReportScriptMissing", finished_sweep, "report {D}/sw --python /bin/sh --script {D}/nope.py", 2, {"--script", "nope.py: no such file"}},
      {"WindowsOutIsADirectory", [](const ScratchDir& d) { fs::create_directory(d / "sub"); }, "windows {D}/run --out {D}/sub", 2,
       {"--out: '", "sub' is a directory"}},
      {"WindowsOutInAMissingDirectory", [](const ScratchDir&) {}, "windows {D}/run --out {D}/nodir/w.csv", 2, {"nodir' does not exist"}},
      {"BedFromADirectory", [](const ScratchDir& d) { scene(d); fs::create_directory(d / "bed"); },
       "bed {D}/scene.toml --from {D}/bed --out {D}/x.data", 2, {"bed: is a directory, not a bed file"}, {"empty file"}},
      {"BedFromAWav", [](const ScratchDir& d) { scene(d); write_wav(d / "x.wav", false); }, "bed {D}/scene.toml --from {D}/x.wav --out {D}/x.data", 2,
       {"x.wav:", "is this a LAMMPS data file?"}},
      {"BedOutIsADirectory", [](const ScratchDir& d) { scene(d); fs::create_directory(d / "sub"); },
       "bed {D}/scene.toml --from {D}/b.data --out {D}/sub", 2, {"--out: '", "sub' is a directory"}},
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
      {"CalibrateMissingFile", [](const ScratchDir&) {}, "calibrate {D}/none.wav --out {D}/out", 2, {"none.wav", "no such file or directory"}},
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
         fs::copy_file(fs::path(MILLSOUND_SOURCE_DIR) / "drum/study/report/paper_replicates/eq6_fit.json", d / "fit.json");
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
      {"SweepGridMakesOneTimeStepUnstable",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[set]\n\"time.dt_s\" = 5e-5\n[grid]\n"
                                   "\"particles.youngs_modulus_pa\" = [1e8, 1e10]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2,
       {"1 of 2 condition(s) refused before any runs", "youngs_modulus_pa1e+10: ", "[set] time.dt_s = 5e-05: time.dt_s: the DEM engine refuses",
        "the limit is"},
       {"running", "FAILED"}},
      {"SweepPourThatJamsBeforeAnyRun",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[set]\n\"drum.fill\" = \"pour\"\n[grid]\n\"drum.fill_level\" = [0.3, 0.6]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2, {"1 of 2 condition(s) refused before any runs", "FL0.6: ", "do not fit this drum at random"},
       {"running", "FAILED"}},
      // the chain protocol: a later condition starts from a file its predecessor writes, and is checked without it
      {"SweepChainEveryConditionCheckedBeforeAnyRun",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\nprotocol = \"chain\"\n[set]\n\"time.dt_s\" = 5e-5\n[grid]\n"
                                   "\"drum.rpm\" = [30.0, 45.0, 60.0]\n\"particles.youngs_modulus_pa\" = [1e10]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2,
       {"3 of 3 condition(s) refused before any runs", "N60rpm_youngs_modulus_pa1e+10: ", "time.dt_s: the DEM engine refuses"},
       {"running", "FAILED", "cannot open the bed file"}},
      {"SweepChainLaterConditionRefusedBeforeAnyRun",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\nprotocol = \"chain\"\n[set]\n\"output.means_window_s\" = [0.0, 0.04]\n"
                                   "[chain]\nfirst_spin_up_s = 0.04\nspin_up_s = 0.01\n[grid]\n\"drum.rpm\" = [30.0, 45.0]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2,
       {"1 of 2 condition(s) refused before any runs", "N45rpm: ", "output.means_window_s", "the run turns 0.03 s"},
       {"running", "N30rpm: "}},
      {"SweepProtocolOverrideCheckedBeforeAnyRun",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\n[set]\n\"output.means_window_s\" = [0.0, 0.04]\n"
                                   "[chain]\nfirst_spin_up_s = 0.02\nspin_up_s = 0.01\n[grid]\n\"drum.rpm\" = [30.0, 45.0]\n");
       },
       "sweep {D}/sw.toml --out {D}/out --protocol chain", 2,
       {"1 of 2 condition(s) refused before any runs", "N45rpm: ", "output.means_window_s"}, {"running"}},
      {"SweepChainAlongAKeyThatChangesTheBed",
       [](const ScratchDir& d) {
         scene(d);
         write_file(d / "sw.toml", "scene = \"scene.toml\"\nprotocol = \"chain\"\n[chain]\naxis = \"drum.fill_level\"\n"
                                   "[grid]\n\"drum.fill_level\" = [0.3, 0.35]\n");
       },
       "sweep {D}/sw.toml --out {D}/out", 2, {"[chain] axis = \"drum.fill_level\" acts before the rotation", "drum.rpm"}},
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
  const CliResult r = run_cli(expand(c.args, dir.path()), dir.path(), c.env);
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

// A fill that cannot end before a signal sent at its first progress line lands: the tiny drum at dt = 2e-8 s
// fills for at least kMinFillS = 0.05 s simulated, 2.5 million steps of 70 balls (tens of seconds on any machine
// today), while the fill checks the stop flag every 100 steps (well under a millisecond).
std::vector<std::string> long_fill_args(const ScratchDir& dir) {
  scene(dir);
  return {"run", (dir / "scene.toml").string(), "--threads", "1", "--out", (dir / "out").string(), "--set", "time.dt_s=2e-8"};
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
  const pid_t pid = start_cli(long_fill_args(dir), dir / "err.txt");
  ASSERT_TRUE(wait_for_text(dir / "err.txt", "millsound: fill", 120.0)) << read_file(dir / "err.txt");
  ::kill(pid, SIGINT);
  double took = 0.0;
  const int code = wait_exit(pid, 60.0, &took);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_FALSE(contains(err, "millsound: settle")) << "the fill ended before the signal: lengthen long_fill_args' fill\n" << err;
  EXPECT_EQ(code, 4) << err;
  EXPECT_TRUE(contains(err, "interrupted during the fill")) << err;
  EXPECT_LT(took, 10.0) << "the signal took effect only after " << took << " s";
  EXPECT_FALSE(fs::exists(dir / "out"));
  EXPECT_TRUE(staging_dirs(dir.path()).empty());
}

TEST(RunTerminal, SecondSignalStopsAtOnceAndTheNextRunRemovesTheStagingDirectory) {
  ScratchDir dir;
  const pid_t pid = start_cli(long_fill_args(dir), dir / "err.txt");
  ASSERT_TRUE(wait_for_text(dir / "err.txt", "millsound: fill", 120.0)) << read_file(dir / "err.txt");
  ::kill(pid, SIGINT);
  ::kill(pid, SIGINT);
  const int code = wait_exit(pid, 30.0);
  const std::string err = read_file(dir / "err.txt");
  EXPECT_EQ(code, 4) << err;
  EXPECT_FALSE(fs::exists(dir / "out")) << "nothing half-written";
  EXPECT_FALSE(fs::exists(dir / "out" / "checkpoint"));
  // whatever the second signal left (its hidden staging directory) goes with the next run into the same --out
  const CliResult r = run_cli("run " + quoted(dir / "scene.toml") + " -q --threads 1 --out " + quoted(dir / "out"), dir.path());
  EXPECT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(staging_dirs(dir.path()).empty()) << "stale staging directory left";
}

// With a terminal: the bar covers the fill and ends full at 100 %. The test is the terminal (a pseudo-terminal
// from forkpty), reading everything `run` draws until it exits.
TEST(RunTerminal, ProgressBarInATerminalShowsTheFillAndReachesFull) {
  ScratchDir dir;
  scene(dir);
  int master = -1;
  const pid_t pid = ::forkpty(&master, nullptr, nullptr, nullptr);
  ASSERT_GE(pid, 0) << "forkpty failed";
  if (pid == 0) {
    std::string exe = MILLSOUND_CLI, run = "run", sc = (dir / "scene.toml").string(), o = "--out", out = (dir / "out").string(),
                t = "--threads", one = "1";
    char* argv[] = {exe.data(), run.data(), sc.data(), o.data(), out.data(), t.data(), one.data(), nullptr};
    ::execv(exe.c_str(), argv);
    ::_exit(127);
  }
  std::string screen;
  char buf[4096];
  for (ssize_t n; (n = ::read(master, buf, sizeof buf)) > 0;) screen.append(buf, static_cast<std::size_t>(n));  // EIO once it exits
  ::close(master);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status)) << screen;
  EXPECT_EQ(WEXITSTATUS(status), 0) << screen;
  EXPECT_TRUE(contains(screen, "\r[")) << "a bar redrawn in place:\n" << screen;
  EXPECT_TRUE(std::regex_search(screen, std::regex(R"(\r\[[#.]{28}\] +[0-9]+ % fill )"))) << "the fill has its bar:\n" << screen;
  for (const char* phase : {" % settle ", " % rotate ", " % record "}) EXPECT_TRUE(contains(screen, phase)) << phase << "\n" << screen;
  EXPECT_TRUE(contains(screen, "\r[" + std::string(28, '#') + "] 100 % done ")) << "the last bar is full:\n" << screen;
  EXPECT_FALSE(contains(screen, "millsound: fill ")) << "no log lines with a terminal";
}

// The estimate is an upper bound of what a run writes (each part), and not a wild one: a run with every output
// on (impacts, AE at one sensor, snapshots every 50 steps, both beds) against its estimate.
TEST(OutputEstimate, BoundsWhatARunWrites) {
  ScratchDir dir;
  write_file(dir / "scene.toml", tiny_drum_scene(kSensor));
  const millsound::drum::Scene s = millsound::drum::load_scene(
      dir / "scene.toml", {{"impacts.enabled", "true"}, {"output.vtk_every", "50"}, {"output.snapshots", "true"}, {"output.beds", "\"both\""},
                               {"drum.rpm", "60.0"}});
  const millsound::drum::OutputEstimate e = millsound::drum::estimate_output(s);
  millsound::RunOptions opt;
  opt.out_dir = dir / "out";
  opt.threads = 1;
  millsound::run(s, opt);
  const auto size = [&](std::initializer_list<const char*> names) {
    double bytes = 0.0;
    for (const char* n : names) bytes += static_cast<double>(fs::file_size(dir / "out" / n));
    return bytes;
  };
  double snapshots = size({"final.vtp"});
  for (const auto& f : fs::directory_iterator(dir / "out" / "snapshots")) snapshots += static_cast<double>(f.file_size());
  const double impacts = size({"impacts.csv"}), monitors = size({"monitors.csv"}),
               beds = size({"settled.data", "settled.msbed", "final.data", "final.msbed"}),
               signal = size({"signal.wav", "signal.csv", "spectrum.csv"});
  EXPECT_LE(impacts, e.impacts_csv);
  EXPECT_LE(monitors, e.monitors_csv);
  EXPECT_LE(snapshots, e.snapshots);
  EXPECT_LE(beds, e.beds);
  EXPECT_LE(signal, e.signal);
  double total = 0.0;
  for (const auto& f : fs::recursive_directory_iterator(dir / "out"))
    if (f.is_regular_file()) total += static_cast<double>(f.file_size());
  EXPECT_LE(total, e.total());
  EXPECT_GE(total, 0.02 * e.total()) << "an estimate 50 times the truth would refuse runs the disk holds";
  std::printf("[ estimate ] written %.0f B of an estimated %.0f B (impacts %.0f/%.0f, monitors %.0f/%.0f, snapshots %.0f/%.0f, "
              "beds %.0f/%.0f, signal %.0f/%.0f)\n", total, e.total(), impacts, e.impacts_csv, monitors, e.monitors_csv, snapshots,
              e.snapshots, beds, e.beds, signal, e.signal);
}
