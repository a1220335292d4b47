// Fit of the damped-sinusoid AE model (paper Eqs. 2-3, section 2.2) to a single-impact recording:
// onset detection, matrix-pencil initial estimate, Levenberg-Marquardt refinement.
#include "millsound/acoustics/calibration.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <complex>
#include <limits>
#include <numbers>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/number_text.hpp"

namespace millsound::acoustics {
namespace {

constexpr double two_pi = 2.0 * std::numbers::pi;

std::string fmt(double v) { return number_text(v, 10); }

// A pole of the sampled model, z = exp((-beta + i 2 pi f) / fs), as frequency and decay.
struct Pole {
  double f_hz;
  double beta_per_s;
};

// Per-mode linear coefficients of e^{-beta tau} (a cos(w tau) + b sin(w tau)): a = A sin(phi), b = A cos(phi).
// This Cartesian form keeps LM smooth (no phase wrap, no sign ambiguity of A).
struct LinearMode {
  Pole pole;
  double a;
  double b;
};

// Samples [first, first + count) with tau_n = (first + n) / fs - t0 >= 0.
struct FitWindow {
  std::size_t first = 0;
  std::size_t count = 0;
  double t0_s = 0.0;
  double fs = 0.0;
  double tau(std::size_t n) const { return static_cast<double>(first + n) / fs - t0_s; }
};

void validate(std::span<const double> y, double fs, const CalibrationOptions& o) {
  if (!(fs > 0.0) || !std::isfinite(fs))
    throw std::invalid_argument("calibrate: sample rate " + fmt(fs) + " Hz must be positive and finite");
  if (o.modes == 0) throw std::invalid_argument("calibrate: modes = 0; fit at least one mode (paper: 6)");
  if (!(o.onset_fraction > 0.0 && o.onset_fraction <= 1.0))
    throw std::invalid_argument("calibrate: onset_fraction = " + fmt(o.onset_fraction) + " must lie in (0, 1]");
  if (!(o.tolerance > 0.0 && o.tolerance < 1.0))
    throw std::invalid_argument("calibrate: tolerance = " + fmt(o.tolerance) + " must lie in (0, 1)");
  if (o.max_iterations == 0) throw std::invalid_argument("calibrate: max_iterations = 0; allow at least 1");
  if (o.duration_s && !(*o.duration_s > 0.0))
    throw std::invalid_argument("calibrate: duration_s = " + fmt(*o.duration_s) + " must be positive");
  if (o.t0_s && !(*o.t0_s >= 0.0 && std::isfinite(*o.t0_s)))
    throw std::invalid_argument("calibrate: t0_s = " + fmt(*o.t0_s) + " must be a finite time >= 0 from sample 0");
  if (y.empty()) throw std::invalid_argument("calibrate: the recording has no samples");
  for (std::size_t n = 0; n < y.size(); ++n)
    if (!std::isfinite(y[n]))
      throw std::invalid_argument("calibrate: sample " + std::to_string(n) + " (t = " + fmt(static_cast<double>(n) / fs) +
                                  " s) is " + fmt(y[n]) + "; the recording must contain finite values only");
}

// Onset: the first sample reaching onset_fraction of the peak, moved back to just after the last run of
// quiet_run consecutive samples at the pre-trigger noise level (4 robust standard deviations, from the median
// absolute value before the crossing). Without quiet_pre samples before the crossing the recording is taken
// to start at the impact.
std::size_t detect_onset(std::span<const double> y, double fraction) {
  constexpr std::size_t quiet_pre = 32, quiet_run = 4;
  double peak = 0.0;
  for (double v : y) peak = std::max(peak, std::abs(v));
  std::size_t k = 0;
  while (k < y.size() && std::abs(y[k]) < fraction * peak) ++k;
  if (k < quiet_pre) return 0;
  std::vector<double> pre(k);
  for (std::size_t n = 0; n < k; ++n) pre[n] = std::abs(y[n]);
  std::nth_element(pre.begin(), pre.begin() + static_cast<std::ptrdiff_t>(k / 2), pre.end());
  const double level = 4.0 * 1.4826 * pre[k / 2];  // 1.4826 * median|y| = sigma of Gaussian noise
  std::size_t j = k;
  while (j >= quiet_run) {
    bool quiet = true;
    for (std::size_t q = j - quiet_run; q < j && quiet; ++q) quiet = std::abs(y[q]) <= level;
    if (quiet) break;
    --j;
  }
  return j < quiet_run ? 0 : j;
}

// Matrix pencil (Hua & Sarkar 1990) on y[0, np): Hankel Y (np-L) x (L+1), L = np/3; the `order` dominant
// right singular vectors V; the poles are the eigenvalues of pinv(V[0:L]) V[1:L+1]. Returns the poles with
// 0 < f < fs/2 (the positive-frequency member of each conjugate pair).
std::vector<Pole> pencil_poles(const double* y, std::size_t np, std::size_t order, double fs) {
  const auto l = static_cast<Eigen::Index>(np / 3);
  const Eigen::Index rows = static_cast<Eigen::Index>(np) - l, cols = l + 1;
  Eigen::MatrixXd hankel(rows, cols);
  for (Eigen::Index c = 0; c < cols; ++c)
    for (Eigen::Index r = 0; r < rows; ++r) hankel(r, c) = y[r + c];
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(hankel, Eigen::ComputeThinV);
  const Eigen::MatrixXd v = svd.matrixV().leftCols(static_cast<Eigen::Index>(order));
  const Eigen::MatrixXd v1 = v.topRows(l), v2 = v.bottomRows(l);
  const Eigen::MatrixXd pencil = v1.completeOrthogonalDecomposition().solve(v2);
  const Eigen::EigenSolver<Eigen::MatrixXd> eig(pencil, false);
  std::vector<Pole> poles;
  for (const std::complex<double>& z : eig.eigenvalues()) {
    const double angle = std::arg(z);  // 2 pi f / fs
    if (!(angle > 1e-9 && angle < std::numbers::pi - 1e-9) || !(std::abs(z) > 0.0)) continue;
    poles.push_back({angle * fs / two_pi, std::max(0.0, -std::log(std::abs(z)) * fs)});
  }
  return poles;
}

// Linear least squares for the (a, b) of each pole over the window (poles fixed).
std::vector<LinearMode> linear_amplitudes(std::span<const double> y, const FitWindow& w, const std::vector<Pole>& poles) {
  const auto n = static_cast<Eigen::Index>(w.count);
  const auto k = static_cast<Eigen::Index>(poles.size());
  Eigen::MatrixXd basis(n, 2 * k);
  Eigen::VectorXd rhs(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double tau = w.tau(static_cast<std::size_t>(i));
    rhs(i) = y[w.first + static_cast<std::size_t>(i)];
    for (Eigen::Index p = 0; p < k; ++p) {
      const double e = std::exp(-poles[p].beta_per_s * tau), ph = two_pi * poles[p].f_hz * tau;
      basis(i, 2 * p) = e * std::cos(ph);
      basis(i, 2 * p + 1) = e * std::sin(ph);
    }
  }
  const Eigen::VectorXd coef = basis.colPivHouseholderQr().solve(rhs);
  std::vector<LinearMode> out;
  for (Eigen::Index p = 0; p < k; ++p) out.push_back({poles[p], coef(2 * p), coef(2 * p + 1)});
  return out;
}

// Energy a mode puts into the window: A^2 sum_n e^{-2 beta tau_n} (up to the sin^2 average of 1/2).
double window_energy(const LinearMode& m, const FitWindow& w) {
  const double q = std::exp(-2.0 * m.pole.beta_per_s / w.fs);
  const double e0 = std::exp(-2.0 * m.pole.beta_per_s * w.tau(0));
  const double geometric = q < 1.0 ? (1.0 - std::pow(q, static_cast<double>(w.count))) / (1.0 - q) : static_cast<double>(w.count);
  return (m.a * m.a + m.b * m.b) * e0 * geometric;
}

// ---- Levenberg-Marquardt on theta = per mode (a_i, b_i, f_i) then beta (1 shared or m per mode) ----

struct Layout {
  std::size_t modes;
  bool shared_beta;
  std::size_t size() const { return 3 * modes + (shared_beta ? 1 : modes); }
  std::size_t beta(std::size_t i) const { return 3 * modes + (shared_beta ? 0 : i); }
};

// Residual r = y - model(theta) and, when jac != nullptr, the model Jacobian d model / d theta.
// Cost per call: samples x modes x (1 exp + 1 sincos + ~12 flops); the Jacobian adds 4 stores per sample-mode.
double evaluate(std::span<const double> y, const FitWindow& w, const Layout& lay, const Eigen::VectorXd& theta,
                Eigen::VectorXd& r, Eigen::MatrixXd* jac) {
  const auto n = static_cast<Eigen::Index>(w.count);
  r.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) r(i) = y[w.first + static_cast<std::size_t>(i)];
  if (jac) jac->setZero(n, static_cast<Eigen::Index>(lay.size()));
  for (std::size_t m = 0; m < lay.modes; ++m) {
    const double a = theta(3 * m), b = theta(3 * m + 1), f = theta(3 * m + 2), beta = theta(lay.beta(m));
    const double omega = two_pi * f;
    for (Eigen::Index i = 0; i < n; ++i) {
      const double tau = w.tau(static_cast<std::size_t>(i));
      const double e = std::exp(-beta * tau), c = std::cos(omega * tau), s = std::sin(omega * tau);
      const double value = e * (a * c + b * s);  // Eq. 2, one mode
      r(i) -= value;
      if (jac) {
        auto& j = *jac;
        j(i, static_cast<Eigen::Index>(3 * m)) = e * c;
        j(i, static_cast<Eigen::Index>(3 * m + 1)) = e * s;
        j(i, static_cast<Eigen::Index>(3 * m + 2)) = two_pi * tau * e * (b * c - a * s);
        j(i, static_cast<Eigen::Index>(lay.beta(m))) -= tau * value;
      }
    }
  }
  return 0.5 * r.squaredNorm();
}

// Keeps theta physical: 0 < f < fs/2 (above Nyquist the samples alias), 0 <= beta <= fs/2 (a mode that decays
// to e^{-1/2} within one sample is no mode).
void clip(Eigen::VectorXd& theta, const Layout& lay, double fs) {
  const double f_min = 1e-6 * fs, f_max = 0.5 * fs * (1.0 - 1e-9);
  for (std::size_t m = 0; m < lay.modes; ++m) theta(3 * m + 2) = std::clamp(theta(3 * m + 2), f_min, f_max);
  for (std::size_t k = 3 * lay.modes; k < lay.size(); ++k) theta(k) = std::clamp(theta(k), 0.0, 0.5 * fs);
}

struct LmOutcome {
  Eigen::VectorXd theta;
  double cost;
  std::size_t iterations;
  bool converged;
};

LmOutcome levenberg_marquardt(std::span<const double> y, double y_norm2, const FitWindow& w, const Layout& lay,
                              Eigen::VectorXd theta, const CalibrationOptions& o) {
  const auto p = static_cast<Eigen::Index>(lay.size());
  Eigen::VectorXd r, r_trial;
  Eigen::MatrixXd jac;
  double cost = evaluate(y, w, lay, theta, r, &jac);
  const double eps_floor = 1e3 * std::numeric_limits<double>::epsilon();
  const double rounding_floor = 0.5 * eps_floor * eps_floor * y_norm2;
  double lambda = 1e-3;
  LmOutcome out{theta, cost, 0, false};
  Eigen::MatrixXd jtj(p, p);
  Eigen::VectorXd g(p);
  bool fresh = true;
  while (out.iterations < o.max_iterations) {
    if (cost <= rounding_floor) {  // residual at the rounding floor of the data (|r| <= 1e3 eps |y|)
      out.converged = true;
      break;
    }
    if (fresh) {
      jtj.setZero();
      jtj.selfadjointView<Eigen::Lower>().rankUpdate(jac.transpose());
      jtj = jtj.selfadjointView<Eigen::Lower>();
      g = jac.transpose() * r;
      fresh = false;
    }
    ++out.iterations;
    // Marquardt's scaling: damp each parameter by its own curvature so Hz, 1/s and Pa are treated alike.
    Eigen::MatrixXd a = jtj;
    const double floor = 1e-30 * jtj.diagonal().maxCoeff();
    for (Eigen::Index k = 0; k < p; ++k) a(k, k) += lambda * std::max(jtj(k, k), floor);
    const Eigen::VectorXd step = a.ldlt().solve(g);
    Eigen::VectorXd trial = theta + step;
    clip(trial, lay, w.fs);
    // Converged when the step no longer changes any parameter by more than tolerance (relative).
    bool step_small = true;
    for (Eigen::Index k = 0; k < p; ++k)
      step_small = step_small && std::abs(trial(k) - theta(k)) <= o.tolerance * (std::abs(theta(k)) + o.tolerance);
    if (step_small && lambda <= 1e-2) {  // an undamped (Gauss-Newton-like) step, not one shrunk by lambda
      out.converged = true;
      break;
    }
    const double trial_cost = trial.allFinite() ? evaluate(y, w, lay, trial, r_trial, nullptr)
                                                : std::numeric_limits<double>::infinity();
    if (trial_cost < cost) {
      const double reduction = (cost - trial_cost) / cost;
      theta = trial;
      cost = evaluate(y, w, lay, theta, r, &jac);
      fresh = true;
      lambda = std::max(lambda / 3.0, 1e-15);
      if (reduction < o.tolerance) {
        out.converged = true;
        break;
      }
    } else {
      lambda *= 4.0;
      // No descent even along the (tiny) gradient step: theta is a minimum to rounding precision.
      if (lambda > 1e16) {
        out.converged = true;
        break;
      }
    }
  }
  out.theta = theta;
  out.cost = cost;
  return out;
}

}  // namespace

