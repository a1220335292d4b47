// Estimators of E80, impact rate and power draw from signal features: the feature columns, the held-out splits,
// fitting and scoring (estimators.hpp). Rendering and files: estimators_report.cpp.
#include "millsound/study/estimators.hpp"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <set>
#include <stdexcept>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/synthesis.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/study/windows.hpp"

namespace millsound::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRangeSlack = 1e-5;  // relative slack of the training-range check (a float WAV's rounding is ~6e-8)

std::string g4(double v) { return acoustics::number_text(v, 4, "n/a"); }

double rms_of(const std::vector<double>& a, const std::vector<double>& b, const std::vector<std::size_t>& rows) {
  double s = 0.0;
  for (std::size_t r : rows) s += (a[r] - b[r]) * (a[r] - b[r]);
  return rows.empty() ? kNaN : std::sqrt(s / static_cast<double>(rows.size()));
}

double sample_sd(const std::vector<double>& v) {
  if (v.size() < 2) return kNaN;
  double m = 0.0, s = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}

// The design of `rows`: features, target and group label per row.
struct Design {
  Eigen::MatrixXd x;
  Eigen::VectorXd y;
  std::vector<int> groups;
};

Design design_of(const std::vector<std::vector<double>>& x, const std::vector<double>& y, const std::vector<std::size_t>& group_of_row,
                 const std::vector<std::size_t>& rows) {
  Design d;
  const std::size_t p = x.empty() ? 0 : x.front().size();
  d.x.resize(static_cast<Eigen::Index>(rows.size()), static_cast<Eigen::Index>(p));
  d.y.resize(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t i = 0; i < rows.size(); ++i) {
    for (std::size_t k = 0; k < p; ++k) d.x(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(k)) = x[rows[i]][k];
    d.y(static_cast<Eigen::Index>(i)) = y[rows[i]];
    d.groups.push_back(static_cast<int>(group_of_row[rows[i]]));
  }
  return d;
}

acoustics::FitOptions options_of(const EstimatorSpec& s) {
  acoustics::FitOptions o;
  o.intercept = s.intercept;
  o.nonnegative = s.nonnegative;
  return o;
}

// One estimator trained on `d`: the regression (ridge penalty chosen by leave-one-group-out inside d), or the mean.
struct Trained {
  std::optional<acoustics::RegressionResult> fit;
  double mean = 0.0;
  double penalty = 0.0;
};

Trained train(const EstimatorSpec& s, const Design& d) {
  Trained t;
  t.mean = d.y.size() ? d.y.mean() : kNaN;
  if (s.kind == EstimatorKind::mean) return t;
  acoustics::FitOptions o = options_of(s);
  if (s.ridge) o.ridge = t.penalty = acoustics::choose_ridge_penalty(d.x, d.y, d.groups, o).penalty;
  t.fit = acoustics::fit_e80(d.x, d.y, o);
  return t;
}

double predict(const Trained& t, const std::vector<double>& row) {
  if (!t.fit) return t.mean;
  return acoustics::predict_e80(*t.fit, Eigen::Map<const Eigen::VectorXd>(row.data(), static_cast<Eigen::Index>(row.size())));
}

std::vector<std::size_t> rows_where(const std::vector<std::size_t>& group_of_row, const std::vector<bool>& train_group, bool side) {
  std::vector<std::size_t> rows;
  for (std::size_t r = 0; r < group_of_row.size(); ++r)
    if (train_group[group_of_row[r]] == side) rows.push_back(r);
  return rows;
}

std::string speed_list(const std::vector<double>& speeds) {
  if (speeds.empty()) return "";
  return g4(speeds.front()) + (speeds.size() > 1 ? "-" + g4(speeds.back()) : std::string());
}

std::string speeds_text(const std::vector<double>& speeds) {
  std::string s;
  for (std::size_t i = 0; i < speeds.size(); ++i) s += (i ? "," : "") + g4(speeds[i]);
  return s;
}

}  // namespace

