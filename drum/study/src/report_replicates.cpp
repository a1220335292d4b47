// The report's rendering of the replicate analysis: report.json "replicates", data/groups.csv and the
// report.md section "Spread over replicates" (replicates.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/study/replicates.hpp"

namespace millsound::study {

namespace {

std::string g4(double v) { return acoustics::number_text(v, 4, "n/a"); }  // report.md
std::string g17(double v) { return acoustics::number_text(v, 17, ""); }  // groups.csv: empty where undefined
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }  // NaN -> null

nlohmann::json spread_json(const Spread& s) { return {{"mean", number(s.mean)}, {"sd", number(s.sd)}, {"cv", number(s.cv)}, {"n", s.n}}; }

/// "2.61e-04 ± 1.2e-05" or, with one replicate, "2.61e-04 (n = 1)".
std::string pm(const Spread& s) {
  if (s.n == 0) return "";
  return s.measured() ? g4(s.mean) + " ± " + g4(s.sd) : g4(s.mean) + " (n = 1)";
}

nlohmann::json difference_json(const Difference& d) {
  return {{"delta", number(d.delta)}, {"relative", number(d.relative)}, {"standard_error", number(d.standard_error)},
          {"threshold", number(d.threshold)}, {"verdict", to_string(d.verdict)}};
}

nlohmann::json trends_json(const std::vector<Trend>& ts, const ReplicateAnalysis& ra) {
  nlohmann::json a = nlohmann::json::array();
  for (const auto& t : ts)
    a.push_back({{"quantity", t.quantity}, {"what", t.what}, {"from", ra.groups[t.a].name}, {"to", ra.groups[t.b].name},
                 {"difference", difference_json(t.difference)}});
  return a;
}

std::string percent(double v) { return std::isfinite(v) ? g4(100.0 * v) + " %" : "n/a"; }

void trend_table(std::ostringstream& md, const std::vector<Trend>& ts) {
  md << "| trend | quantity | Δ | Δ / first | 2 SE | verdict |\n|---|---|---|---|---|---|\n";
  for (const auto& t : ts)
    md << "| " << t.what << " | " << t.quantity << " | " << g4(t.difference.delta) << " | " << percent(t.difference.relative) << " | "
       << g4(t.difference.threshold) << " | " << to_string(t.difference.verdict) << " |\n";
  md << "\n";
}

}  // namespace

nlohmann::json replicates_to_json(const ReplicateAnalysis& ra, const std::vector<ConditionResult>& conds, std::size_t sensor) {
  nlohmann::json groups = nlohmann::json::array();
  for (const auto& g : ra.groups) {
    nlohmann::json members = nlohmann::json::array();
    for (std::size_t m : g.members) members.push_back(conds[m].name);
    nlohmann::json peaks = nlohmann::json::array();
    if (sensor < g.peaks.size())
      for (const auto& p : g.peaks[sensor]) peaks.push_back(spread_json(p));
    groups.push_back({{"name", g.name}, {"fill_level_requested", g.fill_level_requested}, {"rpm", g.rpm}, {"members", members},
                      {"seeds", g.seeds}, {"e80_J", spread_json(g.e80_J)}, {"e50_J", spread_json(g.e50_J)},
                      {"power_W", spread_json(g.power_W)}, {"impacts_per_s", spread_json(g.impacts_per_s)},
                      {"airborne_fraction", spread_json(g.airborne_fraction)},
                      {"shell_layer_rotation_ratio", spread_json(g.shell_layer_rotation_ratio)}, {"peaks", peaks},
                      {"regimes", g.regimes}, {"regime", g.regime}, {"unanimous", g.unanimous}});
  }
  nlohmann::json changes = nlohmann::json::array();
  for (const auto& c : ra.regime_changes)
    changes.push_back({{"what", c.what}, {"from", c.from}, {"to", c.to}, {"verdict", to_string(c.verdict)}});
  nlohmann::json j = {{"rule", "supported when |delta| > " + g4(kSupportFactor) + " sqrt(sd_a^2/n_a + sd_b^2/n_b); within the spread otherwise; "
                               "spread unmeasured when either side has one replicate"},
                      {"spread_measured", ra.spread_measured},
                      {"min_replicates", ra.min_replicates},
                      {"max_replicates", ra.max_replicates},
                      {"groups", groups},
                      {"speed_steps", trends_json(ra.speed_steps, ra)},
                      {"speed_spans", trends_json(ra.speed_spans, ra)},
                      {"fills", trends_json(ra.fills, ra)},
                      {"regime_changes", changes}};
  if (ra.eq6) {
    const Eq6Spread& e = *ra.eq6;
    nlohmann::json ws = nlohmann::json::array(), bs = nlohmann::json::array();
    for (const auto& s : e.weight_spread) ws.push_back(spread_json(s));
    for (const auto& s : e.bootstrap_weights) bs.push_back(spread_json(s));
    nlohmann::json r2 = nlohmann::json::array(), loo = nlohmann::json::array();
    for (double v : e.r2) r2.push_back(number(v));
    for (double v : e.loo_rmse_j) loo.push_back(number(v));
    j["eq6"] = {{"peaks", e.peaks}, {"refit_seeds", e.seeds}, {"refit_weights_j_per_pa", e.weights}, {"refit_r2", r2}, {"refit_loo_rmse_j", loo},
                {"weights", ws}, {"r2", spread_json(e.r2_spread)}, {"loo_rmse_j", spread_json(e.loo_rmse_spread)},
                {"bootstrap_samples", e.bootstrap_samples}, {"bootstrap_weights", bs},
                {"bootstrap_r2_95", {number(e.bootstrap_r2_low), number(e.bootstrap_r2_high)}}, {"warnings", e.warnings}};
  }
  return j;
}

