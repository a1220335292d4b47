// `millsound report DIR`: merges finished conditions, writes the figure data, fits Eq. 6, plots, writes
// report.md / report.json / eq6_fit.json.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/drum/script.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/estimators.hpp"
#include "millsound/study/replicates.hpp"
#include "millsound/study/report.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

namespace {

std::string g17(double v) { return acoustics::number_text(v, 17); }  // CSV cells: exact
std::string g4(double v) { return acoustics::number_text(v, 4); }    // tables

std::string read_text(const fs::path& file) {
  std::ifstream in(file);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// Column `name` (or column index `col` when name is empty) of a numeric CSV with a header, as x/y pairs
/// with the first column as x. Returns false when the file or column is missing.
bool read_csv_column(const fs::path& file, std::size_t col, std::vector<double>& x, std::vector<double>& y,
                     std::string& header_x, std::string& header_y) {
  std::ifstream in(file);
  std::string line;
  if (!in || !std::getline(in, line)) return false;
  std::vector<std::string> head;
  {
    std::stringstream ss(line);
    std::string cell;
    while (std::getline(ss, cell, ',')) head.push_back(cell);
  }
  if (col >= head.size() || col == 0) return false;
  header_x = head[0];
  header_y = head[col];
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    const char* p = line.c_str();
    char* end = nullptr;
    const double xv = std::strtod(p, &end);
    p = end;
    double yv = 0.0;
    for (std::size_t c = 1; c <= col; ++c) {
      if (*p != ',') return false;
      yv = std::strtod(p + 1, &end);
      p = end;
    }
    x.push_back(xv);
    y.push_back(yv);
  }
  return !x.empty();
}

/// Reads one named Float64 DataArray (or the Points array when name is empty) of an ASCII .vtp file.
std::vector<double> vtp_array(const std::string& text, const std::string& name) {
  std::size_t at = name.empty() ? text.find("<Points>") : text.find("Name=\"" + name + "\"");
  if (at == std::string::npos) return {};
  at = text.find('>', at);
  if (name.empty()) at = text.find('>', at + 1);  // <Points> then its <DataArray ...>
  const std::size_t end = text.find('<', at);
  std::vector<double> out;
  std::istringstream ss(text.substr(at + 1, end - at - 1));
  double v;
  while (ss >> v) out.push_back(v);
  return out;
}

std::string csv_escape(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += (c == '"') ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

struct FitVariant {
  std::string id, title;
  acoustics::FitOptions options;
  std::optional<Eq6Fit> fit;
  std::string error;
};

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }  // NaN -> null
nlohmann::json json_numbers(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(json_number(x));
  return a;
}

}  // namespace

std::optional<PngSize> png_size(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  unsigned char h[24];
  if (!in.read(reinterpret_cast<char*>(h), sizeof h)) return std::nullopt;
  static const unsigned char sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (!std::equal(sig, sig + 8, h) || std::string(reinterpret_cast<char*>(h + 12), 4) != "IHDR") return std::nullopt;
  const auto be32 = [&](int o) {  // PNG integers are big-endian
    return (std::uint32_t{h[o]} << 24) | (std::uint32_t{h[o + 1]} << 16) | (std::uint32_t{h[o + 2]} << 8) | std::uint32_t{h[o + 3]};
  };
  return PngSize{be32(16), be32(20)};
}