namespace {
struct TargetNames {
  const char* key;    // drum::RunSummary's name of the answer
  const char* unit;
  const char* title;
};
// one row per Target, in enum order
constexpr TargetNames kTargetNames[] = {{"e80_J", "J", "E80"}, {"impacts_per_s", "1/s", "impact rate"}, {"power_W", "W", "power draw"}};
const TargetNames& names_of(Target t) { return kTargetNames[static_cast<std::size_t>(t)]; }
}  // namespace

const char* to_string(Target t) { return names_of(t).key; }
const char* unit_of(Target t) { return names_of(t).unit; }
const char* title_of(Target t) { return names_of(t).title; }

double target_value(const ConditionResult& c, Target t) {
  switch (t) {
    case Target::e80: return c.e80_J;
    case Target::impact_rate: return c.run.statistics.impacts_per_s;
    case Target::power: return c.power_W;
  }
  return kNaN;
}

const std::vector<EstimatorSpec>& estimator_specs() {
  static const std::vector<EstimatorSpec> specs = {
      {EstimatorKind::mean, "mean", "training mean (no feature)", false, false, false},
      {EstimatorKind::eq6, "eq6", "Eq. 6: sum w_i P_i, least squares through the origin (the paper's)", false, false, false},
      {EstimatorKind::eq6_nnls, "eq6_nnls", "Eq. 6 with w_i >= 0 (non-negative least squares)", false, true, false},
      {EstimatorKind::peaks, "peaks", "peaks P_i + intercept, ridge", true, false, true},
      {EstimatorKind::bands, "bands", "band mean squares (each mode's band, whole band) + intercept, ridge", true, false, true},
      {EstimatorKind::rate, "rate", "rate proxies (shot-noise rate, transient mean square) + intercept, ridge", true, false, true},
      {EstimatorKind::per_impact, "per_impact", "P_i^2 / shot-noise rate (energy per heard impact) and the rate + intercept, ridge", true,
       false, true},
      {EstimatorKind::combined, "combined", "every feature above + intercept, ridge", true, false, true},
  };
  return specs;
}

void check_estimator_choice(const std::string& choice) {
  if (choice == kAutoEstimator) return;
  try {
    (void)estimator_spec(choice);  // the one lookup of a name, and its message
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(std::string(e.what()) + " (or " + kAutoEstimator + ": for each target the one of least held-out error)");
  }
}

std::string estimator_names() {
  std::string s;
  for (const EstimatorSpec& e : estimator_specs()) s += (s.empty() ? "" : ", ") + std::string(e.name);
  return s;
}

const EstimatorSpec& estimator_spec(const std::string& name) {
  for (const EstimatorSpec& e : estimator_specs())
    if (name == e.name) return e;
  throw std::invalid_argument("unknown estimator '" + name + "'; the estimators are " + estimator_names());
}

