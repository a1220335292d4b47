// The estimator comparison rendered (report.md section, estimators.csv, features.csv, report.json) and the fitted
// estimator's fit-file block (estimators.hpp).
#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/study/estimators.hpp"

namespace millsound::study {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string g3(double v) { return acoustics::number_text(v, 3, "n/a"); }
std::string g17(double v) { return acoustics::number_text(v, 17, ""); }
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }  // NaN -> null

Target parse_target(const std::string& s) {
  for (Target t : kTargets)
    if (s == to_string(t)) return t;
  throw std::invalid_argument("unknown target '" + s + "' (expected e80_J, impacts_per_s or power_W)");
}

std::string pm(const Spread& s) {
  if (s.n == 0) return "unmeasured (one seed)";
  return s.measured() ? g3(s.mean) + " ± " + g3(s.sd) + " (" + std::to_string(s.n) + " seeds)" : g3(s.mean) + " (1 seed)";
}

}  // namespace

std::string estimators_csv(const EstimatorComparison& c) {
  std::ostringstream o;
  o << "estimator,target,split,rmse,nrmse\n";
  for (const EstimatorScore& s : c.scores) {
    if (!s.error.empty()) continue;
    o << s.spec.name << ',' << to_string(s.target) << ",leave one condition out," << g17(s.loo_rmse) << ',' << g17(s.loo_nrmse) << '\n';
    for (const HeldOutScore& h : s.held_out) o << s.spec.name << ',' << to_string(s.target) << ',' << h.split << ',' << g17(h.rmse) << ',' << g17(h.nrmse) << '\n';
    o << s.spec.name << ',' << to_string(s.target) << ",mean of the held-out splits,," << g17(s.held_out_nrmse) << '\n';
  }
  return o.str();
}

std::string features_csv(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions) {
  std::size_t modes = 0;
  for (const ConditionFeatures& f : c.features) modes = std::max(modes, f.features.peaks_pa.size());
  std::ostringstream o;
  o << "name,from_signal";
  for (Target t : kTargets) o << ',' << to_string(t);
  for (std::size_t m = 1; m <= modes; ++m) o << ",P" << m << "_pa";
  for (std::size_t m = 1; m <= modes; ++m) o << ",band" << m << "_ms_pa2";
  o << ",broadband_ms_pa2,transient_ms_pa2,crest_factor,envelope_kurtosis,transient_kurtosis,burst_rate_per_s,shot_rate_per_s,"
       "heard_rate_per_s\n";
  for (std::size_t r = 0; r < c.rows.size(); ++r) {
    const auto it = std::find_if(conditions.begin(), conditions.end(), [&](const ConditionResult& x) { return x.name == c.rows[r]; });
    const SignalFeatures& f = c.features[r].features;
    o << c.rows[r] << ',' << (c.features[r].from_signal ? 1 : 0);
    for (Target t : kTargets) o << ',' << g17(it == conditions.end() ? kNaN : target_value(*it, t));
    for (std::size_t m = 0; m < modes; ++m) o << ',' << g17(m < f.peaks_pa.size() ? f.peaks_pa[m] : kNaN);
    for (std::size_t m = 0; m < modes; ++m) o << ',' << g17(m < f.band_ms_pa2.size() ? f.band_ms_pa2[m] : kNaN);
    const bool s = c.features[r].from_signal;
    for (double v : {f.broadband_ms_pa2, f.transient_ms_pa2, f.crest_factor, f.envelope_kurtosis, f.transient_kurtosis, f.burst_rate_per_s,
                     f.shot_rate_per_s})
      o << ',' << g17(s ? v : kNaN);
    o << ',' << g17(c.heard_rate_per_s[r]) << '\n';
  }
  return o.str();
}