std::string groups_csv(const ReplicateAnalysis& ra, std::size_t sensor) {
  std::ostringstream os;
  std::size_t modes = 0;
  for (const auto& g : ra.groups)
    if (sensor < g.peaks.size()) modes = std::max(modes, g.peaks[sensor].size());
  os << "name,fill_level_requested,rpm,n,regime";
  for (const char* q : {"e80_J", "e50_J", "power_W", "impacts_per_s"}) os << ',' << q << "_mean," << q << "_sd";
  for (std::size_t m = 0; m < modes; ++m) os << ",P" << m + 1 << "_mean,P" << m + 1 << "_sd";
  os << '\n';
  for (const auto& g : ra.groups) {
    os << g.name << ',' << g17(g.fill_level_requested) << ',' << g17(g.rpm) << ',' << g.members.size() << ',' << g.regime;
    for (const Spread* s : {&g.e80_J, &g.e50_J, &g.power_W, &g.impacts_per_s}) os << ',' << g17(s->mean) << ',' << g17(s->sd);
    for (std::size_t m = 0; m < modes; ++m) {
      const bool has = sensor < g.peaks.size() && m < g.peaks[sensor].size();
      os << ',' << (has ? g17(g.peaks[sensor][m].mean) : "") << ',' << (has ? g17(g.peaks[sensor][m].sd) : "");
    }
    os << '\n';
  }
  return os.str();
}

