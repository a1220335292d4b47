// A finished run's recording cut into windows of rotation time, and the spread of its answers (windows.hpp).
#include "millsound/study/windows.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/pipeline.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/acoustics/number_text.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
/// Ring-in kept before a window: back to where the slowest mode's ring-down is below this fraction.
constexpr double kRingInResidual = 1e-12;

drum::RunSummary read_summary(const fs::path& dir) {
  const fs::path file = dir / "summary.json";
  if (!fs::is_directory(dir)) throw RecordingError(dir.string() + ": not a directory (give the --out directory of `millsound run`)");
  std::ifstream in(file);
  if (!in) throw RecordingError(file.string() + ": missing; " + dir.string() + " is not a finished run (an interrupted one has only checkpoint/)");
  const nlohmann::json j = nlohmann::json::parse(in, nullptr, false);
  if (j.is_discarded() || !j.is_object()) throw RecordingError(file.string() + ": not valid JSON");
  try {
    return drum::recording_summary_from_json(j);
  } catch (const drum::SummaryError& e) {
    throw RecordingError(file.string() + ": " + e.what());
  }
}

std::vector<MonitorSample> read_monitors(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw RecordingError(file.string() + ": missing (every drum run writes it; the run directory is incomplete)");
  std::string line;
  if (!std::getline(in, line)) throw RecordingError(file.string() + ": empty (expected a header t_s,kinetic_energy_J,...,power_W)");
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) head.push_back(cell);
  }
  const auto col = [&](const char* name) {
    const auto it = std::find(head.begin(), head.end(), name);
    if (it == head.end()) throw RecordingError(file.string() + ":1: no column '" + name + "' (a monitors.csv of `millsound run` has it)");
    return static_cast<std::size_t>(it - head.begin());
  };
  const std::size_t ct = col("t_s"), ck = col("kinetic_energy_J"), cp = col("power_W");
  std::vector<MonitorSample> out;
  std::size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty()) continue;
    std::vector<double> v;
    const char* p = line.c_str();
    for (;;) {
      char* end = nullptr;
      const double x = std::strtod(p, &end);
      if (end == p || !std::isfinite(x))
        throw RecordingError(file.string() + ":" + std::to_string(line_no) + ": column " + std::to_string(v.size() + 1) + " is not a finite number");
      v.push_back(x);
      if (*end != ',') break;
      p = end + 1;
    }
    if (v.size() != head.size())
      throw RecordingError(file.string() + ":" + std::to_string(line_no) + ": " + std::to_string(v.size()) + " columns, the header has " +
                           std::to_string(head.size()));
    out.push_back({v[ct], v[ck], v[cp]});
  }
  return out;
}

std::string g6(double v) { return acoustics::number_text(v, 6, "nan"); }  // messages
std::string g17(double v) { return acoustics::number_text(v, 17, ""); }  // CSV: empty where undefined

}  // namespace

RunRecording load_recording(const fs::path& dir) {
  const drum::RunSummary s = read_summary(dir);
  const fs::path file = dir / "summary.json";
  RunRecording r;
  r.dir = dir;
  r.scene = *s.scene;  // recording_summary_from_json requires it
  r.particles = s.particles;
  r.dt_s = s.dt_s;
  r.record_start_s = s.record_start_s;
  r.record_s = s.record_s;
  r.record_end_s = r.record_start_s + r.record_s;
  bool settle = false;
  for (const drum::PhaseSummary& p : s.phases)
    if (p.name == "settle") r.rotation_start_s = p.simulated_s, settle = true;
  if (!settle) throw RecordingError(file.string() + ": no 'phases' entry 'settle' (needed to place the start of rotation on the drum clock)");
  if (!s.impacts_enabled)
    throw RecordingError(file.string() + ": the run recorded no impacts (impacts.enabled = false); rerun with impacts enabled");
  r.omega_rad_s = drum::omega_from_rpm(r.scene.drum.rpm);
  const fs::path impacts = dir / "impacts.csv";
  if (!fs::exists(impacts)) throw RecordingError(impacts.string() + ": missing (every drum run writes it; the run directory is incomplete)");
  acoustics::ImpactCsvOptions csv;
  csv.particle_mass_kg = drum::ball_mass(r.scene);
  csv.impact_threshold_mps = r.scene.impacts.min_normal_velocity_mps;
  try {
    r.impacts = acoustics::read_impacts_csv(impacts, csv);
  } catch (const std::runtime_error& e) {
    throw RecordingError(e.what());
  }
  r.monitors = read_monitors(dir / "monitors.csv");
  if (s.record_angle0_rad) {
    r.drum_angle0_rad = *s.record_angle0_rad;
  } else if (!r.impacts.empty()) {  // summaries before record_angle0_rad: the angle the impacts imply
    try {
      r.drum_angle0_rad = acoustics::drum_angle0_from_impacts(r.impacts, r.omega_rad_s);
    } catch (const std::invalid_argument&) {
      r.drum_angle0_rad = 0.0;  // no lab positions: only shell sensors can be synthesised, and they ignore it
    }
  }
  return r;
}

