#pragma once
// Shared helpers of the study tests: scratch directories and synthetic condition directories that look like
// the output of `millsound run` (summary.json with peaks, signal.csv, spectrum.csv, final.vtp).
#include <sys/wait.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/study/analysis.hpp"
#include "millsound/study/report.hpp"
#include "millsound/study/sweep.hpp"
#include "../common/test_util.hpp"

namespace study_test {
namespace fs = std::filesystem;

inline fs::path source_dir() { return fs::path(MILLSOUND_SOURCE_DIR); }
inline fs::path sweeps_dir() { return source_dir() / "drum" / "scenes" / "sweeps"; }
inline fs::path plot_script() { return source_dir() / "drum" / "study" / "report" / "plot_report.py"; }

/// A fresh empty directory under the system temp dir, removed at scope exit (tests/common).
using ScratchDir = millsound::testutil::ScratchDir;

inline void write(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << text;
}

/// What load_sweep says of a sweep file with this text, written to `file` ("no error" when it loads).
inline std::string load_sweep_error(const fs::path& file, const std::string& text) {
  write(file, text);
  try {
    millsound::study::load_sweep(file);
  } catch (const std::exception& e) {
    return e.what();
  }
  return "no error";
}

/// Writes a synthetic finished condition: peaks P_i = base * (i + 1) * (1 + 0.1 * k_i(rpm, fl)) chosen by
/// the caller, E80 given, and small signal/spectrum/snapshot files.
inline void write_synthetic_condition(const fs::path& dir, double fill_level, double rpm, double e80,
                                      const std::vector<double>& peaks_pa,
                                      const nlohmann::json& scene = {{"drum", {{"diameter_m", 0.15}}}}) {
  const std::vector<double> f = {5810.0, 7180.0, 11600.0, 13500.0, 15900.0, 21300.0};  // paper Table 1
  nlohmann::json modes = nlohmann::json::array();
  for (std::size_t i = 0; i < peaks_pa.size(); ++i) modes.push_back({{"f_hz", f[i % f.size()]}, {"amplitude_pa", peaks_pa[i]}});
  nlohmann::json dist = nlohmann::json::array();
  for (int k = 0; k <= 10; ++k) dist.push_back({{"energy_J", e80 * std::pow(10.0, (k - 8) / 4.0)}, {"fraction", k / 10.0}});
  const double omega = 2.0 * std::numbers::pi * rpm / 60.0;
  const nlohmann::json s = {{"particles", 250},           {"fill_level", fill_level}, {"fill_level_requested", fill_level},
                            {"rpm", rpm},                 {"impacts", 1000},          {"onsets", 5000},
                            {"e80_J", e80},               {"e50_J", 0.3 * e80},       {"power_W", 2.0 * rpm * fill_level},
                            {"froude", omega * omega * 0.075 / 9.81},                 {"bed_rotation_ratio", 0.8},
                            {"wall_s", 1.0},              {"simulated_s", 0.3},       {"steps", 60000},
                            {"energy_distribution", dist},
                            {"scene", scene},
                            {"acoustics", {{"peaks", {{{"sensor", "bottom"}, {"modes", modes}, {"top", nlohmann::json::array()}}}}}}};
  write(dir / "summary.json", s.dump(2));
  std::string sig = "t_s,bottom\n", spec = "f_hz,bottom\n";
  for (int n = 0; n < 200; ++n) {
    char b[96];
    std::snprintf(b, sizeof b, "%.17g,%.17g\n", n * 1e-5, std::sin(2 * std::numbers::pi * 5810.0 * n * 1e-5) * peaks_pa[0]);
    sig += b;
    std::snprintf(b, sizeof b, "%.17g,%.17g\n", n * 250.0, n % 23 == 0 ? peaks_pa[0] : 0.01);
    spec += b;
  }
  write(dir / "signal.csv", sig);
  write(dir / "spectrum.csv", spec);
  std::string vtp =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\"><PolyData><Piece NumberOfPoints=\"3\" NumberOfVerts=\"3\">\n"
      "<Points>\n<DataArray type=\"Float64\" NumberOfComponents=\"3\" format=\"ascii\">\n0 -0.06 0\n0.01 -0.06 0\n0.02 -0.055 0\n</DataArray>\n</Points>\n"
      "<PointData Scalars=\"speed\">\n<DataArray type=\"Int64\" Name=\"id\" format=\"ascii\">\n0\n1\n2\n</DataArray>\n"
      "<DataArray type=\"Float64\" Name=\"radius\" format=\"ascii\">\n0.00635\n0.00635\n0.00635\n</DataArray>\n"
      "<DataArray type=\"Float64\" Name=\"speed\" format=\"ascii\">\n0.1\n0.5\n0.9\n</DataArray>\n</PointData>\n</Piece></PolyData></VTKFile>\n";
  write(dir / "final.vtp", vtp);
}

/// Sweep options for the tests (plain assignments: g++ 12 warns on partial designated initializers).
inline millsound::study::SweepOptions sweep_opts(const fs::path& out, millsound::study::Runner runner = {}, std::size_t shard = 1,
                                                 std::size_t shards = 1, int jobs = 1, int threads = 0) {
  millsound::study::SweepOptions o;
  o.out_dir = out;
  o.runner = std::move(runner);
  o.shard = {shard, shards};
  o.jobs = jobs;
  o.threads = threads;
  return o;
}

inline millsound::study::ReportOptions report_opts(const fs::path& script = {}, const fs::path& python = "/usr/bin/python3") {
  millsound::study::ReportOptions o;
  o.script = script;
  o.python = python;
  return o;
}

/// Runs a shell command, returns its exit status and combined output.
inline std::pair<int, std::string> shell(const std::string& cmd) {
  std::string out;
  FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  std::array<char, 512> buf{};
  while (p && std::fgets(buf.data(), buf.size(), p)) out += buf.data();
  const int status = p ? ::pclose(p) : -1;
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline nlohmann::json read_json(const fs::path& p) {
  std::ifstream in(p);
  return nlohmann::json::parse(in);
}

}  // namespace study_test
