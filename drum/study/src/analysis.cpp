// Analysis of finished sweep conditions: summary reading, the Eq. 6 fit and its JSON, peak correlations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "millsound/study/analysis.hpp"
#include "millsound/study/json_file.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

ConditionResult condition_from_summary(const nlohmann::json& s, const std::string& name, const fs::path& dir,
                                       const std::string& origin) {
  ConditionResult c;
  c.name = name;
  c.dir = dir;
  try {
    c.run = s.get<drum::RunSummary>();
  } catch (const drum::SummaryError& e) {
    throw std::runtime_error(origin + ": " + e.what());
  }
  const drum::RunSummary& r = c.run;
  c.rpm = r.rpm;
  c.fill_level = r.fill_level;
  c.fill_level_requested = r.fill_level_requested;
  c.particles = r.particles;
  c.impacts = static_cast<std::int64_t>(r.statistics.impacts);
  c.onsets = static_cast<std::int64_t>(r.statistics.onsets);
  c.e80_J = r.statistics.e80_J;
  c.e50_J = r.statistics.e50_J;
  c.e80_all_J = r.statistics.e80_all_J;
  c.power_W = r.power_W;
  FlowMeasures m;
  m.shell_layer_rotation_ratio = r.shell_layer_rotation_ratio;
  m.corotating_fraction = r.corotating_fraction;
  m.airborne_fraction = r.airborne_fraction;
  m.bed_rotation_ratio = r.bed_rotation_ratio;
  m.surface_angle_deg = r.surface_angle_deg;
  c.regime = classify_regime(r.froude, m);
  c.wall_s = r.wall_s;
  c.simulated_s = r.simulated_s;
  c.particle_steps_per_s = r.particle_steps_per_s;
  c.steps = static_cast<std::int64_t>(r.steps);
  // AE peaks: summary.acoustics.peaks = [{sensor, modes: [{f_hz, amplitude_pa}], top}]
  for (drum::SensorPeaks& p : drum::sensor_peaks(r)) {
    c.sensors.push_back(std::move(p.sensor));
    c.peaks.push_back(std::move(p.modes));
  }
  return c;
}

std::vector<ConditionResult> load_conditions(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory (give the --out directory of a sweep)");
  std::vector<std::string> order;
  if (const auto sweep = read_sweep_record(dir)) order = sweep->conditions;
  std::vector<std::string> others;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (!e.is_directory() || n.empty() || n[0] == '.' || n == "report") continue;
    if (std::find(order.begin(), order.end(), n) == order.end()) others.push_back(n);
  }
  std::sort(others.begin(), others.end());
  order.insert(order.end(), others.begin(), others.end());
  std::vector<ConditionResult> out;
  for (const auto& n : order) {
    const fs::path d = dir / n;
    if (condition_state(d) != ConditionState::finished) continue;
    out.push_back(condition_from_summary(read_json_file(d / "summary.json"), n, d, (d / "summary.json").string()));
  }
  return out;
}

std::vector<double> peak_row(const ConditionResult& c, std::size_t sensor, const std::vector<std::size_t>& peaks) {
  if (sensor >= c.peaks.size())
    throw std::runtime_error(c.name + ": has " + std::to_string(c.peaks.size()) + " sensors with AE peaks, sensor index " +
                             std::to_string(sensor) + " requested (does the scene have sensors and acoustics.enabled?)");
  std::vector<double> row;
  for (std::size_t p : peaks) {
    if (p < 1 || p > c.peaks[sensor].size())
      throw std::runtime_error(c.name + ": peak P" + std::to_string(p) + " requested, sensor " + c.sensors[sensor] + " has P1..P" +
                               std::to_string(c.peaks[sensor].size()));
    row.push_back(c.peaks[sensor][p - 1].amplitude_pa);
  }
  return row;
}

Eq6Fit fit_eq6(const std::vector<ConditionResult>& conds, std::size_t sensor, std::vector<std::size_t> peaks,
               const acoustics::FitOptions& options) {
  if (conds.empty()) throw std::invalid_argument("Eq. 6 fit: no finished conditions");
  if (peaks.empty()) {
    if (sensor >= conds.front().peaks.size()) peak_row(conds.front(), sensor, {});  // throws the explanation
    for (std::size_t i = 1; i <= conds.front().peaks[sensor].size(); ++i) peaks.push_back(i);
  }
  Eq6Fit f;
  f.sensor = sensor;
  f.peaks = peaks;
  Eigen::MatrixXd x(static_cast<Eigen::Index>(conds.size()), static_cast<Eigen::Index>(peaks.size()));
  Eigen::VectorXd y(static_cast<Eigen::Index>(conds.size()));
  f.peak_frequencies_hz.assign(peaks.size(), 0.0);
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const auto row = peak_row(conds[i], sensor, peaks);
    for (std::size_t k = 0; k < row.size(); ++k) {
      x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = row[k];
      f.peak_frequencies_hz[k] += conds[i].peaks[sensor][peaks[k] - 1].f_hz / static_cast<double>(conds.size());
    }
    y(static_cast<Eigen::Index>(i)) = conds[i].e80_J;
    f.conditions.push_back(conds[i].name);
    f.e80_J.push_back(conds[i].e80_J);
  }
  f.sensor_name = conds.front().sensors[sensor];
  f.result = acoustics::fit_e80(x, y, options);
  return f;
}

