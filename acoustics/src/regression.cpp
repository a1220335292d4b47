// Least-squares fit of paper Eq. 6, E80 = sum_i w_i P_i (+ c): ordinary (QR), non-negative (Lawson-Hanson),
// leave-one-out diagnostics and JSON (de)serialisation.
#include "millsound/acoustics/regression.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/json_fields.hpp"
#include "millsound/acoustics/number_text.hpp"

namespace millsound::acoustics {
namespace {

std::string fmt(double v) { return number_text(v, 17); }

// Rows a fit needs: one per unknown (weights, plus the intercept); a ridge penalty determines the weights of
// any 2 rows (the penalty rows make the augmented design full rank).
Eigen::Index required_rows(Eigen::Index columns, const FitOptions& options) {
  return options.ridge > 0.0 ? 2 : columns + (options.intercept ? 1 : 0);
}

void validate_inputs(const Eigen::MatrixXd& peaks, const Eigen::VectorXd& e80, const FitOptions& options) {
  if (peaks.cols() == 0)
    throw std::invalid_argument("fit_e80: the peaks matrix has no columns; pass one column per spectral peak P_i");
  if (peaks.rows() != e80.size())
    throw std::invalid_argument("fit_e80: peaks has " + std::to_string(peaks.rows()) + " rows (conditions) but e80 has " +
                                std::to_string(e80.size()) + " values; pass one E80 per condition");
  for (Eigen::Index r = 0; r < peaks.rows(); ++r) {
    for (Eigen::Index c = 0; c < peaks.cols(); ++c)
      if (!std::isfinite(peaks(r, c)))
        throw std::invalid_argument("fit_e80: peak P" + std::to_string(c + 1) + " of condition " + std::to_string(r) +
                                    " is " + fmt(peaks(r, c)) + "; every peak amplitude must be finite (Pa)");
    if (!std::isfinite(e80(r)))
      throw std::invalid_argument("fit_e80: E80 of condition " + std::to_string(r) + " is " + fmt(e80(r)) +
                                  "; every E80 must be finite (J)");
  }
  if (!(options.ridge >= 0.0) || !std::isfinite(options.ridge))
    throw std::invalid_argument("fit_e80: ridge penalty = " + fmt(options.ridge) + " must be a finite number >= 0 (0 = no penalty)");
  const Eigen::Index unknowns = required_rows(peaks.cols(), options);
  if (peaks.rows() < unknowns)
    throw std::invalid_argument("fit_e80: " + std::to_string(peaks.rows()) + " conditions cannot determine " +
                                (options.ridge > 0.0 ? std::string("a penalised fit (it needs 2 or more)")
                                                     : std::to_string(unknowns) + " unknowns (" + std::to_string(peaks.cols()) + " weights" +
                                                           (options.intercept ? " + intercept" : "") + ")") +
                                "; add conditions, use fewer peaks, or drop the intercept");
  if (!(options.rank_tolerance > 0.0) || !(options.rank_tolerance < 1.0))
    throw std::invalid_argument("fit_e80: rank_tolerance = " + fmt(options.rank_tolerance) + " must lie in (0, 1)");
}

struct Solution {
  Eigen::VectorXd weights;
  double intercept = 0.0;
  std::size_t nnls_iterations = 0;
};

// The design the solver sees: with an intercept the free constant is eliminated exactly by centring
// (min_c ||A w + c 1 - b|| is attained at c = mean(b) - mean(A) w), which keeps NNLS's constraint off c.
struct Design {
  Eigen::MatrixXd a;
  Eigen::VectorXd b;
  Eigen::RowVectorXd mean_a;
  double mean_b = 0.0;
};

Design make_design(const Eigen::MatrixXd& peaks, const Eigen::VectorXd& e80, bool intercept) {
  Design d;
  if (intercept) {
    d.mean_a = peaks.colwise().mean();
    d.mean_b = e80.mean();
    d.a = peaks.rowwise() - d.mean_a;
    d.b = e80.array() - d.mean_b;
  } else {
    d.mean_a = Eigen::RowVectorXd::Zero(peaks.cols());
    d.a = peaks;
    d.b = e80;
  }
  return d;
}

// Ridge as least squares on the augmented design [A; sqrt(lambda) diag(||a_j||)], b padded with zeros (the
// penalty of FitOptions::ridge); a column of zeros stays unpenalised (its weight is irrelevant, QR pivots it out).
void augment_for_ridge(Design& d, double ridge) {
  if (!(ridge > 0.0)) return;
  const Eigen::Index n = d.a.rows(), m = d.a.cols();
  Eigen::MatrixXd a(n + m, m);
  a.topRows(n) = d.a;
  a.bottomRows(m) = (std::sqrt(ridge) * d.a.colwise().norm()).asDiagonal();
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n + m);
  b.head(n) = d.b;
  d.a = std::move(a);
  d.b = std::move(b);
}

Solution solve(const Eigen::MatrixXd& peaks, const Eigen::VectorXd& e80, const FitOptions& options) {
  Design d = make_design(peaks, e80, options.intercept);
  augment_for_ridge(d, options.ridge);
  Solution s;
  if (options.nonnegative) {
    const NnlsResult r = nnls(d.a, d.b);
    if (!r.converged)
      throw std::runtime_error("fit_e80: Lawson-Hanson NNLS did not converge in " + std::to_string(r.iterations) +
                               " iterations; the peaks matrix is probably badly scaled or nearly singular");
    s.weights = r.x;
    s.nnls_iterations = r.iterations;
  } else {
    Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(d.a);
    qr.setThreshold(options.rank_tolerance);
    s.weights = qr.solve(d.b);
  }
  s.intercept = options.intercept ? d.mean_b - d.mean_a.dot(s.weights) : 0.0;
  return s;
}

Eigen::MatrixXd drop_row(const Eigen::MatrixXd& m, Eigen::Index row) {
  Eigen::MatrixXd out(m.rows() - 1, m.cols());
  out.topRows(row) = m.topRows(row);
  out.bottomRows(m.rows() - 1 - row) = m.bottomRows(m.rows() - 1 - row);
  return out;
}

Eigen::VectorXd drop_row(const Eigen::VectorXd& v, Eigen::Index row) {
  Eigen::VectorXd out(v.size() - 1);
  out.head(row) = v.head(row);
  out.tail(v.size() - 1 - row) = v.tail(v.size() - 1 - row);
  return out;
}

double rms(const Eigen::VectorXd& v) { return std::sqrt(v.squaredNorm() / static_cast<double>(v.size())); }

std::vector<double> to_std(const Eigen::VectorXd& v) { return {v.data(), v.data() + v.size()}; }

nlohmann::json optional_number(const std::optional<double>& v) {
  return v && std::isfinite(*v) ? nlohmann::json(*v) : nlohmann::json(nullptr);
}

}  // namespace