ReportResult write_report(const fs::path& dir, const ReportOptions& opt) {
  ReportResult rr;
  std::vector<ConditionResult> conds = load_conditions(dir);
  const std::optional<SweepRecord> sweep = read_sweep_record(dir);  // load_conditions read it already: valid or absent
  // what the sweep expected, what failed
  std::vector<std::pair<std::string, std::string>> failures;
  if (sweep)
    for (const std::string& n : sweep->conditions) {
      const bool done = std::any_of(conds.begin(), conds.end(), [&](const ConditionResult& r) { return r.name == n; });
      if (!done) rr.missing.push_back(n);
    }
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string f = e.path().filename().string();
    const std::string suffix = ".error.txt";
    if (f.size() > suffix.size() && f.compare(f.size() - suffix.size(), suffix.size(), suffix) == 0) {
      failures.emplace_back(f.substr(0, f.size() - suffix.size()), read_text(e.path()));
      rr.failed.push_back(failures.back().first);
    }
  }
  std::sort(failures.begin(), failures.end());
  if (conds.empty())
    throw std::runtime_error(dir.string() + ": no finished condition (no <condition>/summary.json with e80_J); run `millsound sweep` first" +
                             (failures.empty() ? std::string() : " (" + std::to_string(failures.size()) + " failed, see *.error.txt)"));
  rr.conditions = conds.size();
  // the figures need Python: say so before anything is written
  if (!opt.script.empty() && !drum::program_runs(opt.python))
    throw std::runtime_error(opt.python.string() +
                             ": Python interpreter not found or not executable. The report's figures are drawn by " +
                             opt.script.filename().string() +
                             ", which needs Debian's /usr/bin/python3 with python3-numpy and python3-matplotlib "
                             "(`sudo apt-get install python3 python3-numpy python3-matplotlib`); pass --python PATH "
                             "for another Python 3 that has numpy and matplotlib, or --no-plots for the data, tables "
                             "and fit without figures");

  // report settings: options override the sweep file's [report] table
  std::size_t sensor = 0;
  std::vector<std::size_t> peaks;
  std::string featured;
  if (sweep) {
    sensor = sweep->report.sensor;
    peaks = sweep->report.peaks;
    featured = sweep->report.featured;
  }
  if (opt.sensor) sensor = *opt.sensor;
  if (!opt.peaks.empty()) peaks = opt.peaks;
  if (!opt.featured.empty()) featured = opt.featured;

  // Eq. 6 fits over every condition that has the sensor's peaks
  std::vector<ConditionResult> with_peaks;
  for (const auto& c : conds)
    if (sensor < c.peaks.size()) with_peaks.push_back(c);
  std::vector<FitVariant> fits;
  fits.push_back({"ols", "ordinary least squares", {}, {}, {}});
  fits.push_back({"nnls", "non-negative least squares", {}, {}, {}});
  fits.back().options.nonnegative = true;
  if (opt.intercept) {
    fits.push_back({"ols_intercept", "ordinary least squares with intercept", {}, {}, {}});
    fits.back().options.intercept = true;
    fits.push_back({"nnls_intercept", "non-negative least squares with intercept", {}, {}, {}});
    fits.back().options.intercept = fits.back().options.nonnegative = true;
  }
  for (auto& f : fits) {
    try {
      if (with_peaks.empty()) throw std::runtime_error("no condition has AE peaks for sensor " + std::to_string(sensor));
      f.fit = fit_eq6(with_peaks, sensor, peaks, f.options);
    } catch (const std::exception& e) {
      f.error = e.what();
      rr.warnings.push_back("Eq. 6 (" + f.title + ") not fitted: " + f.error);
    }
  }
  const FitVariant* primary = nullptr;
  for (const auto& f : fits)
    if (f.fit) {
      primary = &f;
      break;
    }

  std::optional<PeakCorrelations> correlations;
  if (primary) correlations = peak_correlations(*primary->fit, with_peaks);
  // which features carry the flow: every estimator of E80, impact rate and power, and the one for the fit file
  check_estimator_choice(opt.estimator);  // an unknown name: std::invalid_argument listing them
  std::optional<EstimatorComparison> estimators;
  std::optional<FittedEstimator> fitted;
  if (primary) {
    FeatureSettings fsettings;
    const ConditionResult& first = with_peaks.front();
    if (primary->fit->signal && !first.modes.empty()) {
      try {
        fsettings = feature_settings(*primary->fit->signal, first.modes);
      } catch (const std::invalid_argument& e) {
        rr.warnings.push_back(std::string("signal features: ") + e.what());
      }
    }
    estimators = compare_estimators(with_peaks, sensor, primary->fit->peaks, fsettings);
    fitted = fitted_estimator(*estimators, opt.estimator, sensor, primary->fit->sensor_name, fsettings);  // throws: not fittable here
  } else if (opt.estimator != kAutoEstimator) {
    throw std::invalid_argument("--estimator " + opt.estimator + ": no Eq. 6 fit was possible on this sweep, so no estimator can be fitted");
  }
  // replicates (conditions that differ only in scene.seed): every answer with its spread, trends with verdicts
  const ReplicateAnalysis replicates = analyse_replicates(conds, sensor, peaks, primary ? primary->options : fits.front().options);

  // featured condition (Figs. 2, 4): named, else the one closest to the paper's FL 0.5, 45 rpm
  const ConditionResult* feat = nullptr;
  for (const auto& c : conds)
    if (c.name == featured) feat = &c;
  if (!featured.empty() && !feat) rr.warnings.push_back("featured condition '" + featured + "' has no result; using the closest to FL 0.5, 45 rpm");
  if (!feat) {
    double best = 1e300;
    for (const auto& c : conds) {
      const double d = std::abs(c.fill_level_requested - 0.5) * 100.0 + std::abs(c.rpm - 45.0);  // 0.01 FL ~ 1 rpm
      if (d < best) best = d, feat = &c;
    }
  }

  const fs::path rep = dir / "report";
  const fs::path data = rep / "data";
  fs::create_directories(data);
  using acoustics::write_text_atomically;

  // conditions table
  std::ostringstream ct;
  ct << "name,fill_level_requested,fill_level,rpm,particles,impacts,e80_J,e50_J,power_W,froude,critical_speed_fraction,"
        "bed_rotation_ratio,shell_layer_rotation_ratio,corotating_fraction,airborne_fraction,surface_angle_deg,froude_bed,regime,"
        "e80_fitted_J,e80_loo_J\n";
  nlohmann::json table = nlohmann::json::array();
  for (const auto& c : conds) {
    double fitted = NAN, loo = NAN;
    if (primary) {
      const auto& names = primary->fit->conditions;
      const auto it = std::find(names.begin(), names.end(), c.name);
      if (it != names.end()) {
        const auto k = static_cast<std::size_t>(it - names.begin());
        fitted = primary->fit->result.fitted_j[k];
        if (k < primary->fit->result.loo_predictions_j.size()) loo = primary->fit->result.loo_predictions_j[k];
      }
    }
    const FlowMeasures& fm = c.regime.measures;
    ct << csv_escape(c.name) << ',' << g17(c.fill_level_requested) << ',' << g17(c.fill_level) << ',' << g17(c.rpm) << ','
       << c.particles << ',' << c.impacts << ',' << g17(c.e80_J) << ',' << g17(c.e50_J) << ',' << g17(c.power_W) << ','
       << g17(c.regime.froude) << ',' << g17(c.regime.critical_speed_fraction) << ',' << g17(fm.bed_rotation_ratio.value_or(NAN)) << ','
       << g17(fm.shell_layer_rotation_ratio.value_or(NAN)) << ',' << g17(fm.corotating_fraction.value_or(NAN)) << ','
       << g17(fm.airborne_fraction.value_or(NAN)) << ',' << g17(fm.surface_angle_deg.value_or(NAN)) << ','
       << g17(c.regime.froude_bed) << ',' << c.regime.name << ',' << g17(fitted) << ',' << g17(loo) << '\n';
    nlohmann::json row = {{"name", c.name}, {"fill_level_requested", c.fill_level_requested}, {"fill_level", c.fill_level},
                          {"rpm", c.rpm}, {"particles", c.particles}, {"impacts", c.impacts}, {"onsets", c.onsets},
                          {"e80_J", c.e80_J}, {"e50_J", c.e50_J}, {"e80_all_J", c.e80_all_J}, {"power_W", c.power_W},
                          {"froude", c.regime.froude}, {"critical_speed_fraction", c.regime.critical_speed_fraction},
                          {"froude_bed", c.regime.froude_bed}, {"regime", c.regime.name},
                          {"regime_reason", c.regime.reason}, {"wall_s", c.wall_s},
                          {"simulated_s", c.simulated_s}, {"particle_steps_per_s", c.particle_steps_per_s}};
    if (fm.bed_rotation_ratio) row["bed_rotation_ratio"] = *fm.bed_rotation_ratio;
    if (fm.shell_layer_rotation_ratio) row["shell_layer_rotation_ratio"] = *fm.shell_layer_rotation_ratio;
    if (fm.corotating_fraction) row["corotating_fraction"] = *fm.corotating_fraction;
    if (fm.airborne_fraction) row["airborne_fraction"] = *fm.airborne_fraction;
    if (fm.surface_angle_deg) row["surface_angle_deg"] = *fm.surface_angle_deg;
    if (std::isfinite(fitted)) row["e80_fitted_J"] = fitted;
    if (std::isfinite(loo)) row["e80_loo_J"] = loo;
    if (sensor < c.peaks.size()) {
      nlohmann::json p = nlohmann::json::array();
      for (const auto& pk : c.peaks[sensor]) p.push_back({{"f_hz", pk.f_hz}, {"amplitude_pa", pk.amplitude_pa}});
      row["peaks"] = p;
    }
    table.push_back(row);
  }
  write_text_atomically(data / "conditions.csv", ct.str());
  write_text_atomically(data / "groups.csv", groups_csv(replicates, sensor));  // Figs. 3b and power: error bars
  if (estimators) {
    write_text_atomically(data / "estimators.csv", estimators_csv(*estimators));
    write_text_atomically(data / "features.csv", features_csv(*estimators, conds));
  }

  // Fig. 3a: cumulative impact-energy distributions (the drum summary's energy_distribution)
  std::ostringstream f3;
  f3 << "name,fill_level,rpm,energy_J,fraction\n";
  for (const auto& c : conds)
    for (const drum::EnergyQuantile& q : c.run.energy_distribution)
      f3 << csv_escape(c.name) << ',' << g17(c.fill_level_requested) << ',' << g17(c.rpm) << ',' << g17(q.energy_J) << ','
         << g17(q.fraction) << '\n';
  write_text_atomically(data / "fig3a.csv", f3.str());

  nlohmann::json figures = nlohmann::json::array();
  const auto figure = [&](const std::string& id, const std::string& title, bool svg) {
    figures.push_back({{"id", id}, {"title", title}, {"svg", svg}});
  };
  figure("fig3a", "Fig. 3a: cumulative distribution of particle-wall impact energy", true);
  figure("fig3b", "Fig. 3b: E80 vs rotation speed", true);
  figure("power", "Power draw vs rotation speed", true);

  // Fig. 5: predicted vs simulated E80
  if (primary) {
    std::ostringstream f5;
    f5 << "name,fill_level,rpm,e80_J,fitted_J,loo_J\n";
    const auto& r = primary->fit->result;
    for (std::size_t k = 0; k < primary->fit->conditions.size(); ++k) {
      const auto& c = *std::find_if(conds.begin(), conds.end(), [&](const ConditionResult& x) { return x.name == primary->fit->conditions[k]; });
      f5 << csv_escape(c.name) << ',' << g17(c.fill_level_requested) << ',' << g17(c.rpm) << ',' << g17(c.e80_J) << ','
         << g17(r.fitted_j[k]) << ',' << g17(k < r.loo_predictions_j.size() ? r.loo_predictions_j[k] : NAN) << '\n';
    }
    write_text_atomically(data / "fig5.csv", f5.str());
    figure("fig5", "Fig. 5: E80 predicted by Eq. 6 (" + primary->title + ") vs simulated", true);
    if (r.r2) figures.back()["r2"] = *r.r2;  // printed in the figure, as report.md prints them
    if (r.loo_rmse_j) figures.back()["loo_rmse_J"] = *r.loo_rmse_j;
  }

  if (estimators) figure("estimators", "Held-out error of each estimator of E80, impact rate and power draw", true);

  // Figs. 2, 4a, 4b from the featured condition's files
  const double drum_radius = 0.5 * drum::scene_drum_diameter_m(feat->run);
  if (fs::exists(feat->dir / "final.vtp")) {
    const std::string vtp = read_text(feat->dir / "final.vtp");
    const auto pts = vtp_array(vtp, ""), rad = vtp_array(vtp, "radius"), spd = vtp_array(vtp, "speed");
    const std::size_t n = spd.size();
    if (n > 0 && pts.size() == 3 * n && rad.size() == n) {
      std::ostringstream f2;
      f2 << "x_m,y_m,radius_m,speed_mps\n";
      for (std::size_t i = 0; i < n; ++i) f2 << g17(pts[3 * i]) << ',' << g17(pts[3 * i + 1]) << ',' << g17(rad[i]) << ',' << g17(spd[i]) << '\n';
      write_text_atomically(data / "fig2.csv", f2.str());
      figure("fig2", "Fig. 2: cross-section of the flow, " + feat->name + " (colour = speed)", true);
    } else {
      rr.warnings.push_back(feat->name + "/final.vtp: could not read points, radius and speed; Fig. 2 omitted");
    }
  } else {
    rr.warnings.push_back(feat->name + ": no final.vtp (output.snapshots = false?); Fig. 2 omitted");
  }
  {
    std::vector<double> t, p;
    std::string hx, hy;
    if (read_csv_column(feat->dir / "signal.csv", sensor + 1, t, p, hx, hy)) {
      std::ostringstream f4;
      f4 << "t_s,pressure_pa\n";
      for (std::size_t i = 0; i < t.size(); ++i) f4 << g17(t[i]) << ',' << g17(p[i]) << '\n';
      write_text_atomically(data / "fig4a.csv", f4.str());
      figure("fig4a", "Fig. 4a: AE signal at sensor " + hy + ", " + feat->name, false);
    } else {
      rr.warnings.push_back(feat->name + "/signal.csv: no column for sensor " + std::to_string(sensor) + "; Fig. 4a omitted");
    }
  }
  {
    std::vector<double> f, a;
    std::string hx, hy;
    if (read_csv_column(feat->dir / "spectrum.csv", sensor + 1, f, a, hx, hy)) {
      std::ostringstream f4;
      f4 << "f_hz,amplitude_pa\n";
      for (std::size_t i = 0; i < f.size(); ++i) f4 << g17(f[i]) << ',' << g17(a[i]) << '\n';
      write_text_atomically(data / "fig4b.csv", f4.str());
      std::ostringstream pk;
      pk << "label,f_hz,amplitude_pa\n";
      if (sensor < feat->peaks.size())
        for (std::size_t i = 0; i < feat->peaks[sensor].size(); ++i)
          pk << 'P' << i + 1 << ',' << g17(feat->peaks[sensor][i].f_hz) << ',' << g17(feat->peaks[sensor][i].amplitude_pa) << '\n';
      write_text_atomically(data / "fig4b_peaks.csv", pk.str());
      figure("fig4b", "Fig. 4b: AE amplitude spectrum at sensor " + hy + ", " + feat->name, false);
    } else {
      rr.warnings.push_back(feat->name + "/spectrum.csv: no column for sensor " + std::to_string(sensor) + "; Fig. 4b omitted");
    }
  }
  const nlohmann::json meta = {{"width_px", kFigureWidthPx}, {"height_px", kFigureHeightPx}, {"featured", feat->name},
                               {"drum_radius_m", drum_radius}, {"figures", figures}};
  write_text_atomically(data / "meta.json", meta.dump(2) + "\n");

  // report.json and the fit file for `millsound predict`
  nlohmann::json fits_json = nlohmann::json::object();
  for (const auto& f : fits) fits_json[f.id] = f.fit ? eq6_to_json(*f.fit) : nlohmann::json{{"error", f.error}};
  if (primary) {
    nlohmann::json fit_file = eq6_to_json(*primary->fit);
    fit_file["estimator"] = estimator_to_json(*fitted);
    write_text_atomically(dir / "eq6_fit.json", fit_file.dump(2) + "\n");
  }
  rr.json = dir / "report.json";
  rr.markdown = dir / "report.md";
  nlohmann::json fails = nlohmann::json::array();
  for (const auto& [n, m] : failures) fails.push_back({{"name", n}, {"error", m}});
  double total_wall = 0.0;
  for (const auto& c : conds) total_wall += c.wall_s;
  const nlohmann::json report = {
      {"sweep", sweep ? sweep->name : ""},
      {"protocol", sweep ? sweep->protocol : ProtocolRecord{}},  // how the conditions started (sweep.json)
      {"conditions", table},
      {"missing", rr.missing},
      {"failed", fails},
      {"featured", feat->name},
      {"fit_sensor", sensor},
      {"fits", fits_json},
      {"primary_fit", primary ? primary->id : ""},
      {"regime_thresholds", {{"source", "Mellmann, Powder Technol. 118 (2001) 251-270 (forms of motion; Table 1 Froude ranges)"},
                             {"slip_shell_layer_ratio", kSlipShellLayerRatio},
                             {"centrifuging_corotating_fraction", kCentrifugingCorotatingFraction},
                             {"cataracting_airborne_fraction", kCataractingAirborneFraction},
                             {"rolling_cascading", kFroudeRollingCascading},
                             {"cascading_cataracting", kFroudeCascadingCataracting},
                             {"cataracting_centrifuging", kFroudeCataractingCentrifuging}}},
      {"peak_correlations", correlations ? nlohmann::json{{"peaks", correlations->peaks},
                                                          {"with_e80", json_numbers(correlations->with_e80)},
                                                          {"with_impact_rate", json_numbers(correlations->with_impact_rate)},
                                                          {"e80_with_impact_rate", json_number(correlations->e80_with_impact_rate)}}
                                         : nlohmann::json()},
      {"replicates", replicates_to_json(replicates, conds, sensor)},
      {"estimators", estimators ? estimators_to_json(*estimators) : nlohmann::json()},
      {"estimator", fitted ? fitted->label() : ""},
      {"estimator_choice", fitted ? fitted->choice : ""},
      {"condition_wall_s_total", total_wall},
      {"warnings", rr.warnings}};
  write_text_atomically(rr.json, report.dump(2) + "\n");

  // report.md
  std::ostringstream md;
  md << "# millsound sweep report" << (report["sweep"].get<std::string>().empty() ? "" : ": " + report["sweep"].get<std::string>()) << "\n\n";
  md << conds.size() << " finished condition(s)";
  if (!rr.missing.empty()) md << ", " << rr.missing.size() << " of the sweep's " << sweep->conditions.size() << " without a result";
  md << ". Figures 2 and 4 show **" << feat->name << "**. Condition wall time in total: " << g4(total_wall) << " s.\n\n";
  if (sweep && sweep->protocol.mode == Protocol::chain) {
    const ChainSpec& p = sweep->protocol.chain;
    md << "Protocol: **chain** along `" << p.axis << "`: the first value of each chain from its settled bed at rest, "
       << g4(p.first_spin_up_s) << " s of rotation before its record; each next one from the previous condition's "
       << "final state, " << g4(p.spin_up_s) << " s at its own value before its record (`protocol = \"independent\"`: "
       << "every condition from rest, as the sweep's time.* keys say).\n\n";
  }
  if (!failures.empty()) {
    md << "## Failed conditions\n\n";
    for (const auto& [n, m] : failures) md << "- `" << n << "`: " << m << (m.empty() || m.back() != '\n' ? "\n" : "");
    md << "\n";
  }
  if (!rr.missing.empty()) {
    md << "Missing (not run yet, running in another shard, failed or interrupted): ";
    for (std::size_t i = 0; i < rr.missing.size(); ++i) md << (i ? ", " : "") << '`' << rr.missing[i] << '`';
    md << "\n\n";
  }
  md << "## Figures\n\n";
  for (const auto& f : figures) md << "### " << f["title"].get<std::string>() << "\n\n![" << f["id"].get<std::string>() << "](report/"
                                   << f["id"].get<std::string>() << ".png)\n\n";
  md << "## Eq. 6: E80 = Σ w_i P_i\n\n";
  for (const auto& f : fits) {
    md << "### " << f.title << "\n\n";
    if (!f.fit) {
      md << "Not fitted: " << f.error << "\n\n";
      continue;
    }
    const auto& r = f.fit->result;
    md << "| peak | f (Hz) | w (J/Pa) |\n|---|---|---|\n";
    for (std::size_t k = 0; k < f.fit->peaks.size(); ++k)
      md << "| P" << f.fit->peaks[k] << " | " << g4(f.fit->peak_frequencies_hz[k]) << " | " << g4(r.weights_j_per_pa[k]) << " |\n";
    if (r.intercept) md << "| intercept c (J) | | " << g4(r.intercept_j) << " |\n";
    md << "\n" << r.conditions << " conditions, sensor `" << f.fit->sensor_name << "`; R² = " << (r.r2 ? g4(*r.r2) : std::string("n/a"))
       << ", RMSE = " << g4(r.rmse_j) << " J, leave-one-out RMSE = " << (r.loo_rmse_j ? g4(*r.loo_rmse_j) + " J" : std::string("n/a"))
       << ", condition number " << g4(r.condition_number) << (r.rank_deficient ? " (rank deficient)" : "") << ".\n";
    for (const auto& w : r.warnings) md << "- " << w << "\n";
    md << "\n";
  }
  if (correlations) {
    md << "### How the peaks follow E80 and the impact rate\n\nPearson correlation over the " << primary->fit->conditions.size()
       << " fitted conditions (sensor `" << primary->fit->sensor_name << "`). Eq. 6 needs peaks that follow E80, a quantile of the "
          "energy per impact; a peak's amplitude sums the impacts near the sensor, so it also follows how many there are.\n\n"
          "| peak | r(P, E80) | r(P, impacts/s) |\n|---|---|---|\n";
    auto r3 = [](double v) { return std::isfinite(v) ? g4(v) : std::string("n/a"); };
    for (std::size_t k = 0; k < correlations->peaks.size(); ++k)
      md << "| P" << correlations->peaks[k] << " | " << r3(correlations->with_e80[k]) << " | " << r3(correlations->with_impact_rate[k]) << " |\n";
    md << "\nr(E80, impacts/s) = " << r3(correlations->e80_with_impact_rate) << ".\n\n";
  }
  if (estimators) md << estimators_markdown(*estimators, conds, *fitted);
  md << replicates_markdown(replicates, conds, sensor);
  md << "## Conditions\n\n| condition | FL req. | FL | N (rpm) | particles | impacts | E80 (J) | E50 (J) | power (W) | Fr | N/N_c "
        "| bed | wall layer | co-rot. | airborne | angle (°) | regime | E80 fit (J) | E80 LOO (J) |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  auto cell = [&](const nlohmann::json& row, const char* key) { return row.contains(key) ? g4(row[key]) : std::string(); };
  for (const auto& row : table) {
    md << "| " << row["name"].get<std::string>() << " | " << g4(row["fill_level_requested"]) << " | " << g4(row["fill_level"]) << " | "
       << g4(row["rpm"]) << " | " << row["particles"].get<std::int64_t>() << " | " << row["impacts"].get<std::int64_t>() << " | "
       << g4(row["e80_J"]) << " | " << g4(row["e50_J"]) << " | " << g4(row["power_W"]) << " | " << g4(row["froude"]) << " | "
       << g4(row["critical_speed_fraction"]) << " | " << cell(row, "bed_rotation_ratio") << " | " << cell(row, "shell_layer_rotation_ratio")
       << " | " << cell(row, "corotating_fraction") << " | " << cell(row, "airborne_fraction") << " | " << cell(row, "surface_angle_deg")
       << " | " << row["regime"].get<std::string>() << " | " << cell(row, "e80_fitted_J") << " | " << cell(row, "e80_loo_J") << " |\n";
  }
  md << "\nColumns: bed = the bed's mean rotation (angular momentum / moment of inertia) and wall layer = the rotation of the "
        "balls within 1.5 d of the shell, both / Ω; co-rot. = fraction of balls turning faster than Ω/2; airborne = fraction "
        "in flight above the bed (fewer than "
     << drum::kAirborneMaxNeighbours + 1 << " ball centres within " << drum::kAirborneNeighbourRadius
     << " d, off the shell); angle = dynamic angle of repose; recording-window means. Fr = Ω² R / g and N/N_c = √Fr are the "
        "shell's.\n\nRegime (forms of motion of Mellmann, Powder Technol. 118 (2001) 251–270), in this order: slipping when "
        "the wall layer turns at less than "
     << kSlipShellLayerRatio << " Ω (the smooth shell slides under the bed); centrifuging when at least " << kCentrifugingCorotatingFraction
     << " of the balls co-rotate; cataracting when at least " << kCataractingAirborneFraction
     << " of the balls are airborne; otherwise rolling below Fr_bed = (r Ω)² R / g = 10^-2.5 (r = wall layer), cascading "
        "above. Summaries without these measurements fall back to Mellmann's Froude ranges on Fr_bed (cascading < 0.1 ≤ "
        "cataracting < 1 ≤ centrifuging). Each condition's deciding test is `regime_reason` in report.json.\n";
  if (!rr.warnings.empty()) {
    md << "\n## Warnings\n\n";
    for (const auto& w : rr.warnings) md << "- " << w << "\n";
  }
  write_text_atomically(rr.markdown, md.str());

  // figures
  if (!opt.script.empty()) {
    if (!fs::exists(opt.script)) throw std::runtime_error(opt.script.string() + ": plotting script not found (pass --script PATH)");
    std::error_code ec;
    fs::copy_file(opt.script, rep / opt.script.filename(), fs::copy_options::overwrite_existing, ec);  // re-plot by hand
    const fs::path log = rep / "plot.log";
    drum::run_python_script(opt.python, opt.script, {data.string(), rep.string()}, log,
                            " -- the data files are in " + data.string() + " and report.md is written");
    for (const auto& f : figures) {
      const fs::path png = rep / (f["id"].get<std::string>() + ".png");
      const auto size = png_size(png);
      if (!size) throw std::runtime_error(png.string() + ": the plotting script did not write this PNG (see " + log.string() + ")");
      if (size->width != kFigureWidthPx || size->height != kFigureHeightPx)
        throw std::runtime_error(png.string() + ": " + std::to_string(size->width) + "x" + std::to_string(size->height) +
                                 " pixels, expected " + std::to_string(kFigureWidthPx) + "x" + std::to_string(kFigureHeightPx));
      rr.figures.push_back(png);
    }
  }
  return rr;
}

}  // namespace millsound::study