namespace {

// The columns of an estimator, names and values together (one home for which features an estimator reads). Without
// features (f = nullptr) only the names, with `modes` bands; values are NaN where the features lack them.
struct Columns {
  std::vector<std::string> names;
  std::vector<double> values;
};

Columns columns(EstimatorKind kind, const SignalFeatures* f, const std::vector<std::size_t>& peaks, std::size_t modes) {
  Columns c;
  const bool signal = f && !f->band_ms_pa2.empty();  // features from a signal, not only a summary's peaks
  const auto add = [&](std::string name, double value) {
    c.names.push_back(std::move(name));
    c.values.push_back(f ? value : kNaN);
  };
  const auto peak = [&](std::size_t p) { return f && p >= 1 && p <= f->peaks_pa.size() ? f->peaks_pa[p - 1] : kNaN; };
  const auto from_signal = [&](double v) { return signal ? v : kNaN; };
  const auto add_peaks = [&] {
    for (std::size_t p : peaks) add("P" + std::to_string(p) + "_pa", peak(p));
  };
  const auto add_bands = [&] {
    for (std::size_t m = 0; m < modes; ++m) add("band" + std::to_string(m + 1) + "_ms_pa2", signal && m < f->band_ms_pa2.size() ? f->band_ms_pa2[m] : kNaN);
    add("broadband_ms_pa2", from_signal(f ? f->broadband_ms_pa2 : kNaN));
  };
  // the rate proxies that track the impact rate on the paper sweep (report "How the rate proxies track"); the burst
  // count tracks less well and enters only `combined`
  const auto add_rates = [&] {
    add("shot_rate_per_s", from_signal(f ? f->shot_rate_per_s : kNaN));
    add("transient_ms_pa2", from_signal(f ? f->transient_ms_pa2 : kNaN));
  };
  const auto add_per_impact = [&] {  // Pa^2 s: energy per heard impact
    for (std::size_t p : peaks)
      add("P" + std::to_string(p) + "^2/shot_rate_pa2_s", signal && f->shot_rate_per_s > 0.0 ? peak(p) * peak(p) / f->shot_rate_per_s : kNaN);
  };
  switch (kind) {
    case EstimatorKind::mean: break;
    case EstimatorKind::eq6:
    case EstimatorKind::eq6_nnls:
    case EstimatorKind::peaks: add_peaks(); break;
    case EstimatorKind::bands: add_bands(); break;
    case EstimatorKind::rate: add_rates(); break;
    case EstimatorKind::per_impact:
      add_per_impact();
      add("shot_rate_per_s", from_signal(f ? f->shot_rate_per_s : kNaN));
      break;
    case EstimatorKind::combined:
      add_peaks();
      add_bands();
      add_rates();
      add_per_impact();
      add("burst_rate_per_s", from_signal(f ? f->burst_rate_per_s : kNaN));
      add("crest_factor", from_signal(f ? f->crest_factor : kNaN));
      add("envelope_kurtosis", from_signal(f ? f->envelope_kurtosis : kNaN));
      break;
  }
  return c;
}

}  // namespace

std::vector<std::string> feature_names(EstimatorKind kind, const std::vector<std::size_t>& peaks, std::size_t modes) {
  return columns(kind, nullptr, peaks, modes).names;
}

std::vector<double> feature_row(EstimatorKind kind, const SignalFeatures& f, const std::vector<std::size_t>& peaks) {
  return columns(kind, &f, peaks, f.peaks_pa.size()).values;
}

std::vector<Split> held_out_splits(const std::vector<ReplicateGroup>& groups) {
  std::vector<Split> out;
  std::set<double> speed_set, fill_set;
  for (const ReplicateGroup& g : groups) speed_set.insert(g.rpm), fill_set.insert(g.fill_level_requested);
  const std::vector<double> speeds(speed_set.begin(), speed_set.end());
  const auto add = [&](const std::string& name, auto trains) {
    Split s{name, {}};
    bool any_train = false, any_test = false;
    for (const ReplicateGroup& g : groups) {
      const bool t = trains(g);
      s.train_group.push_back(t);
      (t ? any_train : any_test) = true;
    }
    if (any_train && any_test) out.push_back(std::move(s));
  };
  if (speeds.size() >= 2) {
    const std::size_t half = (speeds.size() + 1) / 2;
    const std::vector<double> low(speeds.begin(), speeds.begin() + static_cast<std::ptrdiff_t>(half)),
        high(speeds.begin() + static_cast<std::ptrdiff_t>(half), speeds.end());
    const double cut = low.back();
    add("speeds " + speed_list(low) + " -> " + speed_list(high) + " rpm", [&](const ReplicateGroup& g) { return g.rpm <= cut; });
    add("speeds " + speed_list(high) + " -> " + speed_list(low) + " rpm", [&](const ReplicateGroup& g) { return g.rpm > cut; });
  }
  if (speeds.size() >= 3) {
    std::vector<double> even, odd;
    for (std::size_t i = 0; i < speeds.size(); ++i) (i % 2 == 0 ? even : odd).push_back(speeds[i]);
    const auto rank = [&](double rpm) { return static_cast<std::size_t>(std::find(speeds.begin(), speeds.end(), rpm) - speeds.begin()); };
    add("speeds " + speeds_text(even) + " -> " + speeds_text(odd) + " rpm", [&](const ReplicateGroup& g) { return rank(g.rpm) % 2 == 0; });
    add("speeds " + speeds_text(odd) + " -> " + speeds_text(even) + " rpm", [&](const ReplicateGroup& g) { return rank(g.rpm) % 2 == 1; });
  }
  if (fill_set.size() >= 2)
    for (double fl : fill_set) {
      std::string others;
      for (double o : fill_set)
        if (o != fl) others += (others.empty() ? "" : ", ") + g4(o);
      add("FL " + g4(fl) + " -> FL " + others, [&](const ReplicateGroup& g) { return g.fill_level_requested == fl; });
    }
  return out;
}

