#pragma once
// Shared pieces of the synthesis methods (private to acoustics/src).
#include <cmath>
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics::detail {

using SampleIndex = std::int64_t;  // signed: impacts before the grid start have negative sample indices

/// A zero signal on `grid` with one channel per sensor of `sources`.
Signal empty_signal(const SourceTerms& sources, const SampleGrid& grid);

/// First sample at or after t_k and the sub-sample offset tau = t_n - t_k in [0, dt). An impact within 1e-9
/// of a sample of a grid point (<= 1e-14 s at 100 kHz, far below any physical timing) is put on that point,
/// so times written as n/fs land on sample n despite the rounding of (t - t0) fs (Eq. 2 jumps at onset).
struct GridPosition {
  SampleIndex n;
  double tau_s;
};

inline GridPosition grid_position(double t_s, const SampleGrid& grid) {
  constexpr double kSnap = 1e-9;  // samples
  const double p = (t_s - grid.start_s) * grid.sample_rate_hz;  // fractional sample position
  const double n = std::ceil(p - kSnap);
  return {static_cast<SampleIndex>(n), n > p ? (n - p) / grid.sample_rate_hz : 0.0};
}

/// Modes as structure-of-arrays for the hot loops: s_i = -beta_i + i 2 pi f_i and c_i = A_i e^{i phi_i},
/// so that u_i(tau) = Im(c_i e^{s_i tau}) (Eq. 2).
struct ModeArrays {
  std::size_t m = 0;
  std::vector<double> s_re, s_im, c_re, c_im;
  explicit ModeArrays(std::span<const Mode> modes);
};

/// e^{s_i tau} for tau in [0, dt) for every mode, exact to ~1e-16: a table of e^{s_i j dt/L} (std::exp per
/// entry) times a degree-4 Taylor polynomial of e^{s_i r}, r = tau - j dt/L. L is chosen so |s_i| dt/L <= 2e-3,
/// hence the truncation error |x|^5/120 <= 2.7e-16. Cost per impact and mode: 5 complex multiplies.
class SubSampleExp {
 public:
  SubSampleExp(const ModeArrays& modes, double sample_rate_hz);
  /// out_re[i] + i out_im[i] = c_i e^{s_i tau}.
  void phasors(double tau_s, double* out_re, double* out_im) const;

 private:
  const ModeArrays& modes_;
  std::size_t table_size_ = 1;
  double step_s_ = 0.0, inv_step_ = 0.0;
  std::vector<double> table_re_, table_im_;  // [j * m + i] = c_i e^{s_i j step}
};

}  // namespace millsound::acoustics::detail
