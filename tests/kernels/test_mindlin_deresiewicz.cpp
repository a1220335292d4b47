// The Mindlin-Deresiewicz tangential law (kernels/mindlin_deresiewicz.hpp) against Mindlin & Deresiewicz's closed
// forms at constant normal force: monotonic loading, the unloading branch, reloading (Masing), gross slip, the
// shrinking-contact rule.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "millsound/kernels/mindlin_deresiewicz.hpp"

using millsound::kernels::mindlin_deresiewicz_loading;
using millsound::kernels::mindlin_deresiewicz_step;
using millsound::kernels::mindlin_deresiewicz_unloading;
using millsound::kernels::MindlinDeresiewiczState;

namespace {
// steel on steel: G* = G / (2 (2 - nu)) with G = E / (2 (1 + nu)), E = 208 GPa, nu = 0.3; a 0.1 mm contact at 100 N
constexpr double kG = 208e9 / (2.0 * 1.3) / (2.0 * 1.7), kMu = 0.3, kA = 1e-4, kFn = 100.0;
constexpr double kMuFn = kMu * kFn;
const double kSlip = 3.0 * kMuFn / (16.0 * kG * kA);  // delta_s: gross slip at constant F_n
constexpr int kSteps = 4000;                          // increments over delta_s

/// Drives the law from delta_t = from to to in kSteps * |to - from| / delta_s equal increments; returns the worst
/// |Q - reference(delta_t)| / (mu F_n) along the way.
template <class Reference>
double drive(MindlinDeresiewiczState& s, double from, double to, Reference reference) {
  const int n = static_cast<int>(std::ceil(kSteps * std::abs(to - from) / kSlip));
  const double d = (to - from) / n;
  double worst = 0.0;
  for (int i = 1; i <= n; ++i) {
    const double q = mindlin_deresiewicz_step(s, kG, kMu, kA, kFn, d);
    worst = std::max(worst, std::abs(q - reference(from + i * d)) / kMuFn);
  }
  return worst;
}
}  // namespace

// Explicit increments of dQ = 8 G* a theta d(delta_t) are first order in the increment: measured <= 1.1e-4 of
// mu F_n at 4000 increments over delta_s (largest near gross slip, where theta -> 0); 1e-3 fails a law whose theta
// exponent is 1/2 instead of 1/3 (measured 0.05-0.10 off on every branch).
constexpr double kTol = 1e-3;

TEST(MindlinDeresiewicz, InitialStiffnessIsMindlins) {
  MindlinDeresiewiczState s;
  const double d = 1e-6 * kSlip;
  EXPECT_NEAR(mindlin_deresiewicz_step(s, kG, kMu, kA, kFn, d) / d, 8.0 * kG * kA, 1e-12 * 8.0 * kG * kA);  // k_t0 = 8 G* a
}

TEST(MindlinDeresiewicz, MonotonicLoadingIsTheClosedForm) {
  MindlinDeresiewiczState s;
  const auto closed = [](double x) { return mindlin_deresiewicz_loading(kG, kMu, kA, kFn, x); };
  EXPECT_LT(drive(s, 0.0, 0.999 * kSlip, closed), kTol);
  // beyond delta_s: gross slip, Q = mu F_n exactly
  drive(s, 0.999 * kSlip, 1.5 * kSlip, closed);
  EXPECT_DOUBLE_EQ(s.load_n, kMuFn);
  // the other way: the law is odd in delta_t
  MindlinDeresiewiczState n;
  EXPECT_LT(drive(n, 0.0, -0.8 * kSlip, closed), kTol);
  EXPECT_LT(n.load_n, 0.0);
}

TEST(MindlinDeresiewicz, UnloadingBranchIsTheClosedFormAndReloadingClosesTheLoop) {
  MindlinDeresiewiczState s;
  const double turn = 0.6 * kSlip;
  drive(s, 0.0, turn, [](double x) { return mindlin_deresiewicz_loading(kG, kMu, kA, kFn, x); });
  const double q_star = s.load_n;
  EXPECT_NEAR(q_star, mindlin_deresiewicz_loading(kG, kMu, kA, kFn, turn), kTol * kMuFn);
  const auto unloading = [&](double x) { return mindlin_deresiewicz_unloading(kG, kMu, kA, kFn, turn, q_star, x); };
  EXPECT_LT(drive(s, turn, -turn, unloading), kTol);
  EXPECT_NEAR(s.load_n, -q_star, 2.0 * kTol * kMuFn);  // the loop is symmetric: -Q* at -delta*
  // hysteresis: unloading starts at the initial stiffness 8 G* a, so Q passes 0 before delta_t does (an elastic,
  // path-independent law would give Q = 0 at delta_t = 0): Q(0) = (1 - 0.4^1.5 - 2 (1 - 0.7^1.5)) mu F_n = -0.082 mu F_n
  EXPECT_NEAR(unloading(0.0), (1.0 - std::pow(0.4, 1.5) - 2.0 * (1.0 - std::pow(0.7, 1.5))) * kMuFn, kTol * kMuFn);  // Q* is the driven one
  EXPECT_LT(unloading(0.0), -0.05 * kMuFn);
  // reloading from (-delta*, -Q*) is the unloading branch mirrored, and meets (delta*, Q*) again (Masing)
  const auto reloading = [&](double x) { return -mindlin_deresiewicz_unloading(kG, kMu, kA, kFn, turn, q_star, -x); };
  EXPECT_LT(drive(s, -turn, turn, reloading), 2.0 * kTol);
  EXPECT_NEAR(s.load_n, q_star, 2.0 * kTol * kMuFn);
  // past Q*, the loading curve again (Masing's memory rule), up to gross slip
  EXPECT_LT(drive(s, turn, 0.99 * kSlip, [](double x) { return mindlin_deresiewicz_loading(kG, kMu, kA, kFn, x); }), 2.0 * kTol);
}

TEST(MindlinDeresiewicz, ShrinkingContactScalesTheLoadAndLiftOffClearsIt) {
  MindlinDeresiewiczState s;
  mindlin_deresiewicz_step(s, kG, kMu, kA, kFn, 0.3 * kSlip);
  const double q = s.load_n;
  // a/a_old = 0.5, no new displacement: Q halves (Thornton, Cummins & Cleary 2011); F_n / 2 keeps it below mu F_n
  EXPECT_DOUBLE_EQ(mindlin_deresiewicz_step(s, kG, kMu, 0.5 * kA, 0.5 * kFn, 0.0), 0.5 * q);
  // a growing contact keeps Q
  EXPECT_DOUBLE_EQ(mindlin_deresiewicz_step(s, kG, kMu, kA, kFn, 0.0), 0.5 * q);
  EXPECT_DOUBLE_EQ(mindlin_deresiewicz_step(s, kG, kMu, 0.0, 0.0, 1e-9), 0.0);
  EXPECT_EQ(s.path, MindlinDeresiewiczState::Path::loading);
  EXPECT_EQ(s.turning_load_n, 0.0);
}

TEST(MindlinDeresiewicz, BadInputIsRefused) {
  MindlinDeresiewiczState s;
  EXPECT_THROW(mindlin_deresiewicz_step(s, 0.0, kMu, kA, kFn, 1e-9), std::invalid_argument);
  EXPECT_THROW(mindlin_deresiewicz_step(s, kG, -0.1, kA, kFn, 1e-9), std::invalid_argument);
  EXPECT_THROW(mindlin_deresiewicz_step(s, kG, std::nan(""), kA, kFn, 1e-9), std::invalid_argument);
}
