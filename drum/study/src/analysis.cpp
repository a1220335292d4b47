// Analysis of finished sweep conditions: summary reading, the Eq. 6 fit and its JSON, peak correlations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "millsound/study/analysis.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

namespace {

double num(const nlohmann::json& j, const char* key, const std::string& origin) {
  if (!j.contains(key) || !j.at(key).is_number())
    throw std::runtime_error(origin + ": summary has no numeric '" + key + "' (is it a drum run's summary.json?)");
  return j.at(key).get<double>();
}

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

}  // namespace

ConditionResult condition_from_summary(const nlohmann::json& s, const std::string& name, const fs::path& dir,
                                       const std::string& origin) {
  ConditionResult c;
  c.name = name;
  c.dir = dir;
  c.summary = s;
  c.rpm = num(s, "rpm", origin);
  c.fill_level = num(s, "fill_level", origin);
  c.fill_level_requested = s.value("fill_level_requested", c.fill_level);
  c.particles = static_cast<std::int64_t>(num(s, "particles", origin));
  c.impacts = static_cast<std::int64_t>(num(s, "impacts", origin));
  c.onsets = s.value("onsets", c.impacts);
  c.e80_J = num(s, "e80_J", origin);
  c.e50_J = s.value("e50_J", 0.0);
  c.e80_all_J = s.value("e80_all_J", c.e80_J);
  c.power_W = num(s, "power_W", origin);
  auto optional_number = [&](const char* key) -> std::optional<double> {
    if (s.contains(key) && s.at(key).is_number()) return s.at(key).get<double>();
    return std::nullopt;
  };
  FlowMeasures m;
  m.shell_layer_rotation_ratio = optional_number("shell_layer_rotation_ratio");
  m.corotating_fraction = optional_number("corotating_fraction");
  m.airborne_fraction = optional_number("airborne_fraction");
  m.bed_rotation_ratio = optional_number("bed_rotation_ratio");
  m.surface_angle_deg = optional_number("surface_angle_deg");
  c.regime = classify_regime(num(s, "froude", origin), m);
  c.wall_s = s.value("wall_s", 0.0);
  c.simulated_s = s.value("simulated_s", 0.0);
  c.particle_steps_per_s = s.value("particle_steps_per_s", 0.0);
  c.steps = s.value("steps", std::int64_t{0});
  // AE peaks: summary.acoustics.peaks = [{sensor, modes: [{f_hz, amplitude_pa}], top}] (or top-level peaks)
  const nlohmann::json* peaks = nullptr;
  if (s.contains("acoustics") && s["acoustics"].contains("peaks")) peaks = &s["acoustics"]["peaks"];
  else if (s.contains("peaks")) peaks = &s["peaks"];
  if (peaks && peaks->is_array()) {
    for (const auto& ch : *peaks) {
      std::string unnamed = "s";  // appended, not "s" + ...: g++ 12 flags that with a false -Wrestrict at -O3
      unnamed += std::to_string(c.sensors.size());
      c.sensors.push_back(ch.value("sensor", unnamed));
      std::vector<acoustics::Peak> row;
      for (const auto& p : ch.at("modes")) row.push_back({p.at("f_hz").get<double>(), p.at("amplitude_pa").get<double>()});
      c.peaks.push_back(std::move(row));
    }
  }
  return c;
}

std::vector<ConditionResult> load_conditions(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory (give the --out directory of a sweep)");
  std::vector<std::string> order;
  if (fs::exists(dir / "sweep.json")) {
    const nlohmann::json sw = read_json(dir / "sweep.json");
    if (sw.contains("conditions"))
      for (const auto& c : sw["conditions"]) order.push_back(c.at("name").get<std::string>());
  }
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
    out.push_back(condition_from_summary(read_json(d / "summary.json"), n, d, (d / "summary.json").string()));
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
    const double record_s = it->summary.value("record_s", 0.0);
    rate.push_back(it->summary.value("impacts_per_s", record_s > 0.0 ? static_cast<double>(it->impacts) / record_s : static_cast<double>(it->impacts)));
  }
  for (const auto& col : p) pc.with_e80.push_back(pearson(col, e80)), pc.with_impact_rate.push_back(pearson(col, rate));
  pc.e80_with_impact_rate = pearson(e80, rate);
  return pc;
}

}  // namespace millsound::study