nlohmann::json estimators_to_json(const EstimatorComparison& c) {
  nlohmann::json splits = nlohmann::json::array();
  for (const Split& s : c.splits) {
    nlohmann::json train = nlohmann::json::array(), test = nlohmann::json::array();
    for (std::size_t g = 0; g < c.groups.size(); ++g) (s.train_group[g] ? train : test).push_back(c.groups[g].name);
    splits.push_back({{"name", s.name}, {"train", train}, {"test", test}});
  }
  nlohmann::json scores = nlohmann::json::array();
  for (const EstimatorScore& s : c.scores) {
    nlohmann::json j = {{"estimator", s.spec.name}, {"target", to_string(s.target)}, {"features", s.features}};
    if (!s.error.empty()) {
      j["error"] = s.error;
      scores.push_back(j);
      continue;
    }
    nlohmann::json held = nlohmann::json::array();
    for (const HeldOutScore& h : s.held_out) {
      nlohmann::json hj = {{"split", h.split}, {"train", h.train}, {"test", h.test}, {"rmse", number(h.rmse)}, {"nrmse", number(h.nrmse)}};
      if (!h.error.empty()) hj["error"] = h.error;
      held.push_back(hj);
    }
    j.update(nlohmann::json{{"r2", number(s.r2)}, {"rmse", number(s.rmse)}, {"loo_rmse", number(s.loo_rmse)}, {"loo_nrmse", number(s.loo_nrmse)},
              {"held_out", held}, {"held_out_nrmse", number(s.held_out_nrmse)}, {"ridge_penalty", s.penalty},
              {"loo_rmse_over_seeds", {{"mean", number(s.loo_rmse_over_seeds.mean)}, {"sd", number(s.loo_rmse_over_seeds.sd)}, {"n", s.loo_rmse_over_seeds.n}}},
              {"fitted", s.fitted}, {"loo", s.loo}});
    if (!s.loo_error.empty()) j["loo_error"] = s.loo_error;
    if (s.fit) j["fit"] = acoustics::regression_to_json(*s.fit);
    scores.push_back(j);
  }
  nlohmann::json winner = nlohmann::json::object(), seed_sd = nlohmann::json::object();
  for (std::size_t k = 0; k < std::size(kTargets); ++k) {
    winner[to_string(kTargets[k])] = c.winner[k];
    seed_sd[to_string(kTargets[k])] = number(c.target_seed_sd[k]);
  }
  return {{"rows", c.rows}, {"seeds", c.seeds}, {"peaks", c.peaks}, {"splits", splits}, {"scores", scores},
          {"winner_on_held_out", winner}, {"target_seed_sd", seed_sd}, {"notes", c.notes}};
}