NnlsResult nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, double tolerance, std::size_t max_iterations) {
  const Eigen::Index n = a.rows(), p = a.cols();
  if (b.size() != n)
    throw std::invalid_argument("nnls: A has " + std::to_string(n) + " rows but b has " + std::to_string(b.size()));
  if (tolerance <= 0.0) {
    // Dual-feasibility threshold: the gradient A^T r is computed with a rounding error of about
    // eps * ||A||_1 * ||r|| per term; 10 * eps * ||A||_1 * max(n, p) is the customary safe bound (as SciPy).
    const double norm1 = p > 0 ? a.cwiseAbs().colwise().sum().maxCoeff() : 0.0;
    tolerance = 10.0 * std::numeric_limits<double>::epsilon() * norm1 * static_cast<double>(std::max(n, p));
  }
  if (max_iterations == 0) max_iterations = 3 * static_cast<std::size_t>(p) + 10;

  NnlsResult out;
  out.x = Eigen::VectorXd::Zero(p);
  std::vector<bool> passive(static_cast<std::size_t>(p), false);
  std::vector<bool> blocked(static_cast<std::size_t>(p), false);  // w_j > 0 by rounding only (see below)
  Eigen::VectorXd w = a.transpose() * (b - a * out.x);

  while (true) {
    Eigen::Index t = -1;
    double w_max = tolerance;
    for (Eigen::Index j = 0; j < p; ++j)
      if (!passive[j] && !blocked[j] && w(j) > w_max) {
        w_max = w(j);
        t = j;
      }
    if (t < 0) {
      out.converged = true;  // KKT: x >= 0, w_j <= tol on the zero set, w_j ~ 0 on the passive set
      break;
    }
    if (out.iterations >= max_iterations) break;
    ++out.iterations;
    passive[t] = true;

    bool first_inner = true, moved = false;
    while (true) {
      std::vector<Eigen::Index> idx;
      for (Eigen::Index j = 0; j < p; ++j)
        if (passive[j]) idx.push_back(j);
      Eigen::MatrixXd ap(n, static_cast<Eigen::Index>(idx.size()));
      for (std::size_t k = 0; k < idx.size(); ++k) ap.col(static_cast<Eigen::Index>(k)) = a.col(idx[k]);
      const Eigen::VectorXd sp = ap.colPivHouseholderQr().solve(b);
      Eigen::VectorXd s = Eigen::VectorXd::Zero(p);
      for (std::size_t k = 0; k < idx.size(); ++k) s(idx[k]) = sp(static_cast<Eigen::Index>(k));

      bool feasible = true;
      for (Eigen::Index j : idx) feasible = feasible && s(j) > 0.0;
      if (feasible) {
        out.x = s;
        moved = true;
        break;
      }
      if (first_inner && s(t) <= 0.0) {
        // The variable just freed cannot move positive: its positive dual was rounding noise. Block it until x
        // changes, otherwise the outer loop would select it again forever.
        passive[t] = false;
        blocked[t] = true;
        break;
      }
      first_inner = false;
      // Step from x towards s until the first passive variable hits zero, then release it.
      double alpha = std::numeric_limits<double>::infinity();
      Eigen::Index hit = -1;
      for (Eigen::Index j : idx)
        if (s(j) <= 0.0) {
          const double ratio = out.x(j) / (out.x(j) - s(j));
          if (ratio < alpha) {
            alpha = ratio;
            hit = j;
          }
        }
      out.x += alpha * (s - out.x);
      out.x(hit) = 0.0;
      moved = true;
      for (Eigen::Index j : idx)
        if (out.x(j) <= 0.0) {
          out.x(j) = 0.0;
          passive[j] = false;
        }
    }
    if (moved) std::fill(blocked.begin(), blocked.end(), false);
    w = a.transpose() * (b - a * out.x);
  }
  return out;
}

