// Tests of the ridge-penalised least squares (FitOptions::ridge) against its closed forms, its leave-one-out
// against explicit refits, leave-one-group-out cross-validation and the penalty chosen by it.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "millsound/acoustics/regression.hpp"
#include "../common/test_util.hpp"
#include "acoustics_test_util.hpp"

namespace ma = millsound::acoustics;
using millsound::testutil::contains;
using millsound::testutil::error_of;

namespace {

// values uniform in [-1, 1): centred columns, unrelated to each other
Eigen::MatrixXd random_matrix(Eigen::Index rows, Eigen::Index cols, unsigned seed) {
  return millsound::acoustics::testing::random_uniform_matrix(rows, cols, seed, -1.0, 1.0);
}

}  // namespace

// Orthogonal columns of different norms: the penalty lambda sum ||a_j||^2 w_j^2 shrinks every least-squares
// weight by exactly 1 / (1 + lambda), whatever the column's scale (the scale-free penalty of FitOptions::ridge).
TEST(Ridge, OrthogonalColumnsShrinkByOnePlusLambda) {
  const Eigen::HouseholderQR<Eigen::MatrixXd> qr(random_matrix(12, 3, 1));
  Eigen::MatrixXd x = qr.householderQ() * Eigen::MatrixXd::Identity(12, 3);
  x.col(0) *= 1e-3;  // Pa-sized and rate-sized columns alike
  x.col(2) *= 1e4;
  const Eigen::VectorXd y = random_matrix(12, 1, 2).col(0);
  const ma::RegressionResult ols = ma::fit_e80(x, y);
  for (double lambda : {0.1, 1.0, 7.5}) {
    const ma::RegressionResult r = ma::fit_e80(x, y, {.ridge = lambda});
    EXPECT_EQ(r.ridge, lambda);
    for (int j = 0; j < 3; ++j)  // QR rounding only: 1e-12 relative
      EXPECT_NEAR(r.weights_j_per_pa[j], ols.weights_j_per_pa[j] / (1.0 + lambda), 1e-12 * std::abs(ols.weights_j_per_pa[j])) << j;
  }
}

// One column with an intercept: w = S_xy / ((1 + lambda) S_xx), c = mean(y) - w mean(x), S about the means (the
// intercept is not penalised); the leave-one-out predictions equal explicit refits without the left-out row (the
// penalty scales with the column norms of the rows fitted, so no hat-matrix shortcut: each is a refit).
TEST(Ridge, OneColumnWithInterceptMatchesClosedFormAndRefits) {
  const Eigen::MatrixXd x = random_matrix(9, 1, 3).array() + 5.0;
  const Eigen::VectorXd y = (2.0 * x.col(0)).array() + random_matrix(9, 1, 4).col(0).array();
  const double lambda = 0.8;
  const ma::RegressionResult r = ma::fit_e80(x, y, {.intercept = true, .ridge = lambda});
  const Eigen::VectorXd xc = x.col(0).array() - x.col(0).mean();
  const double w = xc.dot(y.array().matrix() - Eigen::VectorXd::Constant(9, y.mean())) / ((1.0 + lambda) * xc.squaredNorm());
  EXPECT_NEAR(r.weights_j_per_pa[0], w, 1e-12 * std::abs(w));
  EXPECT_NEAR(r.intercept_j, y.mean() - w * x.col(0).mean(), 1e-12 * std::abs(y.mean()));
  ASSERT_EQ(r.loo_predictions_j.size(), 9u);
  for (Eigen::Index k = 0; k < 9; ++k) {
    Eigen::MatrixXd xk(8, 1);
    Eigen::VectorXd yk(8);
    for (Eigen::Index i = 0, j = 0; i < 9; ++i)
      if (i != k) xk(j, 0) = x(i, 0), yk(j++) = y(i);
    const ma::RegressionResult refit = ma::fit_e80(xk, yk, {.intercept = true, .ridge = lambda});
    EXPECT_NEAR(r.loo_predictions_j[k], refit.weights_j_per_pa[0] * x(k, 0) + refit.intercept_j, 1e-10 * std::abs(y(k))) << k;
  }
  // the JSON keeps the penalty
  EXPECT_EQ(ma::regression_from_json(ma::regression_to_json(r)).ridge, lambda);
}