std::string estimators_markdown(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions, const FittedEstimator& fitted) {
  std::ostringstream md;
  md << "## Which features carry the flow? Estimators of E80, impact rate and power draw\n\n"
     << "Each estimator is a linear least-squares fit of one answer to features of the fit sensor's signal alone (the features "
        "`millsound predict` computes for a recording): the peaks P_i; the mean square in each mode's band (f_i ± band) and over "
        "the whole band; the transient band above every mode (each impact starts its ring-down with a jump), read as bursts "
        "(its Hilbert envelope rising above "
     << g3(FeatureSettings{}.burst_threshold_rms) << " × its RMS) and as shot noise (Campbell's rate 1 / (τ_h (kurtosis − 3)), the rate of the impacts the sensor "
        "effectively hears); and P_i² over that rate, an energy per heard impact. Ridge fits choose their penalty by "
        "leave-one-condition-out inside the training conditions only. A condition is all its seeds: leave-one-out leaves a whole "
        "condition out, and every held-out split keeps a condition's seeds on one side.\n\n"
     << "nRMSE = RMSE / sd of the answer over all " << c.rows.size() << " runs (1 = no better than knowing nothing but the answers' spread; "
        "the `mean` estimator scores about 1 on leave-one-out). In-sample R² is about the training mean.\n\n";
  const std::vector<ProxyTracking> tracking = rate_proxy_tracking(c, conditions);
  if (!tracking.empty()) {
    md << "### How the rate proxies track the true impact rate\n\nPearson r over the runs read from their signals, against the "
          "counted impacts per second of the whole drum (v_n above the recording threshold: the impacts that make sound), and "
          "against the rate the sensor effectively hears, N_eff / T with N_eff = (Σa²)² / Σa⁴ over the record's impacts, a = each "
          "impact's amplitude at the sensor (its force scale × δ(x), Eqs. 1 and 3; from impacts.csv, not the signal).\n\n"
          "| signal quantity | r (impacts/s) | r of logs | r (heard N_eff/T) | r of logs |\n|---|---|---|---|---|\n";
    for (const ProxyTracking& p : tracking)
      md << "| " << p.feature << " | " << g3(p.r) << " | " << g3(p.r_log) << " | " << g3(p.r_heard) << " | " << g3(p.r_heard_log) << " |\n";
    md << "\n";
  }
  for (std::size_t k = 0; k < std::size(kTargets); ++k) {
    const Target t = kTargets[k];
    md << "### " << title_of(t) << " (" << to_string(t) << ", " << unit_of(t) << ")\n\n| estimator | R² | LOO RMSE | LOO nRMSE |";
    for (const Split& s : c.splits) md << ' ' << s.name << " |";
    md << " held-out nRMSE (mean) | LOO RMSE over seeds |\n|---|---|---|---|";
    for (std::size_t i = 0; i < c.splits.size(); ++i) md << "---|";
    md << "---|---|\n";
    for (const EstimatorScore& s : c.scores) {
      if (s.target != t) continue;
      md << "| `" << s.spec.name << "` |";
      if (!s.error.empty()) {
        md << " not fitted: " << s.error << " |";
        for (std::size_t i = 0; i < c.splits.size() + 4; ++i) md << " |";
        md << "\n";
        continue;
      }
      md << ' ' << g3(s.r2) << " | " << g3(s.loo_rmse) << " | " << g3(s.loo_nrmse) << " |";
      for (const HeldOutScore& h : s.held_out) md << ' ' << g3(h.nrmse) << " |";
      md << " **" << g3(s.held_out_nrmse) << "** | " << pm(s.loo_rmse_over_seeds) << " |\n";
    }
    const double seed_sd = c.target_seed_sd[k];
    md << "\nWins on held-out error: **" << (c.winner[k].empty() ? std::string("none scored") : "`" + c.winner[k] + "`") << "**";
    if (const EstimatorScore* w = find_score(c, c.winner[k], t); w && w->error.empty())
      md << " (mean held-out nRMSE " << g3(w->held_out_nrmse) << ", LOO RMSE " << g3(w->loo_rmse) << ' ' << unit_of(t) << ")";
    if (const EstimatorScore* m = find_score(c, "mean", t); m && m->error.empty() && c.winner[k] != "mean")
      md << "; the training mean, which uses no feature: " << g3(m->held_out_nrmse);
    if (const EstimatorScore* e = find_score(c, "eq6", t); e && e->error.empty())
      md << "; the paper's Eq. 6: " << g3(e->held_out_nrmse) << " (LOO RMSE " << g3(e->loo_rmse) << ' ' << unit_of(t) << ")";
    md << ". Seed noise of the answer (pooled sd over the seeds of a condition): "
       << (std::isfinite(seed_sd) ? g3(seed_sd) + " " + unit_of(t) : std::string("unmeasured (one seed per condition)")) << ".\n\n";
  }
  md << "Estimators: ";
  for (const EstimatorSpec& e : estimator_specs()) md << "`" << e.name << "` = " << e.title << "; ";
  md << "\n\n";
  const std::string label = fitted.label();
  if (fitted.choice != kAutoEstimator) {
    md << "The fit file (eq6_fit.json) holds **`" << label << "`** for every target (`--estimator " << fitted.choice
       << "`; `--estimator auto` takes each target's winner); ";
  } else {
    md << "The fit file (eq6_fit.json) holds, for each target, the estimator of least mean held-out nRMSE (`--estimator auto`; "
          "`--estimator NAME` puts one on every target): ";
    for (std::size_t k = 0; k < std::size(kTargets); ++k) {
      const Target t = kTargets[k];
      md << (k ? "; " : "") << title_of(t) << " ";
      if (const FittedEstimator::PerTarget* p = fitted.find(t)) {
        md << "**`" << p->name << "`** (mean held-out nRMSE " << g3(p->held_out_nrmse);
        if (p->kind == EstimatorKind::mean)
          md << ": no feature of the signal beat the training mean, so `predict` gives the training mean, not a measurement";
        else
          md << "; the training mean's " << g3(p->mean_held_out_nrmse);
        md << ")";
      } else {
        const auto u = std::find_if(fitted.unfitted.begin(), fitted.unfitted.end(), [&](const FittedEstimator::Unfitted& x) { return x.target == t; });
        md << "**none fitted**" << (u != fitted.unfitted.end() ? ": " + u->why : std::string());
      }
    }
    md << ". ";
  }
  md << "`millsound predict` applies each with its leave-one-condition-out RMSE as the uncertainty.\n";
  for (const std::string& n : c.notes) md << "- " << n << "\n";
  md << "\n";
  return md.str();
}

