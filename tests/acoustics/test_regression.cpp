// Tests of the Eq. 6 fit E80 = sum_i w_i P_i (+ c): recovery of known weights, NNLS against brute-force
// enumeration and the KKT conditions, leave-one-out against explicit refits, JSON round trip, bad input.
#include "millsound/acoustics/regression.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "../common/test_util.hpp"
#include "acoustics_test_util.hpp"

namespace ma = millsound::acoustics;

namespace {

// Peaks like the paper's Fig. 4b: six peaks of 1..10 Pa per condition, varying independently.
Eigen::MatrixXd random_peaks(Eigen::Index conditions, Eigen::Index peaks, unsigned seed) {
  return millsound::acoustics::testing::random_uniform_matrix(conditions, peaks, seed, 1.0, 10.0);
}

// Weights of a plausible size: E80 of a few mJ from peaks of a few Pa.
Eigen::VectorXd known_weights() {
  Eigen::VectorXd w(6);
  w << 1.5e-4, 3.0e-4, 0.5e-4, 2.2e-4, 4.1e-4, 0.9e-4;
  return w;
}

using millsound::testutil::contains;
using millsound::testutil::error_of;

}  // namespace

TEST(RegressionE80, RecoversExactWeights) {
  const Eigen::MatrixXd p = random_peaks(20, 6, 1);
  const Eigen::VectorXd w = known_weights();
  const Eigen::VectorXd e80 = p * w;
  for (bool nonneg : {false, true}) {
    const ma::RegressionResult fit = ma::fit_e80(p, e80, {.nonnegative = nonneg});
    // Noise-free, well-conditioned (cond ~ 10): only rounding separates the fit from w; 1e-10 relative leaves
    // a margin of ~1e4 over eps * cond.
    ASSERT_EQ(fit.weights_j_per_pa.size(), 6u);
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(fit.weights_j_per_pa[i], w(i), 1e-10 * w(i)) << "weight " << i;
    EXPECT_EQ(fit.intercept_j, 0.0);
    ASSERT_TRUE(fit.r2.has_value());
    EXPECT_NEAR(*fit.r2, 1.0, 1e-12);
    ASSERT_TRUE(fit.loo_rmse_j.has_value());
    EXPECT_LT(*fit.loo_rmse_j, 1e-12 * e80.mean());
    EXPECT_FALSE(fit.rank_deficient);
    EXPECT_EQ(fit.rank, 6u);
    EXPECT_LT(fit.condition_number, 100.0);
    const Eigen::VectorXd pred = ma::predict_e80_rows(fit, p);
    EXPECT_LT((pred - e80).norm(), 1e-12 * e80.norm());
  }
}

TEST(RegressionE80, RecoversWeightsWithinStandardErrorUnderNoise) {
  const Eigen::Index n = 200;
  const Eigen::MatrixXd p = random_peaks(n, 6, 2);
  const Eigen::VectorXd w = known_weights();
  Eigen::VectorXd e80 = p * w;
  const double sigma = 0.02 * e80.mean();  // 2 % scatter of E80 between conditions
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, sigma);
  for (Eigen::Index k = 0; k < n; ++k) e80(k) += noise(rng);

  const ma::RegressionResult fit = ma::fit_e80(p, e80);
  // Ordinary least squares: w_hat - w ~ N(0, sigma^2 (P^T P)^-1). 5 standard errors: a false failure has
  // probability < 6e-7 per weight, and the seed is fixed, so this checks the estimator, not luck.
  const Eigen::MatrixXd cov = sigma * sigma * (p.transpose() * p).inverse();
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(fit.weights_j_per_pa[i], w(i), 5.0 * std::sqrt(cov(i, i))) << "weight " << i;
  // Residual RMS estimates sigma (within 20 %: 194 degrees of freedom give a relative spread of ~5 %).
  EXPECT_NEAR(fit.rmse_j, sigma, 0.2 * sigma);
  // LOO error is at least the in-sample error (each point is predicted without itself).
  ASSERT_TRUE(fit.loo_rmse_j.has_value());
  EXPECT_GE(*fit.loo_rmse_j, fit.rmse_j);
  EXPECT_LT(*fit.loo_rmse_j, 1.2 * sigma);
}