EstimatorComparison compare_estimators(const std::vector<ConditionResult>& all, std::size_t sensor, std::vector<std::size_t> peaks,
                                       const FeatureSettings& settings) {
  EstimatorComparison c;
  std::vector<ConditionResult> conds;
  for (const ConditionResult& r : all)
    if (sensor < r.peaks.size()) conds.push_back(r);
  if (conds.empty()) throw std::invalid_argument("no condition has AE peaks for sensor " + std::to_string(sensor));
  const std::size_t modes = conds.front().peaks[sensor].size();
  if (peaks.empty())
    for (std::size_t p = 1; p <= modes; ++p) peaks.push_back(p);
  c.peaks = peaks;
  c.groups = group_replicates(conds);
  c.group_of_row.assign(conds.size(), 0);
  for (std::size_t g = 0; g < c.groups.size(); ++g) {
    for (std::size_t m : c.groups[g].members) c.group_of_row[m] = g;
    c.seeds = std::max(c.seeds, c.groups[g].members.size());
  }
  c.sensor = sensor;
  for (const ConditionResult& r : conds) {
    c.rows.push_back(r.name);
    c.features.push_back(condition_features(r, sensor, settings));
    if (!c.features.back().from_signal) c.notes.push_back(c.features.back().note + ": only its peaks are known");
    std::string why;
    const std::optional<HeardImpacts> h = c.features.back().from_signal ? heard_impacts(r, sensor, why) : std::nullopt;
    c.heard_rate_per_s.push_back(h ? h->effective_rate_per_s : kNaN);
  }
  c.splits = held_out_splits(c.groups);
  const std::size_t n = conds.size();
  std::vector<std::size_t> all_rows(n);
  for (std::size_t r = 0; r < n; ++r) all_rows[r] = r;

  // seeds: the replicate sets, each the rows of one seed value
  std::set<std::int64_t> seed_values;
  for (const ReplicateGroup& g : c.groups) seed_values.insert(g.seeds.begin(), g.seeds.end());

  for (Target t : kTargets) {
    std::vector<double> y(n);
    for (std::size_t r = 0; r < n; ++r) y[r] = target_value(conds[r], t);
    const double sd_all = sample_sd(y);
    // the seed noise: pooled sd within groups
    double ss = 0.0;
    std::size_t dof = 0;
    for (const ReplicateGroup& g : c.groups) {
      if (g.members.size() < 2) continue;
      std::vector<double> v;
      for (std::size_t m : g.members) v.push_back(y[m]);
      const double s = sample_sd(v);
      ss += s * s * static_cast<double>(v.size() - 1);
      dof += v.size() - 1;
    }
    c.target_seed_sd.push_back(dof ? std::sqrt(ss / static_cast<double>(dof)) : kNaN);

    for (const EstimatorSpec& spec : estimator_specs()) {
      EstimatorScore s;
      s.spec = spec;
      s.target = t;
      s.features = feature_names(spec.kind, peaks, modes);
      std::vector<std::vector<double>> x(n);
      std::string missing;
      for (std::size_t r = 0; r < n; ++r) {
        x[r] = feature_row(spec.kind, c.features[r].features, peaks);
        for (std::size_t k = 0; k < x[r].size(); ++k)
          if (!std::isfinite(x[r][k]) && missing.empty())
            missing = s.features[k] + " of " + c.rows[r] + " is unknown" + (c.features[r].from_signal ? "" : " (" + c.features[r].note + ")");
      }
      if (!missing.empty()) {
        s.error = missing;
        c.scores.push_back(std::move(s));
        continue;
      }
      try {
        const Trained whole = train(spec, design_of(x, y, c.group_of_row, all_rows));
        s.fit = whole.fit;
        s.mean_value = whole.mean;
        s.penalty = whole.penalty;
        s.fitted.resize(n);
        for (std::size_t r = 0; r < n; ++r) s.fitted[r] = predict(whole, x[r]);
        s.rmse = rms_of(y, s.fitted, all_rows);
        double ss_tot = 0.0, ss_res = 0.0;
        const double my = whole.mean;
        for (std::size_t r = 0; r < n; ++r) ss_tot += (y[r] - my) * (y[r] - my), ss_res += (y[r] - s.fitted[r]) * (y[r] - s.fitted[r]);
        s.r2 = ss_tot > 0.0 ? 1.0 - ss_res / ss_tot : kNaN;
        // leave one condition (all its seeds) out, the ridge penalty chosen again inside each fold
        s.loo.assign(n, kNaN);
        try {
          for (std::size_t g = 0; g < c.groups.size(); ++g) {
            std::vector<bool> train_group(c.groups.size(), true);
            train_group[g] = false;
            const Trained fold = train(spec, design_of(x, y, c.group_of_row, rows_where(c.group_of_row, train_group, true)));
            for (std::size_t r : c.groups[g].members) s.loo[r] = predict(fold, x[r]);
          }
          s.loo_rmse = rms_of(y, s.loo, all_rows);
        } catch (const std::exception& e) {  // too few conditions to leave one out: fitted, but without its error
          s.loo.assign(n, kNaN);
          s.loo_rmse = kNaN;
          s.loo_error = e.what();
        }
        s.loo_nrmse = s.loo_rmse / sd_all;
        // held-out splits
        double sum = 0.0;
        std::size_t scored = 0;
        for (const Split& sp : c.splits) {
          HeldOutScore h;
          h.split = sp.name;
          const auto tr = rows_where(c.group_of_row, sp.train_group, true), te = rows_where(c.group_of_row, sp.train_group, false);
          h.train = static_cast<std::size_t>(std::count(sp.train_group.begin(), sp.train_group.end(), true));
          h.test = sp.train_group.size() - h.train;
          try {
            const Trained fold = train(spec, design_of(x, y, c.group_of_row, tr));
            std::vector<double> pred(n, kNaN);
            for (std::size_t r : te) pred[r] = predict(fold, x[r]);
            h.rmse = rms_of(y, pred, te);
            h.nrmse = h.rmse / sd_all;
            sum += h.nrmse;
            ++scored;
          } catch (const std::exception& e) {
            h.rmse = h.nrmse = kNaN;
            h.error = e.what();
          }
          s.held_out.push_back(std::move(h));
        }
        s.held_out_nrmse = scored ? sum / static_cast<double>(scored) : kNaN;
        // the spread over seeds: the LOO RMSE of a fit to each replicate set alone
        if (seed_values.size() >= 2) {
          std::vector<double> per_seed;
          for (std::int64_t seed : seed_values) {
            std::vector<std::size_t> rows;
            for (const ReplicateGroup& g : c.groups)
              for (std::size_t i = 0; i < g.members.size(); ++i)
                if (g.seeds[i] == seed) rows.push_back(g.members[i]);
            try {
              std::vector<double> pred(n, kNaN);
              for (std::size_t r : rows) {
                std::vector<std::size_t> others;
                for (std::size_t o : rows)
                  if (c.group_of_row[o] != c.group_of_row[r]) others.push_back(o);
                pred[r] = predict(train(spec, design_of(x, y, c.group_of_row, others)), x[r]);
              }
              per_seed.push_back(rms_of(y, pred, rows));
            } catch (const std::exception&) {
              // a replicate set too small for this estimator: not counted (n says how many were)
            }
          }
          s.loo_rmse_over_seeds = spread_of(per_seed);
        }
        const std::size_t p = s.features.size();
        s.feature_min.assign(p, std::numeric_limits<double>::infinity());
        s.feature_max.assign(p, -std::numeric_limits<double>::infinity());
        for (std::size_t r = 0; r < n; ++r)
          for (std::size_t k = 0; k < p; ++k) s.feature_min[k] = std::min(s.feature_min[k], x[r][k]), s.feature_max[k] = std::max(s.feature_max[k], x[r][k]);
      } catch (const std::exception& e) {
        EstimatorScore bad;
        bad.spec = spec;
        bad.target = t;
        bad.features = s.features;
        bad.error = e.what();
        s = std::move(bad);
      }
      c.scores.push_back(std::move(s));
    }
  }
  c.winner = held_out_winners(c.scores);
  return c;
}

