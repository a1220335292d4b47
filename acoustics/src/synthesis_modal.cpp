// `modal` synthesis: exact, no truncation window. For mode i at sensor s the signal is Im z[n] with
//   z[n] = w_i z[n-1] + sum_{impacts k landing in sample n} a_ks c_i e^{s_i tau_k},   w_i = e^{s_i dt},
// where tau_k = t_n - t_k in [0, dt) is the exact sub-sample delay (Eq. 2 sampled exactly; the recursion
// only propagates e^{s_i (t_n - t_k)} one sample at a time). Impacts before the grid start enter z[0] with
// e^{s_i (t_0 - t_k)} directly.
// Cost: per impact m phasors (5 complex multiplies each, shared by all sensors) + m complex axpys per sensor;
// per sample 1 complex multiply per mode and sensor. Deterministic: every sensor group runs its own fixed
// sample order; phasors depend only on their impact.
#include <algorithm>
#include <complex>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "synthesis_detail.hpp"

namespace millsound::acoustics {

Signal synthesise_modal(const SourceTerms& sources, std::span<const Mode> mode_table, const SampleGrid& grid) {
  using detail::SampleIndex;
  Signal signal = detail::empty_signal(sources, grid);
  const std::size_t S = sources.sensors(), N = grid.samples, K = sources.impacts();
  const detail::ModeArrays modes(mode_table);
  const std::size_t m = modes.m;
  if (N == 0 || S == 0 || m == 0) return signal;
  const detail::SubSampleExp subsample(modes, grid.sample_rate_hz);
  const double dt = 1.0 / grid.sample_rate_hz;

  std::vector<double> w_re(m), w_im(m);  // one-sample propagator e^{s_i dt}
  for (std::size_t i = 0; i < m; ++i) {
    const std::complex<double> w = std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * dt);
    w_re[i] = w.real();
    w_im[i] = w.imag();
  }

  std::vector<double> lane_w_re(S * m), lane_w_im(S * m);  // propagator per lane [s * m + i]
  for (std::size_t l = 0; l < S * m; ++l) {
    lane_w_re[l] = w_re[l % m];
    lane_w_im[l] = w_im[l % m];
  }

  // Sample index of every impact; impacts at or after the end are dropped.
  std::vector<SampleIndex> sample_of(K);
  std::vector<double> tau_of(K);
  for (std::size_t k = 0; k < K; ++k) {
    const detail::GridPosition position = detail::grid_position(sources.t_s[k], grid);
    sample_of[k] = position.n;
    tau_of[k] = position.tau_s;
  }
  const std::size_t k_end = static_cast<std::size_t>(
      std::lower_bound(sample_of.begin(), sample_of.end(), static_cast<SampleIndex>(N)) - sample_of.begin());
  std::size_t k_first = static_cast<std::size_t>(
      std::lower_bound(sample_of.begin(), sample_of.begin() + k_end, SampleIndex{0}) - sample_of.begin());

  // State z per (sensor, mode), lanes [s * m + i]; impacts before the start contribute their ring-down to z[0].
  std::vector<double> z_re(S * m, 0.0), z_im(S * m, 0.0);
  for (std::size_t k = 0; k < k_first; ++k) {
    const double age = grid.start_s - sources.t_s[k];  // t_0 - t_k > 0
    for (std::size_t i = 0; i < m; ++i) {
      const std::complex<double> e = std::complex<double>(modes.c_re[i], modes.c_im[i]) *
                                     std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * age);
      for (std::size_t s = 0; s < S; ++s) {
        z_re[s * m + i] += sources.amplitude[k * S + s] * e.real();
        z_im[s * m + i] += sources.amplitude[k * S + s] * e.imag();
      }
    }
  }

  // Blocks of at most kBlockSamples samples and kBlockImpacts impacts bound the phasor buffer.
  constexpr std::size_t kBlockSamples = 8192, kBlockImpacts = 16384, kSensorsPerTask = 4;
  std::vector<double> g_re, g_im;  // phasors c_i e^{s_i tau_k} of the block's impacts, [k_local * m + i]
  std::size_t k0 = k_first;
  for (std::size_t b0 = 0; b0 < N;) {
    std::size_t b1 = std::min(N, b0 + kBlockSamples);
    std::size_t k1 = static_cast<std::size_t>(
        std::lower_bound(sample_of.begin() + k0, sample_of.begin() + k_end, static_cast<SampleIndex>(b1)) - sample_of.begin());
    if (k1 - k0 > kBlockImpacts) {  // shorten the block; always keep every impact of its last sample
      b1 = std::max<std::size_t>(b0 + 1, static_cast<std::size_t>(sample_of[k0 + kBlockImpacts]));
      k1 = static_cast<std::size_t>(
          std::lower_bound(sample_of.begin() + k0, sample_of.begin() + k_end, static_cast<SampleIndex>(b1)) - sample_of.begin());
    }
    const std::size_t kb = k1 - k0;
    g_re.resize(kb * m);
    g_im.resize(kb * m);
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, kb, 512), [&](const tbb::blocked_range<std::size_t>& r) {
      for (std::size_t q = r.begin(); q != r.end(); ++q) subsample.phasors(tau_of[k0 + q], &g_re[q * m], &g_im[q * m]);
    });
    const std::size_t groups = (S + kSensorsPerTask - 1) / kSensorsPerTask;
    tbb::parallel_for(std::size_t{0}, groups, [&](std::size_t group) {
      const std::size_t s0 = group * kSensorsPerTask, s1 = std::min(S, s0 + kSensorsPerTask);
      const std::size_t lanes = (s1 - s0) * m;
      double* zr = z_re.data() + s0 * m;
      double* zi = z_im.data() + s0 * m;
      const double* wr = lane_w_re.data() + s0 * m;
      const double* wi = lane_w_im.data() + s0 * m;
      std::size_t k = k0;
      for (std::size_t n = b0; n < b1; ++n) {
        if (n > 0) {  // z[n] = w z[n-1]   FLOPS: 6 per lane
          for (std::size_t l = 0; l < lanes; ++l) {
            const double r = zr[l], im = zi[l];
            zr[l] = wr[l] * r - wi[l] * im;
            zi[l] = wr[l] * im + wi[l] * r;
          }
        }
        for (; k < k1 && static_cast<std::size_t>(sample_of[k]) == n; ++k) {  // inject   FLOPS: 4 m per sensor
          const double* gr = &g_re[(k - k0) * m];
          const double* gi = &g_im[(k - k0) * m];
          for (std::size_t s = s0; s < s1; ++s) {
            const double a = sources.amplitude[k * S + s];
            if (a == 0.0) continue;
            double* zrs = zr + (s - s0) * m;
            double* zis = zi + (s - s0) * m;
            for (std::size_t i = 0; i < m; ++i) {
              zrs[i] += a * gr[i];
              zis[i] += a * gi[i];
            }
          }
        }
        for (std::size_t s = s0; s < s1; ++s) {  // signal = sum_i Im z_i (fixed mode order)
          const double* zis = zi + (s - s0) * m;
          double sum = 0.0;
          for (std::size_t i = 0; i < m; ++i) sum += zis[i];
          signal.channel(s)[n] = sum;
        }
      }
    });
    k0 = k1;
    b0 = b1;
  }
  return signal;
}

}  // namespace millsound::acoustics