TEST(RegressionE80, InterceptOption) {
  const Eigen::MatrixXd p = random_peaks(15, 6, 4);
  const Eigen::VectorXd w = known_weights();
  const double c = 2.5e-3;  // J
  const Eigen::VectorXd e80 = (p * w).array() + c;
  for (bool nonneg : {false, true}) {
    const ma::RegressionResult fit = ma::fit_e80(p, e80, {.nonnegative = nonneg, .intercept = true});
    EXPECT_TRUE(fit.intercept);
    EXPECT_NEAR(fit.intercept_j, c, 1e-10 * c);  // exact data, rounding only (as above)
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(fit.weights_j_per_pa[i], w(i), 1e-10 * w(i));
    EXPECT_NEAR(ma::predict_e80(fit, Eigen::VectorXd(p.row(3).transpose())), e80(3), 1e-12 * e80(3));
  }
  // Without the intercept the same data cannot be fitted exactly.
  const ma::RegressionResult no_c = ma::fit_e80(p, e80);
  EXPECT_GT(no_c.rmse_j, 1e-6 * c);
}

namespace {

// Reference NNLS: the solution is the unconstrained least-squares fit on some support S with all components
// > 0 (or x = 0); try every one of the 2^p supports and keep the feasible one with the smallest residual.
Eigen::VectorXd brute_force_nnls(const Eigen::MatrixXd& a, const Eigen::VectorXd& b) {
  const Eigen::Index p = a.cols();
  Eigen::VectorXd best = Eigen::VectorXd::Zero(p);
  double best_r = b.squaredNorm();
  for (unsigned mask = 1; mask < (1u << p); ++mask) {
    std::vector<Eigen::Index> idx;
    for (Eigen::Index j = 0; j < p; ++j)
      if (mask & (1u << j)) idx.push_back(j);
    Eigen::MatrixXd as(a.rows(), static_cast<Eigen::Index>(idx.size()));
    for (std::size_t k = 0; k < idx.size(); ++k) as.col(static_cast<Eigen::Index>(k)) = a.col(idx[k]);
    const Eigen::VectorXd xs = as.colPivHouseholderQr().solve(b);
    if ((xs.array() < 0.0).any()) continue;
    Eigen::VectorXd x = Eigen::VectorXd::Zero(p);
    for (std::size_t k = 0; k < idx.size(); ++k) x(idx[k]) = xs(static_cast<Eigen::Index>(k));
    const double r = (a * x - b).squaredNorm();
    if (r < best_r) {
      best_r = r;
      best = x;
    }
  }
  return best;
}

}  // namespace

TEST(Nnls, MatchesBruteForceEnumerationAndSatisfiesKkt) {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  int bound_constraints = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Index p = 1 + trial % 5, n = p + 1 + trial % 4;
    Eigen::MatrixXd a(n, p);
    Eigen::VectorXd b(n);
    for (Eigen::Index r = 0; r < n; ++r) {
      for (Eigen::Index c = 0; c < p; ++c) a(r, c) = g(rng);
      b(r) = g(rng);
    }
    const ma::NnlsResult r = ma::nnls(a, b);
    ASSERT_TRUE(r.converged) << "trial " << trial;
    const Eigen::VectorXd ref = brute_force_nnls(a, b);
    // Both solve the same strictly convex problem (A has full column rank almost surely), so the minimisers
    // agree up to rounding amplified by the conditioning of a random Gaussian A (<~1e3 here).
    EXPECT_LT((r.x - ref).norm(), 1e-9 * (1.0 + ref.norm())) << "trial " << trial;
    // KKT: x >= 0; gradient g = A^T (b - A x) is <= 0 where x = 0 and = 0 where x > 0.
    const Eigen::VectorXd grad = a.transpose() * (b - a * r.x);
    const double tol = 1e-10 * (1.0 + a.norm() * b.norm());
    for (Eigen::Index j = 0; j < p; ++j) {
      EXPECT_GE(r.x(j), 0.0);
      if (r.x(j) > 0.0)
        EXPECT_NEAR(grad(j), 0.0, tol) << "trial " << trial << " j " << j;
      else {
        EXPECT_LE(grad(j), tol) << "trial " << trial << " j " << j;
        ++bound_constraints;
      }
    }
  }
  EXPECT_GT(bound_constraints, 100);  // the constraints were actually exercised
}