std::vector<std::string> held_out_winners(const std::vector<EstimatorScore>& scores) {
  std::vector<std::string> out;
  for (Target t : kTargets) {
    std::string best;
    double best_v = std::numeric_limits<double>::infinity();
    for (const EstimatorSpec& spec : estimator_specs())  // in this order: a tie goes to the earlier
      for (const EstimatorScore& s : scores)
        if (s.target == t && s.spec.kind == spec.kind && s.error.empty() && std::isfinite(s.held_out_nrmse) && s.held_out_nrmse < best_v)
          best_v = s.held_out_nrmse, best = spec.name;
    out.push_back(best);
  }
  return out;
}

const EstimatorScore* find_score(const EstimatorComparison& c, const std::string& name, Target t) {
  for (const EstimatorScore& s : c.scores)
    if (s.target == t && name == s.spec.name) return &s;
  return nullptr;
}

std::optional<HeardImpacts> heard_impacts(const ConditionResult& c, std::size_t sensor, std::string& why) {
  try {
    const RunRecording rec = load_recording(c.dir);
    const acoustics::AcousticsConfig cfg = acoustics_config(rec.scene, rec.omega_rad_s, rec.drum_angle0_rad);
    if (sensor >= cfg.sensors.size()) {
      why = c.name + ": no sensor " + std::to_string(sensor);
      return std::nullopt;
    }
    const acoustics::SourceTerms src = acoustics::prepare_sources(rec.impacts, cfg);
    double s2 = 0.0, s4 = 0.0;
    for (std::size_t k = 0; k < src.impacts(); ++k) {
      const double a2 = src.amplitude[k * src.sensors() + sensor] * src.amplitude[k * src.sensors() + sensor];
      s2 += a2, s4 += a2 * a2;
    }
    if (!(s4 > 0.0) || !(rec.record_s > 0.0)) {
      why = c.name + ": the sensor hears no impact";
      return std::nullopt;
    }
    return HeardImpacts{s2 * s2 / s4 / rec.record_s, s2 / rec.record_s};
  } catch (const std::exception& e) {
    why = e.what();
    return std::nullopt;
  }
}