// A penalty makes a rank-deficient design (two equal columns) and an under-determined one (3 rows, 6 columns)
// fittable: the equal columns share the weight equally (the minimum-penalty solution).
TEST(Ridge, PenaltyResolvesRankDeficiencyAndFewRows) {
  Eigen::MatrixXd x = random_matrix(10, 2, 5);
  x.col(1) = x.col(0);
  const Eigen::VectorXd y = 3.0 * x.col(0);
  const ma::RegressionResult r = ma::fit_e80(x, y, {.ridge = 1e-3});
  EXPECT_FALSE(r.rank_deficient);
  EXPECT_NEAR(r.weights_j_per_pa[0], r.weights_j_per_pa[1], 1e-10);
  EXPECT_NEAR(r.weights_j_per_pa[0] + r.weights_j_per_pa[1], 3.0 / (1.0 + 0.5e-3), 1e-9);  // ||a||^2 (w0^2+w1^2) penalty: w = 1.5/(1 + lambda/2)
  EXPECT_FALSE(r.warnings.empty());
  const Eigen::MatrixXd wide = random_matrix(3, 6, 6);
  EXPECT_NO_THROW(ma::fit_e80(wide, Eigen::VectorXd::Ones(3), {.ridge = 0.1}));
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(wide, Eigen::VectorXd::Ones(3)); }), "3 conditions cannot determine 6 unknowns"));
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(wide, Eigen::VectorXd::Ones(3), {.ridge = -1.0}); }), "must be a finite number >= 0"));
}

// Leave-one-group-out: each group's rows are predicted by a fit to the other groups only (explicit refits), and
// one group per row is ordinary leave-one-out (fit_e80's own LOO).
TEST(Ridge, CrossValidationLeavesWholeGroupsOut) {
  const Eigen::MatrixXd x = random_matrix(12, 2, 7);
  const Eigen::VectorXd y = x * Eigen::Vector2d(1.0, -2.0) + 0.1 * random_matrix(12, 1, 8).col(0);
  const std::vector<int> groups = {0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3};  // 4 conditions x 3 seeds
  const ma::FitOptions opt{.intercept = true, .ridge = 0.3};
  const Eigen::VectorXd cv = ma::cross_validate(x, y, groups, opt);
  for (int g = 0; g < 4; ++g) {
    Eigen::MatrixXd xt(9, 2);
    Eigen::VectorXd yt(9);
    for (Eigen::Index i = 0, j = 0; i < 12; ++i)
      if (groups[i] != g) xt.row(j) = x.row(i), yt(j++) = y(i);
    const ma::RegressionResult f = ma::fit_e80(xt, yt, opt);
    for (Eigen::Index i = 0; i < 12; ++i) {
      if (groups[i] != g) continue;
      EXPECT_NEAR(cv(i), ma::predict_e80(f, Eigen::VectorXd(x.row(i).transpose())), 1e-12) << i;
    }
  }
  const Eigen::VectorXd loo = ma::cross_validate(x, y, {}, opt);
  const ma::RegressionResult all = ma::fit_e80(x, y, opt);
  for (Eigen::Index i = 0; i < 12; ++i) EXPECT_NEAR(loo(i), all.loo_predictions_j[i], 1e-10) << i;
  EXPECT_TRUE(contains(error_of([&] { ma::cross_validate(x, y, {0, 1}, opt); }), "12 rows, 12 targets and 2 group labels"));
}

// The chosen penalty is the grid value of least cross-validated error: the minimum of the errors cross_validate
// gives for each value. Noise-free data need no penalty (the smallest value wins); a constant target gives every
// penalty the same error (all weights 0), and a tie goes to the larger penalty.
TEST(Ridge, PenaltyChosenByCrossValidation) {
  const Eigen::MatrixXd x = random_matrix(20, 4, 9);
  const Eigen::VectorXd exact = x * Eigen::Vector4d(1.0, 0.5, -1.0, 2.0);
  const ma::RidgeChoice c = ma::choose_ridge_penalty(x, exact, {}, {.intercept = true});
  EXPECT_EQ(c.penalty, c.grid.front());
  const ma::RidgeChoice flat = ma::choose_ridge_penalty(x, Eigen::VectorXd::Constant(20, 3.0), {}, {.intercept = true});
  EXPECT_EQ(flat.penalty, flat.grid.back());
  const Eigen::VectorXd noise = random_matrix(20, 1, 10).col(0);
  const Eigen::VectorXd some = exact + 3.0 * noise;
  const ma::RidgeChoice s = ma::choose_ridge_penalty(x, some, {}, {.intercept = true});
  ASSERT_EQ(s.grid_rmse.size(), s.grid.size());
  for (std::size_t k = 0; k < s.grid.size(); ++k) {
    ma::FitOptions o{.intercept = true, .ridge = s.grid[k]};
    const Eigen::VectorXd r = some - ma::cross_validate(x, some, {}, o);
    EXPECT_NEAR(s.grid_rmse[k], std::sqrt(r.squaredNorm() / 20.0), 1e-12);
    EXPECT_LE(s.cv_rmse, s.grid_rmse[k]);
  }
}