RegressionResult fit_e80(const Eigen::MatrixXd& peaks_pa, const Eigen::VectorXd& e80_j, const FitOptions& options) {
  validate_inputs(peaks_pa, e80_j, options);
  const Eigen::Index n = peaks_pa.rows(), m = peaks_pa.cols();
  const Eigen::Index unknowns = required_rows(m, options);

  RegressionResult res;
  res.intercept = options.intercept;
  res.nonnegative = options.nonnegative;
  res.ridge = options.ridge;
  res.conditions = static_cast<std::size_t>(n);

  // Conditioning of the design actually solved (centred when the intercept is eliminated).
  const Design d = make_design(peaks_pa, e80_j, options.intercept);
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(d.a);
  const Eigen::VectorXd sv = svd.singularValues();
  const double s_max = sv.size() ? sv(0) : 0.0;
  res.rank = 0;
  for (Eigen::Index k = 0; k < sv.size(); ++k)
    if (sv(k) > options.rank_tolerance * s_max) ++res.rank;
  res.condition_number = (sv.size() && sv(sv.size() - 1) > 0.0) ? s_max / sv(sv.size() - 1)
                                                                 : std::numeric_limits<double>::infinity();
  res.rank_deficient = res.rank < static_cast<std::size_t>(m);
  if (res.rank_deficient && options.ridge > 0.0) {
    res.rank_deficient = false;  // the penalty makes the weights unique; say what it resolved
    res.warnings.push_back("the unpenalised design is rank deficient (rank " + std::to_string(res.rank) + " < " + std::to_string(m) +
                           "); the ridge penalty " + fmt(options.ridge) + " makes the weights unique");
  } else if (res.rank_deficient)
    res.warnings.push_back("design is rank deficient (rank " + std::to_string(res.rank) + " < " + std::to_string(m) +
                           " peaks, condition number " + fmt(res.condition_number) +
                           "): the weights are not unique; some peaks are linear combinations of others");

  const Solution sol = solve(peaks_pa, e80_j, options);
  if (!sol.weights.allFinite() || !std::isfinite(sol.intercept))
    throw std::runtime_error("fit_e80: the least-squares solution is not finite (peaks or E80 too large to square "
                             "in double precision?); rescale the data");
  res.weights_j_per_pa = to_std(sol.weights);
  res.intercept_j = sol.intercept;
  res.nnls_iterations = sol.nnls_iterations;

  const Eigen::VectorXd fitted = (peaks_pa * sol.weights).array() + sol.intercept;
  const Eigen::VectorXd resid = e80_j - fitted;
  res.fitted_j = to_std(fitted);
  res.residuals_j = to_std(resid);
  res.rmse_j = rms(resid);
  const double ss_tot = (e80_j.array() - e80_j.mean()).square().sum();
  if (ss_tot > 0.0) res.r2 = 1.0 - resid.squaredNorm() / ss_tot;

  // Leave-one-out: for a full-rank ordinary fit the exact PRESS identity e_k / (1 - h_kk) (h = leverage of
  // condition k in the hat matrix, + 1/n for the eliminated intercept) gives every refit at once; otherwise
  // (NNLS, ridge, rank deficiency, leverage ~ 1) condition k is dropped and the fit redone.
  if (n - 1 >= unknowns) {
    Eigen::VectorXd loo(n);
    Eigen::VectorXd leverage = Eigen::VectorXd::Constant(n, 2.0);  // > 1 marks "refit"
    // (a ridge fit is refitted too: its penalty scales with the columns' norms, which change with the row left out)
    if (!options.nonnegative && !res.rank_deficient && !(options.ridge > 0.0)) {
      const Eigen::HouseholderQR<Eigen::MatrixXd> qr(d.a);
      const Eigen::MatrixXd q = qr.householderQ() * Eigen::MatrixXd::Identity(n, m);
      leverage = q.rowwise().squaredNorm();
      if (options.intercept) leverage.array() += 1.0 / static_cast<double>(n);
    }
    for (Eigen::Index k = 0; k < n; ++k) {
      if (leverage(k) < 1.0 - 1e-8) {
        loo(k) = e80_j(k) - resid(k) / (1.0 - leverage(k));
      } else {
        const Solution s = solve(drop_row(peaks_pa, k), drop_row(e80_j, k), options);
        loo(k) = peaks_pa.row(k).dot(s.weights) + s.intercept;
      }
    }
    res.loo_predictions_j = to_std(loo);
    res.loo_rmse_j = rms(e80_j - loo);
  } else {
    res.warnings.push_back("leave-one-out error unavailable: " + std::to_string(n) + " conditions leave none over for " +
                           std::to_string(unknowns) + " unknowns");
  }
  return res;
}