std::string replicates_markdown(const ReplicateAnalysis& ra, const std::vector<ConditionResult>& conds, std::size_t sensor) {
  std::ostringstream md;
  md << "## Spread over replicates (filling seeds)\n\n"
        "Conditions that differ only in `scene.seed` form one group; each answer is its mean ± sample sd over the group "
        "(n replicates). A stated difference Δ between two groups is **supported** when |Δ| > "
     << g4(kSupportFactor)
     << "·√(sd₁²/n₁ + sd₂²/n₂) (two standard errors of the difference of the means), otherwise **within the spread**; with one "
        "replicate on either side the spread is **unmeasured** and nothing is called supported. A regime change between "
        "neighbouring speeds is supported when every replicate on both sides (n ≥ 2 each) is named alike.\n\n";
  if (!ra.spread_measured)
    md << "**The spread is unmeasured**: every condition has one replicate. Add a seed axis to the sweep's `[grid]`, e.g. "
          "`\"scene.seed\" = [1, 2, 3]` (as `drum/scenes/sweeps/paper_replicates.toml` does), to measure it.\n\n";
  else
    md << ra.groups.size() << " groups of " << ra.min_replicates
       << (ra.max_replicates > ra.min_replicates ? "–" + std::to_string(ra.max_replicates) : std::string()) << " replicates.\n\n";
  std::size_t modes = 0;
  std::string sensor_name;
  for (const auto& g : ra.groups)
    if (sensor < g.peaks.size()) {
      modes = std::max(modes, g.peaks[sensor].size());
      if (sensor_name.empty() && sensor < conds[g.members.front()].sensors.size()) sensor_name = conds[g.members.front()].sensors[sensor];
    }
  md << "### Answers per group (mean ± sd)\n\n| group | n | E80 (J) | power (W) | impacts/s | regime |";
  for (std::size_t m = 0; m < modes; ++m) md << " P" << m + 1 << " (Pa) |";
  md << "\n|---|---|---|---|---|---|";
  for (std::size_t m = 0; m < modes; ++m) md << "---|";
  md << "\n";
  for (const auto& g : ra.groups) {
    md << "| " << g.name << " | " << g.members.size() << " | " << pm(g.e80_J) << " | " << pm(g.power_W) << " | " << pm(g.impacts_per_s)
       << " | " << g.regime;
    if (!g.unanimous) {
      md << " (";
      for (std::size_t i = 0; i < g.regimes.size(); ++i) md << (i ? "/" : "") << g.regimes[i];
      md << ")";
    }
    md << " |";
    for (std::size_t m = 0; m < modes; ++m) md << ' ' << (sensor < g.peaks.size() && m < g.peaks[sensor].size() ? pm(g.peaks[sensor][m]) : "") << " |";
    md << "\n";
  }
  if (modes) md << "\nPeaks of sensor `" << sensor_name << "`.\n";
  md << "\n";
  const auto count = [](const std::vector<Trend>& ts, Support s) {
    return std::count_if(ts.begin(), ts.end(), [&](const Trend& t) { return t.difference.verdict == s; });
  };
  if (!ra.speed_steps.empty()) {
    md << "### E80 against speed, neighbouring speeds\n\n" << count(ra.speed_steps, Support::supported) << " of " << ra.speed_steps.size()
       << " steps supported, " << count(ra.speed_steps, Support::within_spread) << " within the spread, "
       << count(ra.speed_steps, Support::unmeasured) << " unmeasured.\n\n";
    trend_table(md, ra.speed_steps);
  }
  if (!ra.speed_spans.empty()) {
    md << "### Lowest against highest speed\n\n";
    trend_table(md, ra.speed_spans);
  }
  if (!ra.fills.empty()) {
    md << "### One fill level against another at equal speed\n\n" << count(ra.fills, Support::supported) << " of " << ra.fills.size()
       << " differences supported.\n\n";
    trend_table(md, ra.fills);
  }
  md << "### Regime changes between neighbouring speeds\n\n";
  if (ra.regime_changes.empty()) {
    md << "None: neighbouring speeds share their regime.\n\n";
  } else {
    md << "| step | from | to | verdict |\n|---|---|---|---|\n";
    for (const auto& c : ra.regime_changes) md << "| " << c.what << " | " << c.from << " | " << c.to << " | " << to_string(c.verdict) << " |\n";
    md << "\n";
  }
  if (ra.eq6) {
    const Eq6Spread& e = *ra.eq6;
    md << "### Eq. 6 over the replicates\n\n";
    if (e.seeds.empty() && e.bootstrap_samples == 0) {
      md << "Not measured: one replicate set (refit per seed needs two seeds, the bootstrap two replicates in some group).\n\n";
    } else {
      md << "Refitted with the first fit's options above on each replicate set — the conditions of one seed — and on "
         << e.bootstrap_samples << " bootstrap resamples in which every group contributes one of its replicates at random.\n\n"
         << "| peak | w over " << e.seeds.size() << " refits (J/Pa) | w bootstrap (J/Pa) |\n|---|---|---|\n";
      for (std::size_t p = 0; p < std::max(e.weight_spread.size(), e.bootstrap_weights.size()); ++p)
        md << "| P" << (p < e.peaks.size() ? e.peaks[p] : p + 1) << " | " << (p < e.weight_spread.size() ? pm(e.weight_spread[p]) : "") << " | "
           << (p < e.bootstrap_weights.size() ? pm(e.bootstrap_weights[p]) : "") << " |\n";
      double r2_lo = NAN, r2_hi = NAN, loo_lo = NAN, loo_hi = NAN;
      for (double v : e.r2)
        if (std::isfinite(v)) r2_lo = std::isfinite(r2_lo) ? std::min(r2_lo, v) : v, r2_hi = std::isfinite(r2_hi) ? std::max(r2_hi, v) : v;
      for (double v : e.loo_rmse_j)
        if (std::isfinite(v)) loo_lo = std::isfinite(loo_lo) ? std::min(loo_lo, v) : v, loo_hi = std::isfinite(loo_hi) ? std::max(loo_hi, v) : v;
      md << "\nPer seed: R² from " << g4(r2_lo) << " to " << g4(r2_hi) << ", leave-one-out RMSE from " << g4(loo_lo) << " to " << g4(loo_hi)
         << " J. Bootstrap R² 95 % interval: " << g4(e.bootstrap_r2_low) << " to " << g4(e.bootstrap_r2_high) << ".\n";
      for (const auto& w : e.warnings) md << "- " << w << "\n";
      md << "\n";
    }
  }
  return md.str();
}

}  // namespace millsound::study