std::vector<double> damped_sinusoid_sum(std::span<const Mode> modes, double sample_rate_hz, std::size_t samples, double t0_s) {
  std::vector<double> y(samples, 0.0);
  for (std::size_t n = 0; n < samples; ++n) {
    const double tau = static_cast<double>(n) / sample_rate_hz - t0_s;
    if (tau < 0.0) continue;
    for (const Mode& m : modes)  // Eq. 2
      y[n] += m.amplitude_pa * std::exp(-m.beta_per_s * tau) * std::sin(two_pi * m.f_hz * tau + m.phase_rad);
  }
  return y;
}

CalibrationResult calibrate(std::span<const double> y, double fs, const CalibrationOptions& o) {
  validate(y, fs, o);
  double peak = 0.0;
  for (double v : y) peak = std::max(peak, std::abs(v));
  if (peak == 0.0)
    throw std::invalid_argument("calibrate: every one of the " + std::to_string(y.size()) +
                                " samples is zero; the recording holds no impact (wrong channel or file?)");

  CalibrationResult res;
  res.sample_rate_hz = fs;
  res.beta = o.beta;
  FitWindow w;
  w.fs = fs;
  if (o.t0_s) {
    w.t0_s = *o.t0_s;
    w.first = static_cast<std::size_t>(std::ceil(w.t0_s * fs - 1e-9));
  } else {
    w.first = detect_onset(y, o.onset_fraction);
    w.t0_s = static_cast<double>(w.first) / fs;
    res.t0_detected = true;
  }
  const std::size_t available = w.first < y.size() ? y.size() - w.first : 0;
  w.count = o.duration_s ? std::min(available, static_cast<std::size_t>(std::floor(*o.duration_s * fs + 1e-9))) : available;
  const std::size_t needed = 8 * o.modes;  // pencil: L = N/3 >= 2m poles with margin; LM: N >> 3m + 1 unknowns
  if (w.count < needed)
    throw std::invalid_argument("calibrate: only " + std::to_string(w.count) + " samples after t0 = " + fmt(w.t0_s) +
                                " s (of " + std::to_string(y.size()) + "), but " + std::to_string(o.modes) +
                                " modes need at least " + std::to_string(needed) +
                                "; use a longer recording, an earlier t0, or fewer modes");
  res.t0_s = w.t0_s;
  res.first_sample = w.first;
  res.samples = w.count;
  double y_norm2 = 0.0;
  for (std::size_t n = 0; n < w.count; ++n) y_norm2 += y[w.first + n] * y[w.first + n];
  if (y_norm2 == 0.0)
    throw std::invalid_argument("calibrate: the fitted window (samples " + std::to_string(w.first) + " to " +
                                std::to_string(w.first + w.count) + ") is all zeros; choose t0 before the impact");

  // Initial estimate: matrix pencil of order 2m; if noise turned some of the 2m poles real (no positive
  // frequency partner), raise the order two at a time and keep the m strongest.
  const std::size_t np = std::min(w.count, std::max(o.pencil_samples, needed));
  const std::size_t max_order = std::min(2 * o.modes + 8, np / 3);
  std::vector<Pole> poles;
  for (std::size_t order = 2 * o.modes; order <= max_order; order += 2) {
    poles = pencil_poles(y.data() + w.first, np, order, fs);
    res.pencil_order = order;
    if (poles.size() >= o.modes) break;
  }
  if (poles.size() < o.modes)
    throw std::invalid_argument("calibrate: the matrix pencil found only " + std::to_string(poles.size()) +
                                " oscillating modes in " + std::to_string(np) + " samples, fewer than the " +
                                std::to_string(o.modes) + " requested; fit fewer modes");
  std::vector<LinearMode> init = linear_amplitudes(y, w, poles);
  std::sort(init.begin(), init.end(),
            [&](const LinearMode& l, const LinearMode& r) { return window_energy(l, w) > window_energy(r, w); });
  init.resize(o.modes);

  const Layout lay{o.modes, o.beta == BetaModel::shared};
  Eigen::VectorXd theta(static_cast<Eigen::Index>(lay.size()));
  double beta_weighted = 0.0, weight = 0.0;
  for (std::size_t m = 0; m < o.modes; ++m) {
    theta(3 * m) = init[m].a;
    theta(3 * m + 1) = init[m].b;
    theta(3 * m + 2) = init[m].pole.f_hz;
    if (!lay.shared_beta) theta(lay.beta(m)) = init[m].pole.beta_per_s;
    const double e = window_energy(init[m], w);
    beta_weighted += e * init[m].pole.beta_per_s;
    weight += e;
  }
  if (lay.shared_beta) theta(lay.beta(0)) = weight > 0.0 ? beta_weighted / weight : 0.0;  // energy-weighted mean
  clip(theta, lay, fs);
  Eigen::VectorXd r;
  res.initial_residual_rel = std::sqrt(2.0 * evaluate(y, w, lay, theta, r, nullptr) / y_norm2);
  if (!theta.allFinite() || !std::isfinite(res.initial_residual_rel))
    throw std::runtime_error("calibrate: the matrix-pencil estimate of " + std::to_string(o.modes) +
                             " modes is not finite (degenerate recording?); check the signal or fit fewer modes");

  const LmOutcome lm = levenberg_marquardt(y, y_norm2, w, lay, theta, o);
  res.iterations = lm.iterations;
  res.converged = lm.converged;
  res.residual_rel = std::sqrt(2.0 * lm.cost / y_norm2);
  if (!lm.theta.allFinite() || !std::isfinite(res.residual_rel))  // LM accepts finite steps only; never write NaN
    throw std::runtime_error("calibrate: Levenberg-Marquardt produced a non-finite parameter after " +
                             std::to_string(lm.iterations) + " iterations");

  double a_max = 0.0;
  for (std::size_t m = 0; m < o.modes; ++m) {
    const double a = lm.theta(3 * m), b = lm.theta(3 * m + 1);
    Mode mode;
    mode.f_hz = lm.theta(3 * m + 2);
    mode.amplitude_pa = std::hypot(a, b);
    mode.phase_rad = std::atan2(a, b);  // A sin(w t + phi) = A sin(phi) cos(w t) + A cos(phi) sin(w t)
    mode.beta_per_s = lm.theta(lay.beta(m));
    a_max = std::max(a_max, mode.amplitude_pa);
    res.modes.push_back(mode);
  }
  std::sort(res.modes.begin(), res.modes.end(), [](const Mode& l, const Mode& r) { return l.f_hz < r.f_hz; });

  const double resolution_hz = fs / static_cast<double>(w.count);  // Rayleigh resolution of the window
  for (std::size_t m = 0; m < res.modes.size(); ++m) {
    const Mode& md = res.modes[m];
    const std::string name = "mode " + std::to_string(m + 1) + " (" + fmt(md.f_hz) + " Hz)";
    if (md.beta_per_s <= 0.0) res.warnings.push_back(name + ": beta clipped at 0 (no decay)");
    if (md.beta_per_s >= 0.5 * fs) res.warnings.push_back(name + ": beta clipped at fs/2 (decays within a sample)");
    if (md.amplitude_pa < 1e-3 * a_max) res.warnings.push_back(name + ": amplitude below 1e-3 of the largest; fit fewer modes");
    if (m > 0 && md.f_hz - res.modes[m - 1].f_hz < resolution_hz)
      res.warnings.push_back(name + ": within one frequency bin (" + fmt(resolution_hz) + " Hz) of mode " +
                             std::to_string(m) + "; the window cannot separate them, fit fewer modes");
  }
  if (!res.converged)
    res.warnings.push_back("Levenberg-Marquardt stopped at max_iterations = " + std::to_string(o.max_iterations) +
                           " before converging");
  return res;
}

BetaModel parse_beta_model(const std::string& name) {
  if (name == "shared") return BetaModel::shared;
  if (name == "per_mode") return BetaModel::per_mode;
  throw std::invalid_argument("unknown beta model '" + name + "'; use 'shared' (one beta, as the paper) or 'per_mode'");
}

const char* to_string(BetaModel model) { return model == BetaModel::shared ? "shared" : "per_mode"; }

}  // namespace millsound::acoustics