double predict_e80(const RegressionResult& fit, const Eigen::VectorXd& peaks_pa) {
  const auto m = static_cast<Eigen::Index>(fit.weights_j_per_pa.size());
  if (peaks_pa.size() != m)
    throw std::invalid_argument("predict_e80: got " + std::to_string(peaks_pa.size()) + " peaks but the fit has " +
                                std::to_string(m) + " weights; pass the same peaks P_1..P_m the fit was made with");
  double e80 = fit.intercept_j;
  for (Eigen::Index i = 0; i < m; ++i) {
    if (!std::isfinite(peaks_pa(i)))
      throw std::invalid_argument("predict_e80: peak P" + std::to_string(i + 1) + " is " + fmt(peaks_pa(i)) +
                                  "; peaks must be finite (Pa)");
    e80 += fit.weights_j_per_pa[static_cast<std::size_t>(i)] * peaks_pa(i);  // Eq. 6
  }
  return e80;
}

Eigen::VectorXd cross_validate(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const std::vector<int>& groups,
                               const FitOptions& options) {
  const Eigen::Index n = x.rows();
  if (y.size() != n || (!groups.empty() && static_cast<Eigen::Index>(groups.size()) != n))
    throw std::invalid_argument("cross_validate: " + std::to_string(n) + " rows, " + std::to_string(y.size()) + " targets and " +
                                std::to_string(groups.size()) + " group labels; pass one of each per row");
  std::vector<int> g = groups;
  if (g.empty())
    for (Eigen::Index k = 0; k < n; ++k) g.push_back(static_cast<int>(k));
  Eigen::VectorXd out = Eigen::VectorXd::Constant(n, std::numeric_limits<double>::quiet_NaN());
  std::vector<int> done;
  for (Eigen::Index k = 0; k < n; ++k) {
    const int fold = g[static_cast<std::size_t>(k)];
    if (std::find(done.begin(), done.end(), fold) != done.end()) continue;
    done.push_back(fold);
    std::vector<Eigen::Index> train, test;
    for (Eigen::Index r = 0; r < n; ++r) (g[static_cast<std::size_t>(r)] == fold ? test : train).push_back(r);
    if (static_cast<Eigen::Index>(train.size()) < required_rows(x.cols(), options))
      throw std::invalid_argument("cross_validate: leaving out group " + std::to_string(fold) + " leaves " + std::to_string(train.size()) +
                                  " rows, too few to fit " + std::to_string(x.cols()) + " columns");
    Eigen::MatrixXd xt(static_cast<Eigen::Index>(train.size()), x.cols());
    Eigen::VectorXd yt(static_cast<Eigen::Index>(train.size()));
    for (std::size_t i = 0; i < train.size(); ++i) xt.row(static_cast<Eigen::Index>(i)) = x.row(train[i]), yt(static_cast<Eigen::Index>(i)) = y(train[i]);
    const Solution s = solve(xt, yt, options);
    for (Eigen::Index r : test) out(r) = x.row(r).dot(s.weights) + s.intercept;
  }
  return out;
}