TEST(Nnls, HandlesCollinearAndZeroColumns) {
  Eigen::MatrixXd a(5, 3);
  a << 1, 2, 0, 2, 4, 0, 3, 6, 0, 4, 8, 0, 5, 10, 0;  // col 1 = 2 col 0, col 2 = 0
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(5, 1.0, 5.0) * 3.0;
  const ma::NnlsResult r = ma::nnls(a, b);
  ASSERT_TRUE(r.converged);
  EXPECT_LT((a * r.x - b).norm(), 1e-12 * b.norm());  // b lies in the cone: exact fit
  EXPECT_TRUE((r.x.array() >= 0.0).all());
}

TEST(RegressionE80, LeaveOneOutEqualsExplicitRefits) {
  const Eigen::Index n = 12;
  const Eigen::MatrixXd p = random_peaks(n, 4, 6);
  Eigen::VectorXd w(4);
  w << 2e-4, -1e-4, 3e-4, 1e-4;  // one negative weight so that NNLS binds
  Eigen::VectorXd e80 = p * w;
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, 0.05 * e80.mean());
  for (Eigen::Index k = 0; k < n; ++k) e80(k) += noise(rng);

  for (bool nonneg : {false, true})
    for (bool intercept : {false, true}) {
      const ma::FitOptions opt{.nonnegative = nonneg, .intercept = intercept};
      const ma::RegressionResult fit = ma::fit_e80(p, e80, opt);
      ASSERT_EQ(fit.loo_predictions_j.size(), static_cast<std::size_t>(n));
      double ss = 0.0;
      for (Eigen::Index k = 0; k < n; ++k) {
        Eigen::MatrixXd pk(n - 1, 4);
        Eigen::VectorXd ek(n - 1);
        for (Eigen::Index r = 0, o = 0; r < n; ++r)
          if (r != k) {
            pk.row(o) = p.row(r);
            ek(o++) = e80(r);
          }
        const ma::RegressionResult refit = ma::fit_e80(pk, ek, opt);
        const double by_hand = ma::predict_e80(refit, Eigen::VectorXd(p.row(k).transpose()));
        // The ordinary fit uses the PRESS identity, which is exact algebra: only rounding differs (1e-10).
        EXPECT_NEAR(fit.loo_predictions_j[k], by_hand, 1e-10 * std::abs(by_hand))
            << "nonneg " << nonneg << " intercept " << intercept << " k " << k;
        ss += (e80(k) - by_hand) * (e80(k) - by_hand);
      }
      EXPECT_NEAR(*fit.loo_rmse_j, std::sqrt(ss / n), 1e-10 * *fit.loo_rmse_j);
      if (nonneg) {
        for (double wi : fit.weights_j_per_pa) EXPECT_GE(wi, 0.0);
        EXPECT_GT(fit.nnls_iterations, 0u);
      }
    }
}

TEST(RegressionE80, FlagsRankDeficiency) {
  Eigen::MatrixXd p = random_peaks(10, 3, 8);
  p.col(2) = 0.5 * p.col(0) + p.col(1);  // P3 carries no new information
  Eigen::VectorXd w(3);
  w << 1e-4, 2e-4, 3e-4;
  const Eigen::VectorXd e80 = p * w;
  const ma::RegressionResult fit = ma::fit_e80(p, e80);
  EXPECT_TRUE(fit.rank_deficient);
  EXPECT_EQ(fit.rank, 2u);
  ASSERT_FALSE(fit.warnings.empty());
  EXPECT_TRUE(contains(fit.warnings.front(), "rank deficient"));
  // Not unique, but still an exact fit of the data.
  EXPECT_LT((ma::predict_e80_rows(fit, p) - e80).norm(), 1e-10 * e80.norm());
  EXPECT_TRUE(ma::regression_to_json(fit)["rank_deficient"].get<bool>());
}