WindowSeries cut_windows(const RunRecording& run, const WindowOptions& opt) {
  WindowSeries ws;
  ws.run_dir = run.dir;
  ws.ring_in = opt.ring_in;
  const double dt = run.dt_s;
  const double tol = 0.5 * dt;  // times within half a DEM step are the same instant
  ws.record_from_s = run.record_start_s - run.rotation_start_s;
  ws.record_to_s = run.record_end_s - run.rotation_start_s;
  char span[200];
  std::snprintf(span, sizeof span, "the run recorded %.6g s to %.6g s of rotation time (%.6g s)", ws.record_from_s, ws.record_to_s, run.record_s);
  ws.from_s = opt.from_s.value_or(ws.record_from_s);
  ws.to_s = opt.to_s.value_or(ws.record_to_s);
  ws.window_s = opt.window_s.value_or(run.record_s);
  const auto fail = [&](const std::string& what) { throw RecordingError(run.dir.string() + ": " + what); };
  if (!(ws.window_s > 0.0) || !std::isfinite(ws.window_s)) fail("--window must be a positive number of seconds, got " + g6(ws.window_s));
  if (ws.window_s < dt) fail("--window " + g6(ws.window_s) + " s is shorter than one DEM step (dt = " + g6(dt) + " s)");
  if (ws.from_s < ws.record_from_s - tol) fail("--from " + g6(ws.from_s) + " s is before the record: " + span + "; impacts exist only there");
  if (ws.to_s > ws.record_to_s + tol) fail("--to " + g6(ws.to_s) + " s is after the record: " + std::string(span));
  if (!(ws.to_s > ws.from_s)) fail("--to (" + g6(ws.to_s) + " s) must be after --from (" + g6(ws.from_s) + " s)");
  const double length = ws.to_s - ws.from_s;
  if (ws.window_s > length + tol)
    fail("a " + g6(ws.window_s) + " s window is longer than the " + g6(length) + " s span (" + span + "); shorten --window or widen --from/--to");
  const auto count = static_cast<std::size_t>(std::floor((length + tol) / ws.window_s + 1e-9));  // whole steps of slack
  ws.uncovered_s = std::max(0.0, length - static_cast<double>(count) * ws.window_s);
  if (ws.uncovered_s < tol) ws.uncovered_s = 0.0;

  // drum-clock bounds: the record's own ends exactly where a bound falls on them
  const auto clock = [&](double rotation_s) {
    const double t = run.rotation_start_s + rotation_s;
    if (std::abs(t - run.record_start_s) < tol) return run.record_start_s;
    if (std::abs(t - run.record_end_s) < tol) return run.record_end_s;
    return t;
  };
  const auto step_of = [dt](double t) { return std::llround(t / dt); };

  // acoustics: the run's settings (adapters acoustics_config), its drum speed and angle for lab sensors
  const bool acoustics = run.scene.acoustics.enabled && !run.scene.acoustics.sensors.empty();
  acoustics::AcousticsConfig cfg;
  double lookback_s = 0.0;
  if (acoustics) {
    cfg = acoustics_config(run.scene, run.omega_rad_s, run.drum_angle0_rad);
    for (const auto& s : cfg.sensors) ws.sensors.push_back(s.name);
    double beta_min = std::numeric_limits<double>::infinity();
    for (const auto& m : cfg.modes) beta_min = std::min(beta_min, m.beta_per_s);
    lookback_s = beta_min > 0.0 ? std::log(1.0 / kRingInResidual) / beta_min : std::numeric_limits<double>::infinity();
  }
  // impacts stay in the list's (recording) order: the synthesis orders them itself, exactly as in the run
  const std::size_t rows = run.impacts.size();

  for (std::size_t k = 0; k < count; ++k) {
    WindowMeasures w;
    w.from_s = ws.from_s + static_cast<double>(k) * ws.window_s;
    w.to_s = ws.from_s + static_cast<double>(k + 1) * ws.window_s;
    w.start_s = clock(w.from_s);
    w.end_s = clock(w.to_s);
    const bool last = k + 1 == count;
    // impacts: onset in [start, end) (the last window also takes t = end)
    std::vector<double> counted;
    for (std::size_t i = 0; i < rows; ++i) {
      const double t = run.impacts.t_s[i];
      if (t < w.start_s || t > w.end_s || (t == w.end_s && !last)) continue;
      ++w.onsets;
      if (run.impacts.counted[i]) counted.push_back(run.impacts.energy_J[i]);
    }
    w.impacts = static_cast<std::int64_t>(counted.size());
    // the whole record lasts record_s (as the summary divides by), a part of it end - start
    const bool whole = w.start_s == run.record_start_s && w.end_s == run.record_end_s;
    const double duration = whole ? run.record_s : w.end_s - w.start_s;
    w.impacts_per_s = static_cast<double>(counted.size()) * (1.0 / duration);  // as drum::impact_statistics
    w.e50_J = counted.empty() ? kNaN : drum::quantile(counted, 0.5);
    w.e80_J = counted.empty() ? kNaN : drum::quantile(counted, 0.8);
    // monitors: samples at the end of the steps (step_of(start), step_of(end)]
    const auto s0 = step_of(w.start_s), s1 = step_of(w.end_s);
    double power = 0.0, ke = 0.0;
    for (const auto& m : run.monitors) {
      const auto sm = step_of(m.t_s);
      if (sm <= s0 || sm > s1) continue;
      power += m.power_W, ke += m.kinetic_energy_J, ++w.monitor_samples;
    }
    if (w.monitor_samples == 0)
      fail("the window " + g6(w.from_s) + "-" + g6(w.to_s) + " s holds no monitors.csv sample (one every output.monitors_every = " +
           std::to_string(run.scene.output.monitors_every) + " steps of " + g6(dt) + " s); lengthen --window");
    w.power_W = power / static_cast<double>(w.monitor_samples);
    w.ke_per_ball_J = ke / static_cast<double>(w.monitor_samples) / static_cast<double>(run.particles);
    if (acoustics) {
      acoustics::ImpactList sub;
      const double first = opt.ring_in ? w.start_s - lookback_s : w.start_s;
      for (std::size_t i = 0; i < rows; ++i) {
        const double t = run.impacts.t_s[i];
        if (t >= first && t <= w.end_s) sub.push_back(run.impacts.row(i));
      }
      acoustics::AcousticsConfig c = cfg;
      c.start_s = w.start_s;
      c.end_s = w.end_s;
      try {
        const acoustics::AcousticsResult a = acoustics::analyse_impacts(sub, c);
        for (const auto& ch : a.peaks) w.peaks.push_back(ch.modes);
      } catch (const std::invalid_argument& e) {
        fail("window " + g6(w.from_s) + "-" + g6(w.to_s) + " s: " + e.what());
      }
    }
    ws.windows.push_back(std::move(w));
  }

  const auto over = [&](auto get) {
    std::vector<double> v;
    for (const auto& w : ws.windows) v.push_back(get(w));
    return spread_of(v);
  };
  ws.impacts_per_s = over([](const WindowMeasures& w) { return w.impacts_per_s; });
  ws.e50_J = over([](const WindowMeasures& w) { return w.e50_J; });
  ws.e80_J = over([](const WindowMeasures& w) { return w.e80_J; });
  ws.power_W = over([](const WindowMeasures& w) { return w.power_W; });
  ws.ke_per_ball_J = over([](const WindowMeasures& w) { return w.ke_per_ball_J; });
  for (std::size_t s = 0; s < ws.sensors.size(); ++s) {
    ws.peaks.emplace_back();
    const std::size_t modes = ws.windows.empty() ? 0 : ws.windows.front().peaks[s].size();
    for (std::size_t m = 0; m < modes; ++m)
      ws.peaks[s].push_back(over([&](const WindowMeasures& w) { return w.peaks[s][m].amplitude_pa; }));
  }
  return ws;
}