std::vector<double> default_ridge_grid() {
  std::vector<double> grid;
  for (int k = -12; k <= 6; ++k) grid.push_back(std::pow(10.0, 0.5 * k));
  return grid;
}

RidgeChoice choose_ridge_penalty(const Eigen::MatrixXd& x, const Eigen::VectorXd& y, const std::vector<int>& groups,
                                 const FitOptions& base, const std::vector<double>& grid) {
  RidgeChoice c;
  c.grid = grid;
  double best = std::numeric_limits<double>::infinity();
  for (double lambda : grid) {
    if (!(lambda > 0.0) || !std::isfinite(lambda))
      throw std::invalid_argument("choose_ridge_penalty: grid value " + fmt(lambda) + " must be a finite number > 0");
    FitOptions o = base;
    o.ridge = lambda;
    double rmse = std::numeric_limits<double>::quiet_NaN();
    try {
      validate_inputs(x, y, o);
      rmse = rms(y - cross_validate(x, y, groups, o));
    } catch (const std::invalid_argument&) {
      // a fold too small for this problem: the value is not usable, others may be
    } catch (const std::runtime_error&) {
      // NNLS that did not converge in a fold: likewise
    }
    c.grid_rmse.push_back(rmse);
    if (std::isfinite(rmse) && rmse <= best) best = rmse, c.penalty = lambda, c.cv_rmse = rmse;  // ties: the larger penalty
  }
  if (!std::isfinite(best))
    throw std::invalid_argument("choose_ridge_penalty: no penalty of the grid could be cross-validated (" + std::to_string(x.rows()) +
                                " rows; each fold needs 2 or more to fit)");
  return c;
}