std::vector<ProxyTracking> rate_proxy_tracking(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions) {
  std::vector<double> rate, heard;
  std::vector<const SignalFeatures*> f;
  bool all_heard = true;
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    if (!c.features[r].from_signal) continue;
    const auto it = std::find_if(conditions.begin(), conditions.end(), [&](const ConditionResult& x) { return x.name == c.rows[r]; });
    if (it == conditions.end()) continue;
    rate.push_back(target_value(*it, Target::impact_rate));
    f.push_back(&c.features[r].features);
    heard.push_back(c.heard_rate_per_s[r]);
    all_heard = all_heard && std::isfinite(heard.back());
  }
  struct Quantity {
    const char* name;
    double (*get)(const SignalFeatures&);
  };
  static const Quantity quantities[] = {
      {"shot_rate_per_s (Campbell, transient band)", [](const SignalFeatures& s) { return s.shot_rate_per_s; }},
      {"burst_rate_per_s (transient bursts)", [](const SignalFeatures& s) { return s.burst_rate_per_s; }},
      {"transient_ms_pa2", [](const SignalFeatures& s) { return s.transient_ms_pa2; }},
      {"broadband_ms_pa2 (RMS^2)", [](const SignalFeatures& s) { return s.broadband_ms_pa2; }},
      {"crest_factor", [](const SignalFeatures& s) { return s.crest_factor; }},
      {"1 / (envelope_kurtosis - 2)", [](const SignalFeatures& s) { return 1.0 / (s.envelope_kurtosis - 2.0); }},
  };
  // Pearson r of the values and of their logarithms (NaN when some value is not positive)
  const auto both = [](const std::vector<double>& v, const std::vector<double>& ref, double& r, double& r_log) {
    r = pearson(v, ref);
    std::vector<double> lv, lr;
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!(v[i] > 0.0) || !(ref[i] > 0.0)) {
        r_log = kNaN;
        return;
      }
      lv.push_back(std::log(v[i])), lr.push_back(std::log(ref[i]));
    }
    r_log = pearson(lv, lr);
  };
  std::vector<ProxyTracking> out;
  if (f.empty()) return out;
  for (const Quantity& q : quantities) {
    std::vector<double> v;
    for (const SignalFeatures* s : f) v.push_back(q.get(*s));
    ProxyTracking p{q.name, kNaN, kNaN, kNaN, kNaN};
    both(v, rate, p.r, p.r_log);
    if (all_heard) both(v, heard, p.r_heard, p.r_heard_log);
    out.push_back(p);
  }
  if (all_heard) {
    ProxyTracking p{"(the heard rate N_eff / T itself, from impacts.csv)", kNaN, kNaN, 1.0, 1.0};
    both(heard, rate, p.r, p.r_log);
    out.push_back(p);
  }
  return out;
}

