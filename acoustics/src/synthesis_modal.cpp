// `modal` synthesis: exact, no truncation window. For mode i at sensor s the signal is Im z[n] with
//   z[n] = w_i z[n-1] + sum_{impacts k landing in sample n} a_ks c_i e^{s_i tau_k},   w_i = e^{s_i dt},
// where tau_k = t_n - t_k in [0, dt) is the exact sub-sample delay (Eq. 2 sampled exactly; the recursion
// only propagates e^{s_i (t_n - t_k)} one sample at a time). Impacts before the grid start enter z[0] with
// e^{s_i (t_0 - t_k)} directly.
// Cost: per impact m phasors (5 complex multiplies each, once per group of 4 sensors) + m complex axpys per sensor;
// per sample 1 complex multiply per mode and sensor (twice: see below).
// Parallel in time: the samples are cut into fixed blocks; each block runs the recursion from a zero state
// (block 0 from the ring-down of earlier impacts) over all sensors x modes at once, then a short serial scan
// carries the end states Z_b = e_b + w^{len_b} Z_{b-1} across blocks and a second parallel pass adds the
// carried state's ring-down Im(w^{j+1} Z_{b-1}) to block b. Fixed blocks and orders: bitwise identical for
// any thread count.
#include <algorithm>
#include <type_traits>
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
  const double *lane_w_re, *lane_w_im;        // propagator e^{s_i dt} per lane
  double* output;                             // channel-major signal data
};
}  // namespace detail

