// Error against run time (issue 6): the studies behind `millsound convergence`, and their table and plot.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/acoustics/synthesis.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/plate.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/convergence.hpp"

namespace millsound::study {

using namespace millsound::drum;

namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

using Row = ConvergenceRow;

/// What the drum studies compare between runs, read from each run's typed summary.
struct DrumQuantity {
  const char* name;
  double (*of)(const RunSummary& run);
};
constexpr DrumQuantity kDrumQuantities[] = {
    {"e80_J", [](const RunSummary& r) { return r.statistics.e80_J; }},
    {"power_W", [](const RunSummary& r) { return r.power_W; }},
    {"impacts", [](const RunSummary& r) { return static_cast<double>(r.statistics.impacts); }},
};

std::string num(double v, int precision = 4) { return std::isnan(v) ? "—" : acoustics::number_text(v, precision); }

double rel(double value, double reference) {
  return reference != 0.0 ? std::fabs(value - reference) / std::fabs(reference) : std::fabs(value);
}

RunSummary run_quietly(const Scene& scene, const std::filesystem::path& dir, int threads) {
  RunOptions o;
  o.out_dir = dir;
  o.threads = threads;
  return run(scene, o).get<RunSummary>();
}

// ---- the plot: error vs wall time, log-log, one panel per study ---------------------------------------

std::string svg_plot(const std::vector<Row>& rows) {
  std::vector<std::string> studies;
  for (const auto& r : rows)
    if (std::find(studies.begin(), studies.end(), r.study) == studies.end()) studies.push_back(r.study);
  const int cols = 3, pw = 420, ph = 320, ml = 70, mb = 50, mt = 30, mr = 20;
  const int rows_n = static_cast<int>((studies.size() + cols - 1) / cols);
  std::ostringstream o;
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << cols * pw << "\" height=\"" << rows_n * ph
    << "\" font-family=\"sans-serif\" font-size=\"11\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n";
  const char* colours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};
  constexpr double kFloor = 1e-12;  // errors of exactly 0 are drawn at the floor
  for (std::size_t si = 0; si < studies.size(); ++si) {
    const int ox = static_cast<int>(si % cols) * pw, oy = static_cast<int>(si / cols) * ph;
    std::vector<const Row*> pts;
    for (const auto& r : rows)
      if (r.study == studies[si] && std::isfinite(r.error) && r.wall_s > 0.0) pts.push_back(&r);
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const Row* r : pts) {
      const double ly = std::log10(std::max(r->error, kFloor)), lx = std::log10(r->wall_s);
      x0 = std::min(x0, lx), x1 = std::max(x1, lx), y0 = std::min(y0, ly), y1 = std::max(y1, ly);
    }
    if (pts.empty()) x0 = -3, x1 = 0, y0 = -6, y1 = 0;
    x0 = std::floor(x0 - 0.05), x1 = std::ceil(x1 + 0.05), y0 = std::floor(y0 - 0.05), y1 = std::ceil(y1 + 0.05);
    if (x1 <= x0) x1 = x0 + 1;
    if (y1 <= y0) y1 = y0 + 1;
    const double aw = pw - ml - mr, ah = ph - mt - mb;
    auto X = [&](double lx) { return ox + ml + (lx - x0) / (x1 - x0) * aw; };
    auto Y = [&](double ly) { return oy + mt + (1.0 - (ly - y0) / (y1 - y0)) * ah; };
    o << "<text x=\"" << ox + ml << "\" y=\"" << oy + 18 << "\" font-size=\"13\" font-weight=\"bold\">" << studies[si]
      << "</text>\n<rect x=\"" << ox + ml << "\" y=\"" << oy + mt << "\" width=\"" << aw << "\" height=\"" << ah
      << "\" fill=\"none\" stroke=\"black\"/>\n";
    for (int d = static_cast<int>(x0); d <= static_cast<int>(x1); ++d)
      o << "<text x=\"" << X(d) << "\" y=\"" << oy + ph - mb + 15 << "\" text-anchor=\"middle\">1e" << d << "</text>\n";
    for (int d = static_cast<int>(y0); d <= static_cast<int>(y1); ++d)
      o << "<text x=\"" << ox + ml - 5 << "\" y=\"" << Y(d) + 4 << "\" text-anchor=\"end\">1e" << d << "</text>\n"
        << "<line x1=\"" << ox + ml << "\" x2=\"" << ox + ml + aw << "\" y1=\"" << Y(d) << "\" y2=\"" << Y(d)
        << "\" stroke=\"#ddd\"/>\n";
    o << "<text x=\"" << ox + ml + aw / 2 << "\" y=\"" << oy + ph - 12 << "\" text-anchor=\"middle\">wall time [s]</text>\n"
      << "<text transform=\"translate(" << ox + 16 << "," << oy + mt + ah / 2 << ") rotate(-90)\" text-anchor=\"middle\">relative error</text>\n";
    std::vector<std::string> quantities;
    for (const Row* r : pts)
      if (std::find(quantities.begin(), quantities.end(), r->quantity) == quantities.end()) quantities.push_back(r->quantity);
    for (std::size_t qi = 0; qi < quantities.size(); ++qi) {
      const char* colour = colours[qi % 6];
      std::string path;
      for (const Row* r : pts) {
        if (r->quantity != quantities[qi]) continue;
        const double px = X(std::log10(r->wall_s)), py = Y(std::log10(std::max(r->error, kFloor)));
        path += (path.empty() ? "M" : " L") + num(px, 6) + "," + num(py, 6);
        o << "<circle cx=\"" << px << "\" cy=\"" << py << "\" r=\"3\" fill=\"" << colour << "\"/>\n"
          << "<text x=\"" << px + 4 << "\" y=\"" << py - 4 << "\" font-size=\"9\" fill=\"" << colour << "\">"
          << num(r->value, 3) << "</text>\n";
      }
      o << "<path d=\"" << path << "\" fill=\"none\" stroke=\"" << colour << "\" stroke-width=\"1\"/>\n"
        << "<text x=\"" << ox + ml + aw - 5 << "\" y=\"" << oy + mt + 14 + 13 * static_cast<int>(qi)
        << "\" text-anchor=\"end\" fill=\"" << colour << "\">" << quantities[qi] << "</text>\n";
    }
  }
  o << "</svg>\n";
  return o.str();
}