nlohmann::json estimator_to_json(const FittedEstimator& e) {
  nlohmann::json targets = nlohmann::json::array();
  for (const FittedEstimator::PerTarget& t : e.targets) {
    nlohmann::json j = {{"target", to_string(t.target)},
                        {"estimator", t.name},
                        {"why", t.why},
                        {"features", t.features},
                        {"feature_min", t.feature_min},
                        {"feature_max", t.feature_max},
                        {"mean", t.mean_value},
                        {"loo_rmse", number(t.loo_rmse)},
                        {"held_out_nrmse", number(t.held_out_nrmse)},
                        {"mean_held_out_nrmse", number(t.mean_held_out_nrmse)}};
    if (t.fit) j["fit"] = acoustics::regression_to_json(*t.fit);
    targets.push_back(j);
  }
  nlohmann::json j = {{"choice", e.choice},
                      {"sensor", e.sensor},
                      {"sensor_name", e.sensor_name},
                      {"peaks", e.peaks},
                      {"settings", {{"transient_cut_hz", e.settings.transient_cut_hz}, {"transient_taper_hz", e.settings.transient_taper_hz},
                                    {"transient_pulse_s", e.settings.transient_pulse_s},
                                    {"burst_threshold_rms", e.settings.burst_threshold_rms}, {"burst_dead_time_s", e.settings.burst_dead_time_s}}},
                      {"targets", targets}};
  if (!e.unfitted.empty()) {
    nlohmann::json u = nlohmann::json::array();
    for (const FittedEstimator::Unfitted& x : e.unfitted) u.push_back({{"target", to_string(x.target)}, {"why", x.why}});
    j["unfitted"] = u;
  }
  return j;
}

FittedEstimator estimator_from_json(const nlohmann::json& j) {
  FittedEstimator e;
  try {
    // the older block: one estimator ("name", "features" and their ranges) for every target
    const bool single = j.contains("name");
    e.choice = j.value("choice", "");
    e.sensor = j.at("sensor").get<std::size_t>();
    e.sensor_name = j.value("sensor_name", "");
    e.peaks = j.at("peaks").get<std::vector<std::size_t>>();
    const nlohmann::json& s = j.at("settings");
    e.settings.transient_cut_hz = s.at("transient_cut_hz").get<double>();
    e.settings.transient_taper_hz = s.at("transient_taper_hz").get<double>();
    e.settings.transient_pulse_s = s.at("transient_pulse_s").get<double>();
    e.settings.burst_threshold_rms = s.at("burst_threshold_rms").get<double>();
    e.settings.burst_dead_time_s = s.at("burst_dead_time_s").get<double>();
    const auto number_or_nan = [](const nlohmann::json& o, const char* key) {
      return o.contains(key) && o[key].is_number() ? o[key].get<double>() : kNaN;
    };
    for (const nlohmann::json& t : j.at("targets")) {
      const nlohmann::json& own = single ? j : t;  // where the estimator's name, features and ranges are
      FittedEstimator::PerTarget pt;
      pt.target = parse_target(t.at("target").get<std::string>());
      const EstimatorSpec& spec = estimator_spec(own.at(single ? "name" : "estimator").get<std::string>());
      pt.name = spec.name;
      pt.kind = spec.kind;
      pt.features = own.at("features").get<std::vector<std::string>>();
      pt.feature_min = own.value("feature_min", std::vector<double>{});
      pt.feature_max = own.value("feature_max", std::vector<double>{});
      pt.why = t.value("why", single ? "the fit file's estimator (" + pt.name + ")" : std::string());
      pt.mean_value = t.at("mean").get<double>();
      pt.loo_rmse = t.at("loo_rmse").is_number() ? t["loo_rmse"].get<double>() : kNaN;
      pt.held_out_nrmse = number_or_nan(t, "held_out_nrmse");
      pt.mean_held_out_nrmse = number_or_nan(t, "mean_held_out_nrmse");
      if (t.contains("fit")) pt.fit = acoustics::regression_from_json(t["fit"]);
      if (pt.fit && pt.fit->weights_j_per_pa.size() != pt.features.size())
        throw std::invalid_argument("target " + std::string(to_string(pt.target)) + ": " + std::to_string(pt.fit->weights_j_per_pa.size()) +
                                    " weights for " + std::to_string(pt.features.size()) + " features");
      if (!pt.fit && pt.kind != EstimatorKind::mean)
        throw std::invalid_argument("target " + std::string(to_string(pt.target)) + " has no \"fit\"");
      e.targets.push_back(std::move(pt));
    }
    if (j.contains("unfitted"))
      for (const nlohmann::json& u : j["unfitted"])
        e.unfitted.push_back({parse_target(u.at("target").get<std::string>()), u.value("why", "")});
  } catch (const nlohmann::json::exception& x) {
    throw std::invalid_argument(std::string("the fit file's \"estimator\": ") + x.what() + " (expected what `millsound report` writes)");
  } catch (const std::invalid_argument& x) {
    throw std::invalid_argument(std::string("the fit file's \"estimator\": ") + x.what());
  }
  return e;
}

FittedEstimator estimator_of_fit_file(const nlohmann::json& j, const Eq6Fit& fit) {
  if (j.is_object() && j.contains("estimator")) return estimator_from_json(j["estimator"]);
  return eq6_estimator(fit);  // a fit file from before the estimators: Eq. 6 on E80
}

}  // namespace millsound::study
