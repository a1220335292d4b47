// Analysis of finished sweep conditions: summary reading, the Eq. 6 fit and its JSON, peak correlations.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <stdexcept>

#include "millsound/drum/api.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/json_file.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::study {
namespace fs = std::filesystem;

namespace {

// The settings a condition's peaks were measured with (its scene's acoustics, its acoustics report's sample
// count), or nullopt with the reason.
std::optional<SignalSettings> signal_settings_of(const ConditionResult& c, std::string& why, std::vector<acoustics::Mode>& modes) {
  if (!c.run.acoustics) {
    why = c.name + ": its summary has no acoustics report with the signal length";
    return std::nullopt;
  }
  if (!c.run.scene) {
    why = c.name + ": its summary has no scene (written by an older millsound) to say how the peaks were measured";
    return std::nullopt;
  }
  SignalSettings st;
  try {
    const acoustics::AcousticsConfig cfg = acoustics_config(*c.run.scene);
    st.sample_rate_hz = cfg.sample_rate_hz;
    st.spectrum = cfg.spectrum;
    for (const acoustics::Mode& m : cfg.modes) st.mode_frequencies_hz.push_back(m.f_hz);
    modes = cfg.modes;
    st.samples = st.samples_min = st.samples_max = c.run.acoustics->samples;
  } catch (const std::exception& e) {
    why = c.name + ": its scene's acoustics could not be read back (" + e.what() + ")";
    return std::nullopt;
  }
  return st;
}

bool same_measurement(const SignalSettings& a, const SignalSettings& b) {
  return a.sample_rate_hz == b.sample_rate_hz && a.spectrum.window == b.spectrum.window &&
         a.spectrum.welch_segments == b.spectrum.welch_segments && a.spectrum.peak_band_hz == b.spectrum.peak_band_hz &&
         a.mode_frequencies_hz == b.mode_frequencies_hz;
}

// The settings shared by every fitted condition: sample rate, spectrum options and modes equal, the signal
// length their median (min and max kept); nullopt with the reason when a condition lacks them or differs.
std::optional<SignalSettings> shared_signal_settings(const std::vector<ConditionResult>& conds, std::string& why) {
  std::optional<SignalSettings> shared;
  std::vector<std::size_t> lengths;
  for (const ConditionResult& c : conds) {
    const std::optional<SignalSettings>& st = c.signal;
    if (!st) {
      why = c.signal_note;
      return std::nullopt;
    }
    if (!shared) shared = st;
    else if (!same_measurement(*shared, *st)) {
      why = c.name + ": its peaks were measured with other settings (sample rate, spectrum window, Welch segments, band "
            "or modes) than " + conds.front().name + "'s";
      return std::nullopt;
    }
    lengths.push_back(st->samples);
  }
  if (!shared) return std::nullopt;
  std::sort(lengths.begin(), lengths.end());
  shared->samples = lengths[lengths.size() / 2];
  shared->samples_min = lengths.front();
  shared->samples_max = lengths.back();
  return shared;
}

}  // namespace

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
  c.signal = signal_settings_of(c, c.signal_note, c.modes);
  return c;
}

std::vector<ConditionResult> load_conditions(const fs::path& dir) {
  if (!fs::is_directory(dir)) throw std::runtime_error(dir.string() + ": not a directory (give the --out directory of a sweep)");
  std::vector<std::string> order, protocol_keys;
  if (const auto sweep = read_sweep_record(dir)) order = sweep->conditions, protocol_keys = sweep->protocol.keys;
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
    if (condition_state(d) != ConditionState::finished) {
      // a summary is written last and atomically: one that does not read as a finished run's was damaged
      if (fs::is_regular_file(d / "summary.json"))
        throw std::runtime_error((d / "summary.json").string() +
                                 ": damaged or not a finished drum run's summary (not valid JSON, or no e80_J); restore it, or "
                                 "delete " + d.string() + " and rerun the sweep to redo that condition");
      continue;
    }
    out.push_back(condition_from_summary(read_json_file(d / "summary.json"), n, d, (d / "summary.json").string()));
    out.back().protocol_keys = protocol_keys;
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
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    f.peak_min_pa.push_back(x.col(k).minCoeff());
    f.peak_max_pa.push_back(x.col(k).maxCoeff());
  }
  f.signal = shared_signal_settings(conds, f.signal_note);
  return f;
}

