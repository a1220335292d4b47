#pragma once
// Replicates in a sweep (issue 12 point 3): conditions that differ only in the filling seed (a grid axis
// "scene.seed") are one group — one answer with its spread (mean ± sd over the seeds, n). The report states
// every trend (E80 against speed at each fill, one fill against the other, the regime changes) with the
// verdict of the rule in spread.hpp, and the Eq. 6 fit with its spread: refitted on each replicate set (the
// conditions of one seed) and bootstrapped over the replicates (each group contributes one of its seeds,
// drawn at random).
//
// Groups: two conditions belong together when their summaries' resolved scenes are equal apart from
// scene.seed and scene.name (so shards and any grid axis besides the seed keep them apart). A sweep without
// a seed axis gives groups of one: every spread is "unmeasured", never zero.
// Regime changes: the regime of a group is its replicates' common name, "mixed" when they disagree; a change
// between neighbouring speeds is supported when both groups are unanimous with n >= 2, within the spread when
// either is mixed, unmeasured when either has one replicate.
#include <cstddef>
#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "millsound/study/analysis.hpp"
#include "millsound/study/spread.hpp"

namespace millsound::study {

/// Conditions that differ only in scene.seed.
struct ReplicateGroup {
  std::string name;                    ///< the first member's name without its seed part ("FL0.35_N45rpm")
  std::vector<std::size_t> members;    ///< indices into the conditions, in their order
  std::vector<std::int64_t> seeds;     ///< scene.seed of each member (-1 when the summary has none)
  double fill_level_requested = 0.0, rpm = 0.0;
  Spread e80_J, e50_J, power_W, impacts_per_s, airborne_fraction, shell_layer_rotation_ratio;
  std::vector<std::vector<Spread>> peaks;  ///< [sensor][mode]: amplitude P_i over the members
  std::vector<std::string> regimes;        ///< each member's regime name
  std::string regime;                      ///< the common name, or "mixed"
  bool unanimous = true;
};

/// One stated trend: answer b against answer a.
struct Trend {
  std::string quantity;    ///< "e80_J", "power_W" or "impacts_per_s"
  std::string what;        ///< e.g. "FL 0.35: 30 -> 35 rpm"
  std::size_t a = 0, b = 0;  ///< group indices
  Difference difference;
};

struct RegimeChange {
  std::string what;        ///< e.g. "FL 0.5: 55 -> 60 rpm"
  std::size_t a = 0, b = 0;
  std::string from, to;
  Support verdict = Support::unmeasured;
};

/// Eq. 6 fitted once per replicate set and over bootstrap resamples of the replicates.
struct Eq6Spread {
  std::vector<std::size_t> peaks;             ///< 1-based P_i fitted
  std::vector<std::int64_t> seeds;            ///< the replicate sets refitted (one fit each)
  std::vector<std::vector<double>> weights;   ///< [refit][peak] w_i (J/Pa)
  std::vector<double> r2, loo_rmse_j;         ///< per refit (NaN where undefined)
  std::vector<Spread> weight_spread;          ///< [peak] over the refits
  Spread r2_spread, loo_rmse_spread;
  std::size_t bootstrap_samples = 0;          ///< resamples that fitted
  std::vector<Spread> bootstrap_weights;      ///< [peak] over the resamples
  double bootstrap_r2_low = std::numeric_limits<double>::quiet_NaN();   ///< 2.5 % quantile of R² over the resamples
  double bootstrap_r2_high = std::numeric_limits<double>::quiet_NaN();  ///< 97.5 % quantile
  std::vector<std::string> warnings;          ///< refits that failed and why
};

struct ReplicateAnalysis {
  std::vector<ReplicateGroup> groups;
  std::size_t min_replicates = 0, max_replicates = 0;
  bool spread_measured = false;               ///< some group has n >= 2
  std::vector<Trend> speed_steps;             ///< neighbouring speeds at each fill (E80)
  std::vector<Trend> speed_spans;             ///< lowest against highest speed at each fill (E80, power, impact rate)
  std::vector<Trend> fills;                   ///< one fill against another at equal speed (E80, power, impact rate)
  std::vector<RegimeChange> regime_changes;   ///< neighbouring speeds whose regimes differ
  std::optional<Eq6Spread> eq6;               ///< when a fit was possible
};

/// Number of bootstrap resamples of the Eq. 6 fit (fixed generator seed: the report is reproducible).
inline constexpr std::size_t kEq6BootstrapSamples = 200;

/// The groups of a set of conditions (see the header comment), in the order of their first members.
std::vector<ReplicateGroup> group_replicates(const std::vector<ConditionResult>& conditions);

/// Groups, trends and, when `sensor`/`peaks` fit (as fit_eq6 takes them), the Eq. 6 spread with `options`.
ReplicateAnalysis analyse_replicates(const std::vector<ConditionResult>& conditions, std::size_t sensor,
                                     const std::vector<std::size_t>& peaks, const acoustics::FitOptions& options);

}  // namespace millsound::study

namespace millsound::study {

/// The report's rendering of a replicate analysis (report_replicates.cpp): report.json "replicates",
/// report/data/groups.csv (one row per group: mean and sd of each answer, the fit sensor's peaks) and the
/// report.md section. `sensor` is the fit sensor whose peaks are shown.
nlohmann::json replicates_to_json(const ReplicateAnalysis& analysis, const std::vector<ConditionResult>& conditions, std::size_t sensor);
std::string groups_csv(const ReplicateAnalysis& analysis, std::size_t sensor);
std::string replicates_markdown(const ReplicateAnalysis& analysis, const std::vector<ConditionResult>& conditions, std::size_t sensor);

}  // namespace millsound::study