std::string markdown(const std::vector<Row>& rows) {
  std::ostringstream o;
  std::string study;
  for (const auto& r : rows) {
    if (r.study != study) {
      study = r.study;
      o << "\n### " << study << "\n\n| " << r.knob << " | quantity | relative error | wall time [s] | note |\n|---|---|---|---|---|\n";
    }
    o << "| " << num(r.value) << " | " << r.quantity << " | " << num(r.error, 3) << " | " << num(r.wall_s, 3) << " | "
      << r.note << " |\n";
  }
  return o.str();
}

std::string csv(const std::vector<Row>& rows) {
  std::string s = "study,knob,value,quantity,error,wall_s,note\n";
  for (const auto& r : rows) {
    char b[128];
    std::snprintf(b, sizeof b, "%.17g,%s,%.17g,%.17g", r.value, r.quantity.c_str(), r.error, r.wall_s);
    std::string note = r.note;
    std::replace(note.begin(), note.end(), ',', ';');
    std::replace(note.begin(), note.end(), '\n', ' ');
    s += r.study + "," + r.knob + "," + b + "," + note + "\n";
  }
  return s;
}

}  // namespace

ConvergenceResult run_convergence(const Scene& scene, const ConvergenceOptions& options) {
  if (scene.kind != drum::SceneKind::drum)
    throw SceneError(scene.source + ": scene.kind: convergence needs a drum scene (it also runs the Hertz plate impact itself)");
  StagedDirectory dir(options.out_dir);
  std::vector<Row> rows;
  auto say = [&](const std::string& what) {
    if (!options.quiet) std::fprintf(stderr, "convergence: %s\n", what.c_str());
  };

  // 1. DEM dt against the analytic Hertz impact
  for (const auto& p : drum::hertz_impact_convergence(scene, options.hertz_dt_fractions)) {
    const std::string note = num(p.steps_per_contact, 3) + " steps per contact";
    rows.push_back({"hertz_impact_dt", "dt / T_Rayleigh", p.dt_rayleigh_fraction, "peak_force", p.peak_force_error, p.wall_s, note});
    rows.push_back({"hertz_impact_dt", "dt / T_Rayleigh", p.dt_rayleigh_fraction, "duration", p.duration_error, p.wall_s, note});
    rows.push_back({"hertz_impact_dt", "dt / T_Rayleigh", p.dt_rayleigh_fraction, "max_overlap", p.max_overlap_error, p.wall_s, note});
    rows.push_back({"hertz_impact_dt", "dt / T_Rayleigh", p.dt_rayleigh_fraction, "restitution", p.restitution_error, p.wall_s, note});
  }
  say("Hertz impact study done");

  // 2. DEM dt against the finest drum run
  const double rayleigh = drum::rayleigh_time(scene);
  std::vector<double> fr = options.drum_dt_fractions;
  std::sort(fr.begin(), fr.end());
  std::vector<std::pair<double, RunSummary>> drum_runs;
  std::vector<std::pair<double, std::string>> refused;
  for (double f : fr) {
    Scene s = scene;
    s.time.dt_s = f * rayleigh;
    char name[64];
    std::snprintf(name, sizeof name, "dt_%.3g", f);
    try {
      drum_runs.emplace_back(f, run_quietly(s, dir.path() / "runs" / name, options.threads));
      say(std::string("drum run ") + name + " done");
    } catch (const std::exception& e) {
      refused.emplace_back(f, e.what());
      say(std::string("drum run ") + name + " refused: " + e.what());
    }
  }
  if (!drum_runs.empty()) {
    const RunSummary& ref = drum_runs.front().second;
    for (const auto& [f, r] : drum_runs)
      for (const DrumQuantity& q : kDrumQuantities)
        rows.push_back({"drum_dt", "dt / T_Rayleigh", f, q.name, rel(q.of(r), q.of(ref)), r.wall_s,
                        q.name + std::string(" = ") + num(q.of(r), 6) + (f == drum_runs.front().first ? " (reference)" : "")});
  }
  for (const auto& [f, why] : refused)
    rows.push_back({"drum_dt", "dt / T_Rayleigh", f, "refused", std::numeric_limits<double>::quiet_NaN(), 0.0, why.substr(0, 160)});

  // 3. neighbour skin at the scene's dt (reference: the scene's own skin)
  std::vector<std::pair<double, RunSummary>> skin_runs;
  for (double k : options.skin_factors) {
    Scene s = scene;
    s.time.skin_m = k * scene.time.skin_m;
    char name[64];
    std::snprintf(name, sizeof name, "skin_x%.3g", k);
    skin_runs.emplace_back(k, run_quietly(s, dir.path() / "runs" / name, options.threads));
    say(std::string("drum run ") + name + " done");
  }
  const RunSummary* skin_ref = nullptr;
  for (const auto& [k, r] : skin_runs)
    if (k == 1.0) skin_ref = &r;
  if (skin_ref == nullptr && !skin_runs.empty()) skin_ref = &skin_runs.front().second;
  for (const auto& [k, r] : skin_runs)
    for (const DrumQuantity& q : kDrumQuantities)
      rows.push_back({"neighbour_skin", "skin / scene skin", k, q.name, rel(q.of(r), q.of(*skin_ref)), r.wall_s,
                      "skin = " + num(k * scene.time.skin_m, 3) + " m"});

  // 4. AE: direct window vs exact modal, on the impacts of the finest drum run
  if (!drum_runs.empty()) {
    const double f_ref = drum_runs.front().first;
    char name[64];
    std::snprintf(name, sizeof name, "dt_%.3g", f_ref);
    Scene s = scene;
    if (s.acoustics.sensors.empty()) s.acoustics.sensors.push_back({"bottom", -0.5 * 3.14159265358979323846, 0.0, acoustics::SensorMount::shell, 0.0});
    acoustics::AcousticsConfig cfg = acoustics_config(s, omega_from_rpm(s.drum.rpm), 0.0);
    acoustics::ImpactCsvOptions csv_opt;
    csv_opt.particle_mass_kg = ball_mass(s);
    csv_opt.impact_threshold_mps = s.impacts.min_normal_velocity_mps;
    const acoustics::ImpactList impacts = acoustics::read_impacts_csv(dir.path() / "runs" / name / "impacts.csv", csv_opt);
    const acoustics::SourceTerms sources = acoustics::prepare_sources(impacts, cfg);
    if (sources.impacts() > 0) {
      const acoustics::SampleGrid grid = acoustics::signal_grid(sources, cfg);
      auto t0 = Clock::now();
      const acoustics::Signal exact = acoustics::synthesise_modal(sources, cfg.modes, grid);
      const double modal_s = since(t0);
      rows.push_back({"ae_direct_window", "window [s]", std::numeric_limits<double>::infinity(), "signal_l2", 0.0, modal_s,
                      "modal (exact) reference, " + std::to_string(sources.impacts()) + " impacts, " +
                          std::to_string(grid.samples) + " samples"});
      for (double w : options.direct_windows_s) {
        t0 = Clock::now();
        const acoustics::Signal direct = acoustics::synthesise_direct(sources, cfg.modes, grid, w);
        const double direct_s = since(t0);
        rows.push_back({"ae_direct_window", "window [s]", w, "signal_l2", acoustics::relative_l2_error(direct, exact), direct_s,
                        "direct; e^{-beta w} = " + num(std::exp(-cfg.modes.front().beta_per_s * w), 3)});
      }
      // 5. spectrum resolution: Welch segments K (segment length 2N/(K+1)) vs the full-length FFT
      std::vector<acoustics::Peak> ref_peaks;
      for (int k : options.welch_segments) {
        acoustics::SpectrumOptions so = cfg.spectrum;
        so.welch_segments = k;
        t0 = Clock::now();
        const acoustics::Spectrum spec = acoustics::amplitude_spectrum(exact, so);
        const auto peaks = acoustics::find_peaks(spec, cfg.modes, so);
        const double spec_s = since(t0);
        if (ref_peaks.empty()) ref_peaks = peaks.front().modes;
        double err = 0.0;
        for (std::size_t i = 0; i < ref_peaks.size() && i < peaks.front().modes.size(); ++i)
          err = std::max(err, rel(peaks.front().modes[i].amplitude_pa, ref_peaks[i].amplitude_pa));
        rows.push_back({"spectrum_resolution", "Welch segments", static_cast<double>(k), "max_peak_amplitude", err, spec_s,
                        "df = " + num(spec.df_hz, 4) + " Hz" + (k == options.welch_segments.front() ? " (reference)" : "")});
      }
    }
  }

  const std::string table = markdown(rows);
  write_text_file(dir.path() / "convergence.csv", csv(rows));
  write_text_file(dir.path() / "convergence.md",
                  "# Error against run time: " + scene.name +
                      "\n\nRelative errors against the analytic Hertz impact (hertz_impact_dt), the finest-dt drum run "
                      "(drum_dt), the scene's own skin (neighbour_skin), the exact modal synthesis (ae_direct_window) and the "
                      "full-length FFT (spectrum_resolution). Wall times: median of repetitions for the impact, one run otherwise.\n" +
                      table);
  write_text_file(dir.path() / "convergence.svg", svg_plot(rows));
  nlohmann::json j;
  j["scene"] = scene_to_json(scene);
  j["rayleigh_time_s"] = rayleigh;
  j["rows"] = nlohmann::json::array();
  for (const auto& r : rows)
    j["rows"].push_back({{"study", r.study}, {"knob", r.knob}, {"value", std::isfinite(r.value) ? nlohmann::json(r.value) : nlohmann::json("inf")},
                         {"quantity", r.quantity}, {"error", std::isfinite(r.error) ? nlohmann::json(r.error) : nlohmann::json(nullptr)},
                         {"wall_s", r.wall_s}, {"note", r.note}});
  write_text_file(dir.path() / "convergence.json", j.dump(2) + "\n");
  dir.commit();
  return {rayleigh, rows};
}

}  // namespace millsound::study