std::string windows_csv(const WindowSeries& ws) {
  std::ostringstream os;
  os << "window,from_s,to_s,start_s,end_s,onsets,impacts,monitor_samples,impacts_per_s,e50_J,e80_J,power_W,ke_per_ball_J";
  std::size_t modes = 0;
  for (std::size_t s = 0; s < ws.sensors.size(); ++s) {
    modes = ws.peaks[s].size();
    for (std::size_t m = 0; m < modes; ++m) os << ',' << ws.sensors[s] << "_P" << m + 1 << "_pa";
  }
  os << '\n';
  for (std::size_t k = 0; k < ws.windows.size(); ++k) {
    const auto& w = ws.windows[k];
    os << k << ',' << g17(w.from_s) << ',' << g17(w.to_s) << ',' << g17(w.start_s) << ',' << g17(w.end_s) << ',' << w.onsets << ','
       << w.impacts << ',' << w.monitor_samples << ',' << g17(w.impacts_per_s) << ',' << g17(w.e50_J) << ',' << g17(w.e80_J) << ','
       << g17(w.power_W) << ',' << g17(w.ke_per_ball_J);
    for (const auto& ch : w.peaks)
      for (const auto& p : ch) os << ',' << g17(p.amplitude_pa);
    os << '\n';
  }
  const auto row = [&](const char* label, auto get) {
    os << label << ",,,,,,,," << get(ws.impacts_per_s) << ',' << get(ws.e50_J) << ',' << get(ws.e80_J) << ',' << get(ws.power_W) << ','
       << get(ws.ke_per_ball_J);
    for (const auto& ch : ws.peaks)
      for (const auto& p : ch) os << ',' << get(p);
    os << '\n';
  };
  row("mean", [](const Spread& s) { return g17(s.mean); });
  row("sd", [](const Spread& s) { return g17(s.sd); });
  row("cv", [](const Spread& s) { return g17(s.cv); });
  row("n", [](const Spread& s) { return std::to_string(s.n); });
  return os.str();
}

}  // namespace millsound::study