Eigen::VectorXd predict_e80_rows(const RegressionResult& fit, const Eigen::MatrixXd& peaks_pa) {
  Eigen::VectorXd out(peaks_pa.rows());
  for (Eigen::Index r = 0; r < peaks_pa.rows(); ++r) out(r) = predict_e80(fit, Eigen::VectorXd(peaks_pa.row(r).transpose()));
  return out;
}

nlohmann::json regression_to_json(const RegressionResult& fit) {
  nlohmann::json j;
  j["model"] = "E80 = sum_i w_i P_i + c (paper Eq. 6)";
  j["weights_j_per_pa"] = fit.weights_j_per_pa;
  j["intercept_j"] = fit.intercept_j;
  j["intercept"] = fit.intercept;
  j["nonnegative"] = fit.nonnegative;
  j["ridge"] = fit.ridge;
  j["conditions"] = fit.conditions;
  j["peaks"] = fit.weights_j_per_pa.size();
  j["r2"] = optional_number(fit.r2);
  j["rmse_j"] = fit.rmse_j;
  j["loo_rmse_j"] = optional_number(fit.loo_rmse_j);
  j["fitted_j"] = fit.fitted_j;
  j["residuals_j"] = fit.residuals_j;
  j["loo_predictions_j"] = fit.loo_predictions_j;
  // JSON has no infinity: a singular design is written as null (rank_deficient says why).
  j["condition_number"] = optional_number(fit.condition_number);
  j["rank"] = fit.rank;
  j["rank_deficient"] = fit.rank_deficient;
  j["nnls_iterations"] = fit.nnls_iterations;
  j["warnings"] = fit.warnings;
  return j;
}

RegressionResult regression_from_json(const nlohmann::json& j) {
  const JsonFields<std::invalid_argument> f(j, "regression fit JSON", "expected a fit written by regression_to_json");
  RegressionResult fit;
  const nlohmann::json& w = f.required("weights_j_per_pa");
  if (!w.is_array() || w.empty()) f.fail("'weights_j_per_pa' must be a non-empty array of numbers (J/Pa)");
  for (std::size_t i = 0; i < w.size(); ++i) fit.weights_j_per_pa.push_back(f.finite(w[i], "weights_j_per_pa[" + std::to_string(i) + "]"));
  fit.intercept_j = f.required_number("intercept_j");
  fit.intercept = f.flag("intercept", fit.intercept_j != 0.0);
  fit.nonnegative = f.flag("nonnegative", false);
  fit.ridge = f.optional_number("ridge").value_or(0.0);  // files written before ridge existed: none
  if (!(fit.ridge >= 0.0)) f.fail("'ridge' = " + fmt(fit.ridge) + " must be >= 0");
  fit.rank_deficient = f.flag("rank_deficient", false);
  fit.r2 = f.optional_number("r2");
  fit.rmse_j = f.optional_number("rmse_j").value_or(0.0);
  fit.loo_rmse_j = f.optional_number("loo_rmse_j");
  fit.condition_number = f.optional_number("condition_number").value_or(std::numeric_limits<double>::infinity());
  fit.conditions = f.count("conditions");
  fit.rank = f.count("rank");
  fit.nnls_iterations = f.count("nnls_iterations");
  fit.fitted_j = f.numbers("fitted_j");
  fit.residuals_j = f.numbers("residuals_j");
  fit.loo_predictions_j = f.numbers("loo_predictions_j");
  if (const nlohmann::json* warnings = f.find("warnings"); warnings && warnings->is_array())
    for (const auto& s : *warnings)
      if (s.is_string()) fit.warnings.push_back(s.get<std::string>());
  return fit;
}

void write_regression_json(const std::filesystem::path& path, const RegressionResult& fit) {
  write_text_atomically(path, regression_to_json(fit).dump(2) + "\n");
}

RegressionResult read_regression_json(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("regression fit '" + path.string() + "': cannot open the file (check the path)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw std::runtime_error("regression fit '" + path.string() + "' is not valid JSON: " + e.what());
  }
  try {
    return regression_from_json(j);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("regression fit '" + path.string() + "': " + e.what());
  }
}

}  // namespace millsound::acoustics
