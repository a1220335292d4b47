// Replicate groups of a sweep, the trends between them with their verdicts, and the Eq. 6 fit's spread
// (replicates.hpp).
#include "millsound/study/replicates.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <random>
#include <set>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/drum/impacts.hpp"
#include "millsound/drum/summary.hpp"

namespace millsound::study {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

std::string g4(double v) { return acoustics::number_text(v, 4, "n/a"); }  // trend labels

/// Which grid axis a group key leaves free: none (replicates), the speed or the fill level.
enum class FreeAxis { none, speed, fill };

/// What identifies a condition apart from its seed (and the free axis): the resolved scene without scene.seed,
/// scene.name and the keys the sweep's protocol set to start it (protocol_keys: a chain's bed and spin-up), plus
/// the summary's own fill level and speed (summaries without a scene stay apart by those).
nlohmann::json group_key(const ConditionResult& c, FreeAxis free = FreeAxis::none) {
  std::vector<std::string> ignored = {"scene.seed", "scene.name"};
  ignored.insert(ignored.end(), c.protocol_keys.begin(), c.protocol_keys.end());
  if (free == FreeAxis::speed) ignored.push_back("drum.rpm");
  if (free == FreeAxis::fill) ignored.push_back("drum.fill_level");
  nlohmann::json key = {{"scene", drum::scene_record_without(c.run, ignored)}};
  if (free != FreeAxis::fill) key["fill_level_requested"] = c.fill_level_requested;
  if (free != FreeAxis::speed) key["rpm"] = c.rpm;
  return key;
}

std::int64_t seed_of(const ConditionResult& c) { return drum::scene_seed(c.run); }

/// The condition's name without its "seed<v>" part (condition_name joins the grid values with '_').
std::string strip_seed(const std::string& name) {
  std::string out;
  std::size_t start = 0;
  while (start <= name.size()) {
    const std::size_t end = std::min(name.find('_', start), name.size());
    const std::string part = name.substr(start, end - start);
    const bool seed = part.rfind("seed", 0) == 0 && part.size() > 4 &&
                      std::all_of(part.begin() + 4, part.end(), [](char ch) { return std::isdigit(static_cast<unsigned char>(ch)); });
    if (!seed) out += (out.empty() ? "" : "_") + part;
    start = end + 1;
  }
  return out.empty() ? name : out;
}

double impacts_per_s(const ConditionResult& c) { return c.run.statistics.impacts_per_s; }

std::string fill_label(double fl) { return "FL " + g4(fl); }

}  // namespace

std::vector<ReplicateGroup> group_replicates(const std::vector<ConditionResult>& conds) {
  std::vector<ReplicateGroup> groups;
  std::vector<nlohmann::json> keys;
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const nlohmann::json key = group_key(conds[i]);
    auto it = std::find(keys.begin(), keys.end(), key);
    if (it == keys.end()) {
      keys.push_back(key);
      ReplicateGroup g;
      g.name = strip_seed(conds[i].name);
      g.fill_level_requested = conds[i].fill_level_requested;
      g.rpm = conds[i].rpm;
      groups.push_back(std::move(g));
      it = keys.end() - 1;
    }
    ReplicateGroup& g = groups[static_cast<std::size_t>(it - keys.begin())];
    g.members.push_back(i);
    g.seeds.push_back(seed_of(conds[i]));
  }
  for (auto& g : groups) {
    const auto over = [&](auto get) {
      std::vector<double> v;
      for (std::size_t m : g.members) v.push_back(get(conds[m]));
      return spread_of(v);
    };
    g.e80_J = over([](const ConditionResult& c) { return c.e80_J; });
    g.e50_J = over([](const ConditionResult& c) { return c.e50_J; });
    g.power_W = over([](const ConditionResult& c) { return c.power_W; });
    g.impacts_per_s = over([](const ConditionResult& c) { return impacts_per_s(c); });
    g.airborne_fraction = over([](const ConditionResult& c) { return c.regime.measures.airborne_fraction.value_or(kNaN); });
    g.shell_layer_rotation_ratio = over([](const ConditionResult& c) { return c.regime.measures.shell_layer_rotation_ratio.value_or(kNaN); });
    std::size_t sensors = std::numeric_limits<std::size_t>::max();
    for (std::size_t m : g.members) sensors = std::min(sensors, conds[m].peaks.size());
    for (std::size_t s = 0; s < sensors; ++s) {
      std::size_t modes = std::numeric_limits<std::size_t>::max();
      for (std::size_t m : g.members) modes = std::min(modes, conds[m].peaks[s].size());
      g.peaks.emplace_back();
      for (std::size_t k = 0; k < modes; ++k)
        g.peaks[s].push_back(over([&](const ConditionResult& c) { return c.peaks[s][k].amplitude_pa; }));
    }
    for (std::size_t m : g.members) g.regimes.push_back(conds[m].regime.name);
    g.unanimous = std::all_of(g.regimes.begin(), g.regimes.end(), [&](const std::string& r) { return r == g.regimes.front(); });
    g.regime = g.unanimous ? g.regimes.front() : "mixed";
  }
  return groups;
}