nlohmann::json eq6_to_json(const Eq6Fit& f) {
  nlohmann::json out = {{"equation", "E80 = sum_i w_i P_i (+ c), paper Eq. 6; w in J/Pa, P in Pa"},
          {"sensor", f.sensor},
          {"sensor_name", f.sensor_name},
          {"peaks", f.peaks},
          {"peak_frequencies_hz", f.peak_frequencies_hz},
          {"conditions", f.conditions},
          {"e80_J", f.e80_J},
          {"fit", acoustics::regression_to_json(f.result)}};
  out["peak_range_pa"] = {{"min", f.peak_min_pa}, {"max", f.peak_max_pa}};
  if (f.signal) {
    const SignalSettings& st = *f.signal;
    out["signal"] = {{"sample_rate_hz", st.sample_rate_hz},
                     {"samples", st.samples},
                     {"samples_min", st.samples_min},
                     {"samples_max", st.samples_max},
                     {"spectrum_window", acoustics::to_string(st.spectrum.window)},
                     {"welch_segments", st.spectrum.welch_segments},
                     {"peak_band_hz", st.spectrum.peak_band_hz},
                     {"top_k", st.spectrum.top_k},
                     {"mode_frequencies_hz", st.mode_frequencies_hz}};
  } else {
    out["signal_note"] = f.signal_note;
  }
  return out;
}

Eq6Fit eq6_from_json(const nlohmann::json& j) {
  if (!j.is_object() || !j.contains("fit") || !j.contains("peaks"))
    throw std::invalid_argument(std::string("not an Eq. 6 fit file (no \"fit\" and \"peaks\" keys") +
                                (drum::is_finished_run_summary(j) ? "; it is a run's summary.json" : "") +
                                "): give the eq6_fit.json that `millsound report DIR` writes");
  Eq6Fit f;
  try {
    f.sensor = j.at("sensor").get<std::size_t>();
    f.sensor_name = j.value("sensor_name", "");
    f.peaks = j.at("peaks").get<std::vector<std::size_t>>();
    f.peak_frequencies_hz = j.value("peak_frequencies_hz", std::vector<double>{});
    f.conditions = j.value("conditions", std::vector<std::string>{});
    f.e80_J = j.value("e80_J", std::vector<double>{});
    f.result = acoustics::regression_from_json(j.at("fit"));
    if (j.contains("peak_range_pa")) {
      f.peak_min_pa = j["peak_range_pa"].at("min").get<std::vector<double>>();
      f.peak_max_pa = j["peak_range_pa"].at("max").get<std::vector<double>>();
    }
    if (j.contains("signal")) {
      const nlohmann::json& g = j["signal"];
      SignalSettings st;
      st.sample_rate_hz = g.at("sample_rate_hz").get<double>();
      st.samples = g.at("samples").get<std::size_t>();
      st.samples_min = g.value("samples_min", st.samples);
      st.samples_max = g.value("samples_max", st.samples);
      st.spectrum.window = acoustics::parse_spectrum_window(g.at("spectrum_window").get<std::string>());
      st.spectrum.welch_segments = g.at("welch_segments").get<int>();
      st.spectrum.peak_band_hz = g.at("peak_band_hz").get<double>();
      st.spectrum.top_k = g.value("top_k", st.spectrum.top_k);
      st.mode_frequencies_hz = g.at("mode_frequencies_hz").get<std::vector<double>>();
      if (!(st.sample_rate_hz > 0.0) || st.samples == 0 || st.mode_frequencies_hz.empty())
        throw std::invalid_argument("Eq. 6 fit file: signal.sample_rate_hz, signal.samples and signal.mode_frequencies_hz must be positive / non-empty");
      f.signal = st;
    } else {
      f.signal_note = j.value("signal_note", std::string("the fit file records no signal settings (written by a millsound "
                                                         "before 2026-12-18); rerun `millsound report` on its sweep"));
    }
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