const FittedEstimator::PerTarget* FittedEstimator::find(Target t) const {
  for (const PerTarget& p : targets)
    if (p.target == t) return &p;
  return nullptr;
}

std::string FittedEstimator::label() const {
  bool same = !targets.empty();
  for (const PerTarget& p : targets) same = same && p.name == targets.front().name;
  if (same && unfitted.empty()) return targets.front().name;
  std::string s;
  for (Target t : kTargets) {
    const PerTarget* p = find(t);
    const bool none = std::any_of(unfitted.begin(), unfitted.end(), [&](const Unfitted& u) { return u.target == t; });
    if (!p && !none) continue;
    s += (s.empty() ? "" : ", ") + std::string(to_string(t)) + ": " + (p ? p->name : std::string("none fitted"));
  }
  return s;
}

FittedEstimator fitted_estimator(const EstimatorComparison& c, const std::string& choice, std::size_t sensor, const std::string& sensor_name,
                                 const FeatureSettings& settings) {
  check_estimator_choice(choice);
  const bool automatic = choice == kAutoEstimator;
  FittedEstimator e;
  e.choice = automatic ? kAutoEstimator : estimator_spec(choice).name;
  e.sensor = sensor;
  e.sensor_name = sensor_name;
  e.peaks = c.peaks;
  e.settings = settings;
  for (std::size_t k = 0; k < std::size(kTargets); ++k) {
    const Target t = kTargets[k];
    const std::string name = automatic ? (k < c.winner.size() ? c.winner[k] : std::string()) : e.choice;
    if (name.empty()) {  // auto, and no estimator was scored on held-out data for this target
      std::string why = "no estimator of " + std::string(title_of(t)) + " was scored on held-out data";
      for (const EstimatorScore& s : c.scores)
        if (s.target == t && !s.error.empty()) {
          why += " (e.g. `" + std::string(s.spec.name) + "`: " + s.error + ")";
          break;
        }
      if (c.splits.empty()) why += ": the sweep has no held-out split (one speed and one fill level)";
      e.unfitted.push_back({t, why + "; `--estimator NAME` fits one without its held-out error"});
      continue;
    }
    const EstimatorScore* s = find_score(c, name, t);
    if (!s || !s->error.empty())
      throw std::invalid_argument("estimator '" + name + "' was not fitted for " + to_string(t) + ": " + (s ? s->error : "not compared"));
    const EstimatorScore* m = find_score(c, "mean", t);
    FittedEstimator::PerTarget p;
    p.target = t;
    p.name = s->spec.name;
    p.kind = s->spec.kind;
    p.features = s->features;
    p.feature_min = s->feature_min;
    p.feature_max = s->feature_max;
    p.fit = s->fit;
    p.mean_value = s->mean_value;
    p.loo_rmse = s->loo_rmse;
    p.held_out_nrmse = s->held_out_nrmse;
    p.mean_held_out_nrmse = m && m->error.empty() ? m->held_out_nrmse : kNaN;
    p.why = automatic ? "least mean held-out nRMSE of the estimators compared (" + g4(p.held_out_nrmse) + "; the training mean's " +
                            g4(p.mean_held_out_nrmse) + ")"
                      : "--estimator " + e.choice + " (mean held-out nRMSE " + g4(p.held_out_nrmse) + "; the training mean's " +
                            g4(p.mean_held_out_nrmse) + ")";
    e.targets.push_back(std::move(p));
  }
  return e;
}