TEST(RegressionE80, JsonRoundTrip) {
  const Eigen::MatrixXd p = random_peaks(9, 6, 9);
  const Eigen::VectorXd e80 = (p * known_weights()).array() + 1e-3;
  const ma::RegressionResult fit = ma::fit_e80(p, e80, {.nonnegative = true, .intercept = true});
  const nlohmann::json j = nlohmann::json::parse(ma::regression_to_json(fit).dump());
  const ma::RegressionResult back = ma::regression_from_json(j);
  EXPECT_EQ(back.weights_j_per_pa, fit.weights_j_per_pa);  // nlohmann writes doubles round-trip exact
  EXPECT_EQ(back.intercept_j, fit.intercept_j);
  EXPECT_TRUE(back.intercept);
  EXPECT_TRUE(back.nonnegative);
  EXPECT_EQ(back.conditions, 9u);
  EXPECT_EQ(back.loo_predictions_j, fit.loo_predictions_j);
  const Eigen::VectorXd new_condition = random_peaks(1, 6, 10).row(0).transpose();
  EXPECT_EQ(ma::predict_e80(back, new_condition), ma::predict_e80(fit, new_condition));

  nlohmann::json missing = j;
  missing.erase("weights_j_per_pa");
  EXPECT_TRUE(contains(error_of([&] { ma::regression_from_json(missing); }), "'weights_j_per_pa' is missing"));
  nlohmann::json bad = j;
  bad["intercept_j"] = "zero";
  EXPECT_TRUE(contains(error_of([&] { ma::regression_from_json(bad); }), "'intercept_j' must be a number"));
}

TEST(RegressionE80, FitFileRoundTripAndErrors) {
  const millsound::testutil::ScratchDir scratch("regression");
  const std::filesystem::path& dir = scratch.path();
  const Eigen::MatrixXd p = random_peaks(10, 6, 14);
  const ma::RegressionResult fit = ma::fit_e80(p, Eigen::VectorXd(p * known_weights()));
  ma::write_regression_json(dir / "fit.json", fit);
  const ma::RegressionResult back = ma::read_regression_json(dir / "fit.json");
  EXPECT_EQ(back.weights_j_per_pa, fit.weights_j_per_pa);
  std::ofstream(dir / "broken.json") << "{\"weights_j_per_pa\": [1, 2";
  EXPECT_TRUE(contains(error_of([&] { ma::read_regression_json(dir / "broken.json"); }), "broken.json' is not valid JSON"));
  std::ofstream(dir / "empty.json") << "{\"weights_j_per_pa\": [], \"intercept_j\": 0}";
  EXPECT_TRUE(contains(error_of([&] { ma::read_regression_json(dir / "empty.json"); }), "must be a non-empty array"));
  EXPECT_TRUE(contains(error_of([&] { ma::read_regression_json(dir / "absent.json"); }), "cannot open"));
}

TEST(RegressionE80, RejectsBadInputWithClearMessages) {
  const Eigen::MatrixXd p = random_peaks(5, 6, 11);
  const Eigen::VectorXd e80 = p * known_weights();
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(p, e80); }), "5 conditions cannot determine 6 unknowns"));
  const Eigen::MatrixXd p8 = random_peaks(8, 6, 12);
  const Eigen::VectorXd e80_8 = p8 * known_weights();
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(p8, e80); }), "peaks has 8 rows (conditions) but e80 has 5"));
  Eigen::MatrixXd with_nan = p8;
  with_nan(3, 2) = std::nan("");
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(with_nan, e80_8); }), "peak P3 of condition 3 is nan"));
  Eigen::VectorXd e80_inf = e80_8;
  e80_inf(1) = INFINITY;
  EXPECT_TRUE(contains(error_of([&] { ma::fit_e80(p8, e80_inf); }), "E80 of condition 1 is inf"));
  const ma::RegressionResult fit = ma::fit_e80(p8, e80_8);
  EXPECT_TRUE(contains(error_of([&] { ma::predict_e80(fit, Eigen::VectorXd::Ones(5)); }), "got 5 peaks but the fit has 6"));
  // Exactly as many conditions as unknowns: solvable, but no leave-one-out estimate (and said so).
  const Eigen::MatrixXd p6 = random_peaks(6, 6, 13);
  const ma::RegressionResult square = ma::fit_e80(p6, Eigen::VectorXd(p6 * known_weights()));
  EXPECT_FALSE(square.loo_rmse_j.has_value());
  EXPECT_TRUE(square.loo_predictions_j.empty());
  ASSERT_FALSE(square.warnings.empty());
  EXPECT_TRUE(contains(square.warnings.back(), "leave-one-out error unavailable"));
}
