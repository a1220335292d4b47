#pragma once
// Which features of the signal carry the flow (issue 17 pt 2): estimators of three answers a mill operator wants —
// E80 (paper section 3.1), the impact rate and the power draw — from a condition's signal features (features.hpp),
// each a linear least-squares fit (acoustics/regression.hpp: ordinary, non-negative, ridge with the penalty chosen
// by leave-one-condition-out cross-validation inside the training set), compared on in-sample R², the
// leave-one-condition-out RMSE and held-out tests (train on some speeds or one fill, predict the others).
//
// A condition is a replicate group (replicates.hpp: the runs that differ only in scene.seed): every split keeps all
// seeds of a condition on one side, so no seed of a held-out condition trains its fit.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/regression.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/features.hpp"
#include "millsound/study/replicates.hpp"
#include "millsound/study/spread.hpp"

namespace millsound::study {

/// The answers estimated.
enum class Target { e80, impact_rate, power };
inline constexpr Target kTargets[] = {Target::e80, Target::impact_rate, Target::power};
/// "e80_J", "impacts_per_s", "power_W" (the summary keys of drum::RunSummary)
const char* to_string(Target t);
const char* unit_of(Target t);   ///< "J", "1/s", "W"
const char* title_of(Target t);  ///< "E80", "impact rate", "power draw"
/// The condition's answer: E80 (v_n above impacts.min_normal_velocity_mps), counted impacts per second (the impacts
/// that make sound), mean power draw over the recording window.
double target_value(const ConditionResult& c, Target t);

/// The estimators compared (names as `millsound report --estimator NAME` takes them).
enum class EstimatorKind {
  mean,        ///< no feature: the training conditions' mean (what every other estimator must beat)
  eq6,         ///< the paper's Eq. 6: sum w_i P_i, ordinary least squares through the origin (the baseline)
  eq6_nnls,    ///< Eq. 6 with w_i >= 0
  peaks,       ///< P_i with an intercept, ridge
  bands,       ///< mean square in each mode's band and over the whole band, intercept, ridge
  rate,        ///< the impact-rate proxies that track it: shot-noise rate, transient mean square; intercept, ridge
  per_impact,  ///< P_i^2 / shot-noise rate (energy per heard impact) and the shot-noise rate, intercept, ridge
  combined,    ///< every feature above, intercept, ridge
};
struct EstimatorSpec {
  EstimatorKind kind = EstimatorKind::mean;
  const char* name = "";
  const char* title = "";
  bool intercept = false, nonnegative = false, ridge = false;
};
/// Every estimator, in the report's order (eq6 first after mean).
const std::vector<EstimatorSpec>& estimator_specs();
/// The spec of a name; throws std::invalid_argument listing the names for an unknown one.
const EstimatorSpec& estimator_spec(const std::string& name);
/// "mean, eq6, ..." for messages.
std::string estimator_names();
/// `--estimator auto`: for each target the estimator of least mean held-out nRMSE (EstimatorComparison::winner).
inline constexpr const char* kAutoEstimator = "auto";
/// The default estimator of `millsound report`: `auto`. On the replicated paper sweep (60 runs) the paper's Eq. 6 does
/// not win any target (mean held-out nRMSE of E80: `mean` 1.21, `eq6` 4.26), and the winner differs per target.
inline constexpr const char* kDefaultEstimator = kAutoEstimator;
/// Checks a `--estimator` value: `auto` or an estimator's name; throws std::invalid_argument listing both otherwise.
void check_estimator_choice(const std::string& choice);

/// The feature columns of an estimator: names and values for a condition's features. `peaks` are the 1-based P_i
/// the report fits (the sweep's [report] peaks). Values are NaN where the features lack them (a condition whose
/// signal could not be read has only its peaks).
std::vector<std::string> feature_names(EstimatorKind kind, const std::vector<std::size_t>& peaks, std::size_t modes);
std::vector<double> feature_row(EstimatorKind kind, const SignalFeatures& f, const std::vector<std::size_t>& peaks);

/// A train/test split of the conditions (replicate groups).
struct Split {
  std::string name;                ///< e.g. "speeds 30-50 -> 55-75 rpm", "FL 0.35 -> FL 0.5"
  std::vector<bool> train_group;   ///< per group: true = trains, false = tested
};
/// The held-out splits of a set of groups: speeds low half -> high half and the reverse, interleaved speeds (every
/// other speed trains) and the reverse, and each fill level -> the others. Splits with an empty side are left out.
std::vector<Split> held_out_splits(const std::vector<ReplicateGroup>& groups);

/// A fit's error on conditions it did not see.
struct HeldOutScore {
  std::string split;
  std::size_t train = 0, test = 0;  ///< conditions (groups) on each side
  double rmse = 0.0;                ///< over the test rows (target unit)
  double nrmse = 0.0;               ///< rmse / sd of the target over all rows (comparable across targets)
  std::string error;                ///< why the split could not be scored (then rmse, nrmse are NaN)
};

/// One estimator of one target, fitted and scored.
struct EstimatorScore {
  EstimatorSpec spec;
  Target target = Target::e80;
  std::vector<std::string> features;
  std::optional<acoustics::RegressionResult> fit;  ///< fitted to every condition (unset for `mean` or on error)
  double mean_value = 0.0;                         ///< the mean of the target (the `mean` estimator's prediction)
  double penalty = 0.0;                            ///< ridge penalty chosen on all conditions (0 if none)
  std::vector<double> fitted, loo;                 ///< per row: in-sample and leave-one-condition-out predictions
  std::string loo_error;                           ///< why leave-one-out failed (then loo, loo_rmse are NaN)
  double r2 = 0.0, rmse = 0.0, loo_rmse = 0.0, loo_nrmse = 0.0;
  std::vector<HeldOutScore> held_out;
  double held_out_nrmse = 0.0;                     ///< mean over the scored splits: the ranking number
  Spread loo_rmse_over_seeds;                      ///< LOO RMSE refitted on each seed's conditions alone (n = seeds)
  std::vector<double> feature_min, feature_max;    ///< training range of each feature
  std::string error;                               ///< why it was not fitted (then only spec, target and error are set)
};

/// The comparison over a sweep.
struct EstimatorComparison {
  std::vector<std::string> rows;                   ///< condition names, one row each
  std::vector<std::size_t> group_of_row;           ///< the replicate group of each row
  std::vector<ReplicateGroup> groups;
  std::size_t sensor = 0;                          ///< the fit sensor whose signal the features are of
  std::size_t seeds = 1;                           ///< replicate sets (most members of a group)
  std::vector<Split> splits;
  std::vector<std::size_t> peaks;                  ///< P_i the peak estimators use
  std::vector<ConditionFeatures> features;         ///< per row
  std::vector<double> heard_rate_per_s;            ///< per row: HeardImpacts::effective_rate_per_s (NaN without impacts.csv)
  std::vector<EstimatorScore> scores;              ///< per estimator and target (estimator-major)
  std::vector<double> target_seed_sd;              ///< per target: pooled sd within the groups, the seed noise (NaN: one seed)
  /// Per target: the estimator of least mean held-out nRMSE, ties to the earlier in estimator_specs() (empty when
  /// none scored): what `--estimator auto` writes into the fit file (held_out_winners).
  std::vector<std::string> winner;
  std::vector<std::string> notes;                  ///< what was left out and why
};

/// Fits and scores every estimator for every target over the conditions with the sensor's peaks. Estimators whose
/// features some row lacks are reported with the reason and left out.
EstimatorComparison compare_estimators(const std::vector<ConditionResult>& conditions, std::size_t sensor,
                                       std::vector<std::size_t> peaks, const FeatureSettings& settings);
/// Per target (kTargets order): the estimator of least mean held-out nRMSE among `scores` that were fitted and scored,
/// ties to the earlier in estimator_specs(); "" when none was scored (EstimatorComparison::winner).
std::vector<std::string> held_out_winners(const std::vector<EstimatorScore>& scores);
/// The comparison's score of (name, target); nullptr when absent.
const EstimatorScore* find_score(const EstimatorComparison& c, const std::string& name, Target t);

/// What the sensor hears of a condition's impacts, from its impacts.csv (not its signal): a_k = amplitude scale x
/// delta(x_k) of each counted impact at the sensor (acoustics::prepare_sources, Eqs. 1 and 3), over the record.
struct HeardImpacts {
  double effective_rate_per_s = 0.0;  ///< N_eff / T, N_eff = (sum a^2)^2 / sum a^4: what Campbell's rate estimates
  double weighted_rate_per_s = 0.0;   ///< sum a^2 / T (a reference impact at the sensor counts 1)
};
/// nullopt (with `why`) when the condition has no readable impacts.csv or the sensor is missing.
std::optional<HeardImpacts> heard_impacts(const ConditionResult& c, std::size_t sensor, std::string& why);

/// How the rate proxies track the impact rate: Pearson r of each signal quantity with the counted impacts per
/// second (the target) and with the rate the sensor effectively hears (HeardImpacts), linear and of the
/// logarithms, over the rows read from their signals.
struct ProxyTracking {
  std::string feature;
  double r = 0.0, r_log = 0.0;            ///< against impacts/s
  double r_heard = 0.0, r_heard_log = 0.0;  ///< against N_eff / T (NaN when no impacts.csv)
};
std::vector<ProxyTracking> rate_proxy_tracking(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions);

/// The fit file's estimators: the settings their features are read with, and per target its own estimator (name,
/// kind, feature names and training ranges, one regression) with the leave-one-condition-out RMSE `predict` prints as
/// the uncertainty and why it was chosen. Targets may hold different estimators (`--estimator auto`).
struct FittedEstimator {
  std::size_t sensor = 0;
  std::string sensor_name;
  std::vector<std::size_t> peaks;
  FeatureSettings settings;
  std::string choice;  ///< what chose them: `auto`, an estimator's name (`--estimator NAME`), or "" (an older fit file)
  struct PerTarget {
    Target target = Target::e80;
    std::string name;                                ///< the estimator of this target (estimator_specs())
    EstimatorKind kind = EstimatorKind::eq6;
    std::vector<std::string> features;               ///< its feature columns
    std::vector<double> feature_min, feature_max;    ///< their training range
    std::optional<acoustics::RegressionResult> fit;  ///< unset: the `mean` estimator
    double mean_value = 0.0;                         ///< the training conditions' mean of the target
    double loo_rmse = 0.0;                           ///< leave-one-condition-out RMSE (target unit)
    double held_out_nrmse = 0.0;                     ///< its mean held-out nRMSE (NaN: not scored)
    double mean_held_out_nrmse = 0.0;                ///< the training mean's (`mean`) on the same splits (NaN: unknown)
    std::string why;                                 ///< why this estimator holds the target (fit file and report)
  };
  std::vector<PerTarget> targets;  ///< the targets with an estimator, in kTargets order
  struct Unfitted {
    Target target = Target::e80;
    std::string why;
  };
  std::vector<Unfitted> unfitted;  ///< the targets without one, with the reason
  /// The target's estimator; nullptr when it has none.
  const PerTarget* find(Target t) const;
  /// The one estimator name when every target holds the same, else "e80_J: mean, impacts_per_s: combined, ...".
  std::string label() const;
};

/// The estimators a comparison fitted, for the fit file: `choice` = an estimator's name puts that estimator on every
/// target (throws std::invalid_argument when it was not fitted for one, with why); `auto` puts on each target its
/// winner (least mean held-out nRMSE, ties to the earlier in estimator_specs()), and a target none could be scored on
/// is left unfitted with the reason.
FittedEstimator fitted_estimator(const EstimatorComparison& c, const std::string& choice, std::size_t sensor,
                                 const std::string& sensor_name, const FeatureSettings& settings);
/// The paper's Eq. 6 of an old fit file (E80 only): the estimator a file without "estimator" holds.
FittedEstimator eq6_estimator(const Eq6Fit& fit);
nlohmann::json estimator_to_json(const FittedEstimator& e);
/// Reads the per-target block estimator_to_json writes, and the older single-estimator block (one "name",
/// "features", "feature_min", "feature_max" for every target). Throws std::invalid_argument naming the bad key.
FittedEstimator estimator_from_json(const nlohmann::json& j);
/// The fit file's estimator: its "estimator" block, else Eq. 6 from the file's own fit.
FittedEstimator estimator_of_fit_file(const nlohmann::json& j, const Eq6Fit& fit);
/// What `predict` says of a target whose estimator is `mean`: (chosen by `auto`) the recording's features did not beat
/// the training mean on held-out data, so the value is the training mean, not a measurement of the recording. ""
/// for any other estimator.
std::string mean_estimator_note(const FittedEstimator& e, const FittedEstimator::PerTarget& t);

/// One estimate per target.
struct Estimate {
  Target target = Target::e80;
  double value = 0.0;
  double loo_rmse = 0.0;
  std::string estimator;  ///< the estimator's name
};
/// Each target's estimator applied to one window's features (one Estimate per fitted target, in e.targets order);
/// `in_range` is false when a feature of some target's estimator lies outside its training range (by more than 1e-5
/// relative).
std::vector<Estimate> apply_estimator(const FittedEstimator& e, const SignalFeatures& f, bool* in_range = nullptr);

/// report.md's section, report/data/estimators.csv (estimator, target, split, rmse, nrmse: the figure's data) and
/// report.json's "estimators".
/// `fitted`: the fit file's estimators (the section names the one chosen for each target).
std::string estimators_markdown(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions, const FittedEstimator& fitted);
std::string estimators_csv(const EstimatorComparison& c);
std::string features_csv(const EstimatorComparison& c, const std::vector<ConditionResult>& conditions);
nlohmann::json estimators_to_json(const EstimatorComparison& c);

}  // namespace millsound::study