FittedEstimator eq6_estimator(const Eq6Fit& fit) {
  FittedEstimator e;
  e.sensor = fit.sensor;
  e.sensor_name = fit.sensor_name;
  e.peaks = fit.peaks;
  if (fit.signal) e.settings.transient_cut_hz = transient_cut_hz(*fit.signal);  // not used by Eq. 6: its features are peaks
  FittedEstimator::PerTarget p;
  p.target = Target::e80;
  p.name = "eq6";
  p.kind = EstimatorKind::eq6;
  const std::size_t modes = fit.signal ? fit.signal->mode_frequencies_hz.size() : 0;
  p.features = feature_names(EstimatorKind::eq6, fit.peaks, modes);
  p.feature_min = fit.peak_min_pa;
  p.feature_max = fit.peak_max_pa;
  p.fit = fit.result;
  p.loo_rmse = fit.result.loo_rmse_j.value_or(kNaN);
  p.held_out_nrmse = p.mean_held_out_nrmse = kNaN;
  p.why = "a fit file without \"estimator\": the paper's Eq. 6 it holds";
  e.targets.push_back(std::move(p));
  return e;
}

std::vector<Estimate> apply_estimator(const FittedEstimator& e, const SignalFeatures& f, bool* in_range) {
  bool inside = true;
  std::vector<Estimate> out;
  for (const FittedEstimator::PerTarget& t : e.targets) {
    const std::vector<double> row = feature_row(t.kind, f, e.peaks);
    for (std::size_t k = 0; k < row.size(); ++k)
      if (!std::isfinite(row[k]))
        throw std::invalid_argument("feature " + (k < t.features.size() ? t.features[k] : std::to_string(k)) +
                                    " is not defined for this signal (a silent window, or features a summary does not hold); estimator '" +
                                    t.name + "' needs it");
    for (std::size_t k = 0; k < row.size() && k < t.feature_min.size() && k < t.feature_max.size(); ++k) {
      const double lo = t.feature_min[k], hi = t.feature_max[k];
      if (row[k] < lo - kRangeSlack * std::abs(lo) || row[k] > hi + kRangeSlack * std::abs(hi)) inside = false;
    }
    Trained tr;
    tr.fit = t.fit;
    tr.mean = t.mean_value;
    out.push_back({t.target, predict(tr, row), t.loo_rmse, t.name});
  }
  if (in_range) *in_range = inside;
  return out;
}

std::string mean_estimator_note(const FittedEstimator& e, const FittedEstimator::PerTarget& t) {
  if (t.kind != EstimatorKind::mean) return "";
  std::string s = std::string(title_of(t.target)) + ": ";
  if (e.choice == kAutoEstimator) {
    s += "the recording's features did not beat the training mean on held-out data";
    if (std::isfinite(t.held_out_nrmse)) s += " (no estimator scored below the mean's held-out nRMSE " + g4(t.held_out_nrmse) + ")";
  } else {
    s += "the fit file's estimator `mean` reads no feature of the recording";
  }
  return s + ", so " + g4(t.mean_value) + " " + unit_of(t.target) + " is the training conditions' mean, not a measurement of the recording";
}

}  // namespace millsound::study