nlohmann::json eq6_to_json(const Eq6Fit& f) {
  return {{"equation", "E80 = sum_i w_i P_i (+ c), paper Eq. 6; w in J/Pa, P in Pa"},
          {"sensor", f.sensor},
          {"sensor_name", f.sensor_name},
          {"peaks", f.peaks},
          {"peak_frequencies_hz", f.peak_frequencies_hz},
          {"conditions", f.conditions},
          {"e80_J", f.e80_J},
          {"fit", acoustics::regression_to_json(f.result)}};
}

Eq6Fit eq6_from_json(const nlohmann::json& j) {
  Eq6Fit f;
  try {
    f.sensor = j.at("sensor").get<std::size_t>();
    f.sensor_name = j.value("sensor_name", "");
    f.peaks = j.at("peaks").get<std::vector<std::size_t>>();
    f.peak_frequencies_hz = j.value("peak_frequencies_hz", std::vector<double>{});
    f.conditions = j.value("conditions", std::vector<std::string>{});
    f.e80_J = j.value("e80_J", std::vector<double>{});
    f.result = acoustics::regression_from_json(j.at("fit"));
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("Eq. 6 fit file: ") + e.what() +
                                " (expected the eq6_fit.json that `millsound report` writes)");
  }
  if (f.peaks.size() != f.result.weights_j_per_pa.size())
    throw std::invalid_argument("Eq. 6 fit file: " + std::to_string(f.peaks.size()) + " peaks but " +
                                std::to_string(f.result.weights_j_per_pa.size()) + " weights");
  return f;
}

double predict_e80(const Eq6Fit& fit, const ConditionResult& c) {
  const auto row = peak_row(c, fit.sensor, fit.peaks);
  return acoustics::predict_e80(fit.result, Eigen::Map<const Eigen::VectorXd>(row.data(), static_cast<Eigen::Index>(row.size())));
}

double pearson(const std::vector<double>& a, const std::vector<double>& b) {
  const std::size_t n = a.size();
  if (n != b.size()) throw std::invalid_argument("pearson: series of " + std::to_string(n) + " and " + std::to_string(b.size()) + " values");
  if (n < 2) return NAN;
  double ma = 0.0, mb = 0.0;
  for (std::size_t k = 0; k < n; ++k) ma += a[k], mb += b[k];
  ma /= static_cast<double>(n), mb /= static_cast<double>(n);
  double sab = 0.0, saa = 0.0, sbb = 0.0;
  for (std::size_t k = 0; k < n; ++k) sab += (a[k] - ma) * (b[k] - mb), saa += (a[k] - ma) * (a[k] - ma), sbb += (b[k] - mb) * (b[k] - mb);
  if (!(saa > 0.0) || !(sbb > 0.0)) return NAN;
  return sab / std::sqrt(saa * sbb);
}

PeakCorrelations peak_correlations(const Eq6Fit& fit, const std::vector<ConditionResult>& conditions) {
  PeakCorrelations pc;
  pc.peaks = fit.peaks;
  std::vector<std::vector<double>> p(fit.peaks.size());
  std::vector<double> e80, rate;
  for (const auto& name : fit.conditions) {
    const auto it = std::find_if(conditions.begin(), conditions.end(), [&](const ConditionResult& c) { return c.name == name; });
    if (it == conditions.end()) throw std::runtime_error("peak_correlations: fitted condition '" + name + "' is not among the conditions");
    const std::vector<double> row = peak_row(*it, fit.sensor, fit.peaks);
    for (std::size_t k = 0; k < row.size(); ++k) p[k].push_back(row[k]);
    e80.push_back(it->e80_J);
    rate.push_back(it->run.statistics.impacts_per_s);
  }
  for (const auto& col : p) pc.with_e80.push_back(pearson(col, e80)), pc.with_impact_rate.push_back(pearson(col, rate));
  pc.e80_with_impact_rate = pearson(e80, rate);
  return pc;
}

}  // namespace millsound::study