ReplicateAnalysis analyse_replicates(const std::vector<ConditionResult>& conds, std::size_t sensor, const std::vector<std::size_t>& peaks,
                                     const acoustics::FitOptions& options) {
  ReplicateAnalysis ra;
  ra.groups = group_replicates(conds);
  const auto& gs = ra.groups;
  if (!gs.empty()) {
    ra.min_replicates = ra.max_replicates = gs.front().members.size();
    for (const auto& g : gs) {
      ra.min_replicates = std::min(ra.min_replicates, g.members.size());
      ra.max_replicates = std::max(ra.max_replicates, g.members.size());
    }
  }
  ra.spread_measured = ra.max_replicates >= 2;
  std::vector<nlohmann::json> speed_keys, fill_keys;  // each group's key with the speed / the fill level left free
  for (const auto& g : gs) {
    speed_keys.push_back(group_key(conds[g.members.front()], FreeAxis::speed));
    fill_keys.push_back(group_key(conds[g.members.front()], FreeAxis::fill));
  }

  const auto trend = [&](const char* quantity, const std::string& what, std::size_t a, std::size_t b) {
    const auto pick = [&](const ReplicateGroup& g) -> const Spread& {
      const std::string q = quantity;
      return q == "e80_J" ? g.e80_J : q == "power_W" ? g.power_W : g.impacts_per_s;
    };
    return Trend{quantity, what, a, b, difference_of(pick(gs[a]), pick(gs[b]))};
  };
  // speed series: groups equal but for the speed, ordered by speed
  std::vector<bool> done(gs.size(), false);
  for (std::size_t i = 0; i < gs.size(); ++i) {
    if (done[i]) continue;
    std::vector<std::size_t> series;
    for (std::size_t j = i; j < gs.size(); ++j)
      if (!done[j] && speed_keys[j] == speed_keys[i]) series.push_back(j), done[j] = true;
    std::sort(series.begin(), series.end(), [&](std::size_t a, std::size_t b) { return gs[a].rpm < gs[b].rpm; });
    const std::string fl = fill_label(gs[i].fill_level_requested);
    for (std::size_t s = 1; s < series.size(); ++s) {
      const std::size_t a = series[s - 1], b = series[s];
      const std::string what = fl + ": " + g4(gs[a].rpm) + " -> " + g4(gs[b].rpm) + " rpm";
      ra.speed_steps.push_back(trend("e80_J", what, a, b));
      if (gs[a].regime != gs[b].regime) {
        RegimeChange rc{what, a, b, gs[a].regime, gs[b].regime, Support::unmeasured};
        if (gs[a].members.size() >= 2 && gs[b].members.size() >= 2)
          rc.verdict = gs[a].unanimous && gs[b].unanimous ? Support::supported : Support::within_spread;
        ra.regime_changes.push_back(rc);
      }
    }
    if (series.size() >= 2) {
      const std::size_t a = series.front(), b = series.back();
      const std::string what = fl + ": " + g4(gs[a].rpm) + " -> " + g4(gs[b].rpm) + " rpm";
      for (const char* q : {"e80_J", "power_W", "impacts_per_s"}) ra.speed_spans.push_back(trend(q, what, a, b));
    }
  }
  // fill pairs: groups equal but for the fill level, each lower fill against each higher one
  for (std::size_t a = 0; a < gs.size(); ++a)
    for (std::size_t b = 0; b < gs.size(); ++b) {
      if (!(gs[a].fill_level_requested < gs[b].fill_level_requested)) continue;
      if (fill_keys[a] != fill_keys[b]) continue;
      const std::string what = g4(gs[a].rpm) + " rpm: " + fill_label(gs[a].fill_level_requested) + " -> " + fill_label(gs[b].fill_level_requested);
      for (const char* q : {"e80_J", "power_W", "impacts_per_s"}) ra.fills.push_back(trend(q, what, a, b));
    }

  // Eq. 6 spread: conditions with the fit sensor's peaks
  std::vector<std::size_t> usable;
  for (std::size_t i = 0; i < conds.size(); ++i)
    if (sensor < conds[i].peaks.size()) usable.push_back(i);
  if (usable.empty()) return ra;
  std::vector<std::size_t> fit_peaks = peaks;
  if (fit_peaks.empty())
    for (std::size_t p = 1; p <= conds[usable.front()].peaks[sensor].size(); ++p) fit_peaks.push_back(p);
  Eq6Spread es;
  es.peaks = fit_peaks;
  const auto fit_of = [&](const std::vector<std::size_t>& rows) -> std::optional<Eq6Fit> {
    std::vector<ConditionResult> sub;
    for (std::size_t r : rows) sub.push_back(conds[r]);
    return fit_eq6(sub, sensor, fit_peaks, options);
  };
  std::set<std::int64_t> seeds;
  for (std::size_t i : usable) seeds.insert(seed_of(conds[i]));
  if (seeds.size() >= 2)
    for (std::int64_t seed : seeds) {
      std::vector<std::size_t> rows;
      for (std::size_t i : usable)
        if (seed_of(conds[i]) == seed) rows.push_back(i);
      try {
        const auto f = fit_of(rows);
        es.seeds.push_back(seed);
        es.weights.push_back(f->result.weights_j_per_pa);
        es.r2.push_back(f->result.r2.value_or(kNaN));
        es.loo_rmse_j.push_back(f->result.loo_rmse_j.value_or(kNaN));
      } catch (const std::exception& e) {
        es.warnings.push_back("seed " + std::to_string(seed) + " (" + std::to_string(rows.size()) + " conditions): not fitted: " + e.what());
      }
    }
  for (std::size_t p = 0; p < fit_peaks.size(); ++p) {
    std::vector<double> w;
    for (const auto& row : es.weights) w.push_back(row[p]);
    es.weight_spread.push_back(spread_of(w));
  }
  es.r2_spread = spread_of(es.r2);
  es.loo_rmse_spread = spread_of(es.loo_rmse_j);
  // bootstrap over replicates: every group with the sensor's peaks gives one of its members, drawn at random
  if (ra.spread_measured) {
    std::vector<std::vector<std::size_t>> pools;
    for (const auto& g : gs) {
      std::vector<std::size_t> pool;
      for (std::size_t m : g.members)
        if (sensor < conds[m].peaks.size()) pool.push_back(m);
      if (!pool.empty()) pools.push_back(pool);
    }
    std::mt19937_64 rng(1);  // fixed: the same report every time; modulo keeps it independent of the library's distributions
    std::vector<std::vector<double>> bw(fit_peaks.size());
    std::vector<double> br2;
    for (std::size_t b = 0; b < kEq6BootstrapSamples; ++b) {
      std::vector<std::size_t> rows;
      for (const auto& pool : pools) rows.push_back(pool[rng() % pool.size()]);
      try {
        const auto f = fit_of(rows);
        for (std::size_t p = 0; p < fit_peaks.size(); ++p) bw[p].push_back(f->result.weights_j_per_pa[p]);
        br2.push_back(f->result.r2.value_or(kNaN));
        ++es.bootstrap_samples;
      } catch (const std::exception&) {
        // a resample the fit refuses (e.g. fewer conditions than peaks) is left out; bootstrap_samples counts the rest
      }
    }
    for (const auto& w : bw) es.bootstrap_weights.push_back(spread_of(w));
    std::vector<double> finite;
    for (double r : br2)
      if (std::isfinite(r)) finite.push_back(r);
    es.bootstrap_r2_low = finite.empty() ? kNaN : drum::quantile(finite, 0.025);
    es.bootstrap_r2_high = finite.empty() ? kNaN : drum::quantile(finite, 0.975);
  }
  ra.eq6 = std::move(es);
  return ra;
}

}  // namespace millsound::study