namespace {
using detail::ModalProblem;
// The recursion over samples [n0, n1) for all sensors x modes from state z (updated in place); writes the
// block's local signal. M > 0: mode count fixed at compile time (loops unrolled; Table 1 has 6), M = 0: runtime.
template <int M>
void modal_block(const ModalProblem& p, std::size_t n0, std::size_t n1, std::size_t k0, std::size_t k1, double* zr, double* zi) {
  using detail::SampleIndex;
  constexpr std::size_t kBatch = 128;
  const std::size_t m = M > 0 ? static_cast<std::size_t>(M) : p.m;
  const std::size_t S = p.sources->sensors(), N = p.grid->samples;
  const SourceTerms& sources = *p.sources;
  const std::size_t lanes = S * m;
  const double* wr = p.lane_w_re;
  const double* wi = p.lane_w_im;
  std::vector<SampleIndex> batch_sample(kBatch);
  std::vector<double> batch_tau(kBatch), g_re(kBatch * m), g_im(kBatch * m), row(S);
  const double dt = 1.0 / p.grid->sample_rate_hz;
  std::size_t next = k0;  // first impact not yet in a batch
  std::size_t q = 0, batch = 0, batch_start = k0;
  for (std::size_t n = n0; n < n1; ++n) {
    if (n > n0) {  // z[n] = w z[n-1]   FLOPS: 6 per lane
      for (std::size_t l = 0; l < lanes; ++l) {
        const double r = zr[l], im = zi[l];
        zr[l] = wr[l] * r - wi[l] * im;
        zi[l] = wr[l] * im + wi[l] * r;
      }
    }
    while (true) {  // inject every impact of sample n   FLOPS: 4 m per sensor
      if (q == batch) {
        if (next == k1) break;
        batch_start = next;
        batch = std::min(kBatch, k1 - next);
        for (std::size_t b = 0; b < batch; ++b) {
          const detail::GridPosition position =
              detail::grid_position(sources.t_s[next + b], p.grid->start_s, p.grid->sample_rate_hz, dt);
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
      const double* __restrict a = &sources.amplitude[k * S];  // a_ks for every sensor, contiguous
      for (std::size_t i = 0; i < m; ++i) {                     // vectorised over sensors
        double* __restrict zri = zr + i * S;
        double* __restrict zii = zi + i * S;
        for (std::size_t s = 0; s < S; ++s) {
          zri[s] += a[s] * gr[i];
          zii[s] += a[s] * gi[i];
        }
      }
      ++q;
    }
    // signal = sum_i Im z_i, modes added in fixed order, vectorised over sensors
    for (std::size_t s = 0; s < S; ++s) row[s] = zi[s];
    for (std::size_t i = 1; i < m; ++i)
      for (std::size_t s = 0; s < S; ++s) row[s] += zi[i * S + s];
    for (std::size_t s = 0; s < S; ++s) p.output[s * N + n] = row[s];
  }
}

// Adds the ring-down of the carried state c (lanes) over samples [n0, n1): y[n] += sum_i Im(w_i^{n-n0+1} c_i).
template <int M>
void modal_carry(const ModalProblem& p, std::size_t n0, std::size_t n1, double* cr, double* ci) {
  const std::size_t m = M > 0 ? static_cast<std::size_t>(M) : p.m;
  const std::size_t S = p.sources->sensors(), N = p.grid->samples, lanes = S * m;
  std::vector<double> row(S);
  for (std::size_t n = n0; n < n1; ++n) {
    for (std::size_t l = 0; l < lanes; ++l) {  // FLOPS: 6 per lane
      const double r = cr[l], im = ci[l];
      cr[l] = p.lane_w_re[l] * r - p.lane_w_im[l] * im;
      ci[l] = p.lane_w_re[l] * im + p.lane_w_im[l] * r;
    }
    for (std::size_t s = 0; s < S; ++s) row[s] = ci[s];
    for (std::size_t i = 1; i < m; ++i)
      for (std::size_t s = 0; s < S; ++s) row[s] += ci[i * S + s];
    for (std::size_t s = 0; s < S; ++s) p.output[s * N + n] += row[s];
  }
}

template <int M>
void modal_blocks_all(const ModalProblem& p, const std::vector<std::size_t>& block_start, const std::vector<std::size_t>& block_k,
                      std::vector<double>& end_re, std::vector<double>& end_im, const std::vector<double>& initial_re,
                      const std::vector<double>& initial_im) {
  const std::size_t blocks = block_start.size() - 1;
  const std::size_t lanes = p.sources->sensors() * (M > 0 ? static_cast<std::size_t>(M) : p.m);
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    double* zr = end_re.data() + b * lanes;
    double* zi = end_im.data() + b * lanes;
    if (b == 0) {
      std::copy(initial_re.begin(), initial_re.end(), zr);
      std::copy(initial_im.begin(), initial_im.end(), zi);
    }
    modal_block<M>(p, block_start[b], block_start[b + 1], block_k[b], block_k[b + 1], zr, zi);
  }, tbb::simple_partitioner());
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

  std::vector<double> lane_w_re(S * m), lane_w_im(S * m);  // propagator per lane [i * S + s] (mode-major)
  for (std::size_t l = 0; l < S * m; ++l) {
    lane_w_re[l] = w_re[l / S];
    lane_w_im[l] = w_im[l / S];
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

  // State z per (mode, sensor), lanes [i * S + s]; impacts before the start contribute their ring-down to z[0].
  std::vector<double> z_re(S * m, 0.0), z_im(S * m, 0.0);
  for (std::size_t k = 0; k < k_first; ++k) {
    const double age = grid.start_s - sources.t_s[k];  // t_0 - t_k > 0
    for (std::size_t i = 0; i < m; ++i) {
      const std::complex<double> e = std::complex<double>(modes.c_re[i], modes.c_im[i]) *
                                     std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * age);
      for (std::size_t s = 0; s < S; ++s) {
        z_re[i * S + s] += sources.amplitude[k * S + s] * e.real();
        z_im[i * S + s] += sources.amplitude[k * S + s] * e.imag();
      }
    }
  }

  // Fixed time blocks (independent of the thread count) and the impacts each one injects.
  constexpr std::size_t kBlockSamples = 2048;
  const std::size_t blocks = (N + kBlockSamples - 1) / kBlockSamples;
  std::vector<std::size_t> block_start(blocks + 1), block_k(blocks + 1);
  for (std::size_t b = 0; b <= blocks; ++b) {
    block_start[b] = std::min(N, b * kBlockSamples);
    std::size_t lo = b == 0 ? k_first : block_k[b - 1], hi = k_end;  // first k with sample_of(k) >= start
    while (lo < hi) { const std::size_t mid = (lo + hi) / 2; if (sample_of(mid) < static_cast<SampleIndex>(block_start[b])) lo = mid + 1; else hi = mid; }
    block_k[b] = b == blocks ? k_end : lo;
  }
  const std::size_t lanes = S * m;
  std::vector<double> end_re(blocks * lanes, 0.0), end_im(blocks * lanes, 0.0);
  detail::ModalProblem problem{&sources, &grid, &subsample, m, k_first, k_end, lane_w_re.data(), lane_w_im.data(), signal.data.data()};
  auto dispatch = [&](auto run) {
    switch (m) {
      case 1: return run(std::integral_constant<int, 1>{});
      case 2: return run(std::integral_constant<int, 2>{});
      case 3: return run(std::integral_constant<int, 3>{});
      case 4: return run(std::integral_constant<int, 4>{});
      case 5: return run(std::integral_constant<int, 5>{});
      case 6: return run(std::integral_constant<int, 6>{});
      case 7: return run(std::integral_constant<int, 7>{});
      case 8: return run(std::integral_constant<int, 8>{});
      default: return run(std::integral_constant<int, 0>{});
    }
  };
  // Pass 1: every block from a zero state (block 0 from the earlier impacts' ring-down).
  dispatch([&](auto M) { modal_blocks_all<decltype(M)::value>(problem, block_start, block_k, end_re, end_im, z_re, z_im); });
  // Serial scan: carried[b] = true state at the last sample of block b = end[b] + w^{len_b} carried[b-1].
  std::vector<double> carried_re(end_re), carried_im(end_im);
  for (std::size_t b = 1; b < blocks; ++b) {
    const double len = static_cast<double>(block_start[b + 1] - block_start[b]);
    for (std::size_t l = 0; l < lanes; ++l) {
      const std::size_t i = l / S;
      const std::complex<double> w_len = std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * (len * dt));  // exact
      const std::complex<double> z = std::complex<double>(end_re[b * lanes + l], end_im[b * lanes + l]) +
                                     w_len * std::complex<double>(carried_re[(b - 1) * lanes + l], carried_im[(b - 1) * lanes + l]);
      carried_re[b * lanes + l] = z.real();
      carried_im[b * lanes + l] = z.imag();
    }
  }
  // Pass 2: add the ring-down of the state carried into each block b >= 1.
  tbb::parallel_for(std::size_t{1}, std::max<std::size_t>(blocks, 1), [&](std::size_t b) {
    std::vector<double> cr(carried_re.begin() + static_cast<std::ptrdiff_t>((b - 1) * lanes), carried_re.begin() + static_cast<std::ptrdiff_t>(b * lanes));
    std::vector<double> ci(carried_im.begin() + static_cast<std::ptrdiff_t>((b - 1) * lanes), carried_im.begin() + static_cast<std::ptrdiff_t>(b * lanes));
    dispatch([&](auto M) { modal_carry<decltype(M)::value>(problem, block_start[b], block_start[b + 1], cr.data(), ci.data()); });
  }, tbb::simple_partitioner());
  return signal;
}

}  // namespace millsound::acoustics
