// The linear link between AE spectral peaks and impact energy, paper Eq. 6: E80 = sum_i w_i P_i (+ c).
//
// Data: one row per operating condition (filling level x rotation speed), one column per spectral peak
// P_1..P_m (Pa); the target is that condition's E80 (J). The weights w_i have unit J/Pa. Fitted by least
// squares, ordinary (column-pivoted Householder QR) or non-negative (Lawson-Hanson NNLS), optionally with an
// unconstrained intercept c (J), optionally penalised (ridge, the penalty chosen by cross-validation:
// choose_ridge_penalty). Leave-one-out (LOO) predictions show how well the fit predicts a condition it has not
// seen, which is what `millsound predict` relies on. The same least squares fits any linear estimator of a
// condition's answer from its signal features (study/estimators.hpp): there the columns are features and the
// target any answer, in its own unit where the names below say J and Pa.
#pragma once

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace millsound::acoustics {

/// How Eq. 6 is fitted.
struct FitOptions {
  bool nonnegative = false;  ///< constrain every w_i >= 0 (Lawson-Hanson NNLS); the intercept stays free
  bool intercept = false;    ///< fit E80 = sum w_i P_i + c instead of the paper's c = 0
  /// A singular value below rank_tolerance * largest singular value of the design counts as zero (rank).
  double rank_tolerance = 1e-10;
  /// Ridge penalty lambda >= 0: minimises ||A w + c - b||^2 + lambda sum_j ||a_j||^2 w_j^2, with a_j column j of
  /// the design the solver sees (centred with an intercept; the intercept is not penalised). Scaled by each
  /// column's own norm, the penalty does not depend on the columns' units: for orthogonal columns every weight
  /// is the least-squares weight times 1 / (1 + lambda). 0 = plain least squares.
  double ridge = 0.0;
};

/// A fitted Eq. 6 and the diagnostics that show how far to trust it.
struct RegressionResult {
  std::vector<double> weights_j_per_pa;  ///< w_1..w_m (J/Pa)
  double intercept_j = 0.0;              ///< c (J); exactly 0 unless FitOptions::intercept
  bool intercept = false;
  bool nonnegative = false;
  double ridge = 0.0;          ///< FitOptions::ridge the fit was made with
  std::size_t conditions = 0;  ///< rows used in the fit
  /// Coefficient of determination 1 - SS_res/SS_tot with SS_tot about the mean E80 (so it may be negative
  /// without an intercept); absent when every E80 is equal (SS_tot = 0).
  std::optional<double> r2;
  double rmse_j = 0.0;                       ///< sqrt(mean residual^2) over the fitted conditions (J)
  std::vector<double> fitted_j;              ///< in-sample predictions per condition (J)
  std::vector<double> residuals_j;           ///< e80 - fitted per condition (J)
  std::vector<double> loo_predictions_j;     ///< condition k predicted by a fit to all others (J); empty if n <= unknowns
  std::optional<double> loo_rmse_j;          ///< sqrt(mean (e80_k - loo_k)^2) (J); absent if n <= unknowns
  double condition_number = 0.0;  ///< 2-norm condition number of the design the solver saw (centred if intercept)
  std::size_t rank = 0;           ///< numerical rank of that design
  bool rank_deficient = false;    ///< rank < m: weights are not unique (a minimum-pivot solution is returned)
  std::size_t nnls_iterations = 0;  ///< Lawson-Hanson outer iterations (0 for ordinary least squares)
  std::vector<std::string> warnings;  ///< human-readable notes (rank deficiency, LOO unavailable, ...)
};

/// Fits Eq. 6 to peaks_pa (conditions x m, Pa) and e80_j (conditions, J). Throws std::invalid_argument on
/// mismatched sizes, non-finite values or fewer conditions than unknowns (m, plus 1 with an intercept; with a
/// ridge penalty the weights are determined by any 2 or more conditions).
RegressionResult fit_e80(const Eigen::MatrixXd& peaks_pa, const Eigen::VectorXd& e80_j, const FitOptions& options = {});

/// E80 (J) predicted by a fit for one condition's peaks P_1..P_m (Pa), Eq. 6.
double predict_e80(const RegressionResult& fit, const Eigen::VectorXd& peaks_pa);
/// E80 (J) predicted for each row of peaks_pa (conditions x m, Pa), Eq. 6.
Eigen::VectorXd predict_e80_rows(const RegressionResult& fit, const Eigen::MatrixXd& peaks_pa);

/// The fit as JSON (weights, intercept, options, diagnostics), for `millsound predict` to load later.
nlohmann::json regression_to_json(const RegressionResult& fit);
/// Reads a fit written by regression_to_json; throws std::invalid_argument naming a missing or bad key.
RegressionResult regression_from_json(const nlohmann::json& j);

/// Writes regression_to_json(fit) to path atomically (temp file + rename).
void write_regression_json(const std::filesystem::path& path, const RegressionResult& fit);
/// Reads a fit file written by write_regression_json; errors name the file and what is wrong.
RegressionResult read_regression_json(const std::filesystem::path& path);

/// Leave-one-group-out cross-validation: for every group (rows with equal groups[k], e.g. the replicates of one
/// condition over filling seeds), the fit to all other rows predicts that group's rows. Returns one prediction
/// per row. Empty groups means one group per row. Throws std::invalid_argument when sizes differ or a fold
/// leaves too few rows to fit (fit_e80's rule), naming the group.
Eigen::VectorXd cross_validate(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const std::vector<int>& groups,
                               const FitOptions& options);

/// The ridge penalty chosen by leave-one-group-out cross-validation over a grid.
struct RidgeChoice {
  double penalty = 0.0;              ///< the grid value with the least cross-validated RMSE (ties: the larger penalty)
  double cv_rmse = 0.0;              ///< that RMSE (target unit)
  std::vector<double> grid;          ///< penalties tried
  std::vector<double> grid_rmse;     ///< cross-validated RMSE of each (NaN where a fold could not be fitted)
};
/// The default grid: lambda = 10^k, k = -6, -5.5, ..., 3 (19 values).
std::vector<double> default_ridge_grid();
/// Chooses FitOptions::ridge for (x, y) by cross_validate over `grid` (each value > 0) with the other options
/// of `base`. Throws std::invalid_argument when no grid value can be cross-validated.
RidgeChoice choose_ridge_penalty(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const std::vector<int>& groups,
                                 const FitOptions& base, const std::vector<double>& grid = default_ridge_grid());

/// Result of a non-negative least-squares solve min ||A x - b||_2 subject to x >= 0.
struct NnlsResult {
  Eigen::VectorXd x;
  std::size_t iterations = 0;  ///< outer (variable-adding) iterations
  bool converged = false;      ///< KKT conditions met within tolerance before the iteration cap
};

/// Lawson-Hanson active-set NNLS (Lawson & Hanson 1974, ch. 23). tolerance <= 0 selects
/// 10 * machine epsilon * ||A||_1 * max(rows, cols) for the dual-feasibility test.
NnlsResult nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, double tolerance = 0.0,
                std::size_t max_iterations = 0);

}  // namespace millsound::acoustics
