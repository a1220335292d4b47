// `modal` synthesis: exact, no truncation window. For mode i at sensor s the signal is Im z[n] with
//   z[n] = w_i z[n-1] + sum_{impacts k landing in sample n} a_ks c_i e^{s_i tau_k},   w_i = e^{s_i dt},
// where tau_k = t_n - t_k in [0, dt) is the exact sub-sample delay (Eq. 2 sampled exactly; the recursion
// only propagates e^{s_i (t_n - t_k)} one sample at a time). Impacts before the grid start enter z[0] with
// e^{s_i (t_0 - t_k)} directly.
// Cost: per impact m phasors (5 complex multiplies each, once per group of 4 sensors) + m complex axpys per sensor;
// per sample 1 complex multiply per mode and sensor. Deterministic: every sensor group runs its own fixed
// sample order; phasors depend only on their impact.
#include <algorithm>
#include <complex>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "synthesis_detail.hpp"

namespace millsound::acoustics {
namespace detail {
struct ModalProblem {
  const SourceTerms* sources;
  const SampleGrid* grid;
  const SubSampleExp* subsample;
  std::size_t m, k_first, k_end;
  double *z_re, *z_im;                        // state per lane [s * m + i]
  const double *lane_w_re, *lane_w_im;        // propagator e^{s_i dt} per lane
  double* output;                             // channel-major signal data
};
}  // namespace detail

namespace {
using detail::ModalProblem;
// One group of sensors [s0, s1) streamed through all samples. M > 0: the mode count fixed at compile time
// (loops unrolled, Table 1 has 6); M = 0: runtime count.
template <int M>
void modal_group(const ModalProblem& p, std::size_t s0, std::size_t s1) {
  using detail::SampleIndex;
  constexpr std::size_t kBatch = 128;
  const std::size_t m = M > 0 ? static_cast<std::size_t>(M) : p.m;
  const std::size_t S = p.sources->sensors(), N = p.grid->samples;
  const SourceTerms& sources = *p.sources;
  const SampleGrid& grid = *p.grid;
  const std::size_t lanes = (s1 - s0) * m;
  double* zr = p.z_re + s0 * m;
  double* zi = p.z_im + s0 * m;
  const double* wr = p.lane_w_re + s0 * m;
  const double* wi = p.lane_w_im + s0 * m;
  std::vector<SampleIndex> batch_sample(kBatch);
  std::vector<double> batch_tau(kBatch), g_re(kBatch * m), g_im(kBatch * m);
  std::size_t next = p.k_first;  // first impact not yet in a batch
  std::size_t q = 0, batch = 0, batch_start = p.k_first;
  for (std::size_t n = 0; n < N; ++n) {
    if (n > 0) {  // z[n] = w z[n-1]   FLOPS: 6 per lane
      for (std::size_t l = 0; l < lanes; ++l) {
        const double r = zr[l], im = zi[l];
        zr[l] = wr[l] * r - wi[l] * im;
        zi[l] = wr[l] * im + wi[l] * r;
      }
    }
    while (true) {  // inject every impact of sample n   FLOPS: 4 m per sensor
      if (q == batch) {
        if (next == p.k_end) break;
        batch_start = next;
        batch = std::min(kBatch, p.k_end - next);
        for (std::size_t b = 0; b < batch; ++b) {
          const detail::GridPosition position = detail::grid_position(sources.t_s[next + b], grid);
          batch_sample[b] = position.n;
          batch_tau[b] = position.tau_s;
        }
        p.subsample->phasors_batch(batch_tau.data(), batch, g_re.data(), g_im.data());
        next += batch;
        q = 0;
      }
      if (static_cast<std::size_t>(batch_sample[q]) != n) break;
      const std::size_t k = batch_start + q;
      const double* gr = &g_re[q * m];
      const double* gi = &g_im[q * m];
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
      ++q;
    }
    for (std::size_t s = s0; s < s1; ++s) {  // signal = sum_i Im z_i (fixed mode order)
      const double* zis = zi + (s - s0) * m;
      double sum = 0.0;
      for (std::size_t i = 0; i < m; ++i) sum += zis[i];
      p.output[s * N + n] = sum;
    }
  }
}

}  // namespace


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

  // Impacts are sorted, so [0, k_first) lie before the grid start and [k_first, k_end) inside it.
  auto sample_of = [&](std::size_t k) { return detail::grid_position(sources.t_s[k], grid).n; };
  std::size_t k_first = 0, k_end = 0;
  {
    std::size_t lo = 0, hi = K;  // first k with sample_of(k) >= 0
    while (lo < hi) { const std::size_t mid = (lo + hi) / 2; if (sample_of(mid) < 0) lo = mid + 1; else hi = mid; }
    k_first = lo;
    hi = K;  // first k with sample_of(k) >= N
    while (lo < hi) { const std::size_t mid = (lo + hi) / 2; if (sample_of(mid) < static_cast<SampleIndex>(N)) lo = mid + 1; else hi = mid; }
    k_end = lo;
  }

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

  // Sensor groups run in parallel; each streams through the samples once, computing the phasors of the next
  // kBatch impacts into a small buffer that stays in L1 (no allocation proportional to impacts or samples).
  constexpr std::size_t kSensorsPerTask = 4;
  const std::size_t groups = (S + kSensorsPerTask - 1) / kSensorsPerTask;
  detail::ModalProblem problem{&sources, &grid, &subsample, m, k_first, k_end, z_re.data(), z_im.data(),
                               lane_w_re.data(), lane_w_im.data(), signal.data.data()};
  tbb::parallel_for(std::size_t{0}, groups, [&](std::size_t group) {
    const std::size_t s0 = group * kSensorsPerTask, s1 = std::min(S, s0 + kSensorsPerTask);
    switch (m) {
      case 1: return modal_group<1>(problem, s0, s1);
      case 2: return modal_group<2>(problem, s0, s1);
      case 3: return modal_group<3>(problem, s0, s1);
      case 4: return modal_group<4>(problem, s0, s1);
      case 5: return modal_group<5>(problem, s0, s1);
      case 6: return modal_group<6>(problem, s0, s1);
      case 7: return modal_group<7>(problem, s0, s1);
      case 8: return modal_group<8>(problem, s0, s1);
      default: return modal_group<0>(problem, s0, s1);
    }
  });
  return signal;
}

}  // namespace millsound::acoustics
