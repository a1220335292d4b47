// `direct` synthesis, the paper's formulation (section 4): every impact adds its modes over a truncation
// window. With T_i[j] = e^{s_i j dt} tabulated once (std::exp per entry, so the table is exact) and the
// impact's phasor G_i = c_i e^{s_i tau_k}, sample n_k + j receives a_ks Im(G_i T_i[j])
//   = a_ks (Re G_i Im T_i[j] + Im G_i Re T_i[j])   FLOPS: 2 FMA per impact, mode and sample.
// The output is cut into fixed blocks of samples (independent of the thread count) processed in parallel;
// within a block impacts are taken in batches and the table in L1-sized chunks, each in a fixed order, so
// the result is bitwise reproducible for any number of threads.
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#include "synthesis_detail.hpp"

namespace millsound::acoustics {

Signal synthesise_direct(const SourceTerms& sources, std::span<const Mode> mode_table, const SampleGrid& grid,
                         double window_s) {
  using detail::SampleIndex;
  Signal signal = detail::empty_signal(sources, grid);
  const std::size_t S = sources.sensors(), K = sources.impacts();
  const SampleIndex N = static_cast<SampleIndex>(grid.samples);
  const detail::ModeArrays modes(mode_table);
  const std::size_t m = modes.m;
  if (N == 0 || S == 0 || m == 0 || K == 0) return signal;
  const detail::SubSampleExp subsample(modes, grid.sample_rate_hz);
  const double fs = grid.sample_rate_hz;

  // Per impact: first sample n_k, offset tau_k, and window length W_k = #{j >= 0 : j dt + tau_k < window}.
  std::vector<SampleIndex> sample_of(K), length_of(K);
  std::vector<double> tau_of(K);
  SampleIndex table_length = 0;
  for (std::size_t k = 0; k < K; ++k) {
    const detail::GridPosition position = detail::grid_position(sources.t_s[k], grid);
    sample_of[k] = position.n;
    tau_of[k] = position.tau_s;
    SampleIndex length = N - position.n;  // unbounded window: up to the end of the grid
    if (std::isfinite(window_s)) {
      const double samples_in_window = std::ceil((window_s - position.tau_s) * fs);
      if (samples_in_window < static_cast<double>(length)) length = static_cast<SampleIndex>(std::max(0.0, samples_in_window));
    }
    if (position.n + length <= 0 || position.n >= N) length = 0;  // window entirely outside the grid
    length_of[k] = length;
    table_length = std::max(table_length, length);
  }
  if (table_length == 0) return signal;

  // Decay tables, mode-major: table_re[i * L + j] = Re e^{s_i j dt}.
  const std::size_t L = static_cast<std::size_t>(table_length);
  std::vector<double> table_re(m * L), table_im(m * L);
  tbb::parallel_for(std::size_t{0}, m, [&](std::size_t i) {
    for (std::size_t j = 0; j < L; ++j) {
      const std::complex<double> e =
          std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * (static_cast<double>(j) / fs));
      table_re[i * L + j] = e.real();
      table_im[i * L + j] = e.imag();
    }
  });

  // Impacts are sorted by time, so those overlapping [b0, b1) start at the first k with n_k > b0 - L.
  constexpr SampleIndex kBlock = 16384;  // output samples per task (fixed: determinism)
  constexpr SampleIndex kChunk = 256;    // table samples per chunk: 2 m x 256 x 8 B = 24 KB for 6 modes (L1)
  constexpr std::size_t kBatch = 16;     // impacts sharing one table chunk
  const SampleIndex blocks = (N + kBlock - 1) / kBlock;
  tbb::parallel_for(SampleIndex{0}, blocks, [&](SampleIndex block) {
    const SampleIndex b0 = block * kBlock, b1 = std::min(N, b0 + kBlock);
    const std::size_t k_lo = static_cast<std::size_t>(
        std::upper_bound(sample_of.begin(), sample_of.end(), b0 - table_length) - sample_of.begin());
    const std::size_t k_hi = static_cast<std::size_t>(
        std::lower_bound(sample_of.begin(), sample_of.end(), b1) - sample_of.begin());
    std::vector<double> g_re(kBatch * m), g_im(kBatch * m), mixed(static_cast<std::size_t>(kChunk));
    for (std::size_t kb = k_lo; kb < k_hi; kb += kBatch) {
      const std::size_t ke = std::min(k_hi, kb + kBatch);
      SampleIndex j_min = table_length, j_max = 0;  // table range this batch touches inside the block
      for (std::size_t k = kb; k < ke; ++k) {
        subsample.phasors(tau_of[k], &g_re[(k - kb) * m], &g_im[(k - kb) * m]);
        const SampleIndex lo = std::max<SampleIndex>(0, b0 - sample_of[k]);
        const SampleIndex hi = std::min(length_of[k], b1 - sample_of[k]);
        if (lo < hi) {
          j_min = std::min(j_min, lo);
          j_max = std::max(j_max, hi);
        }
      }
      for (SampleIndex c0 = (j_min / kChunk) * kChunk; c0 < j_max; c0 += kChunk) {
        const SampleIndex c1 = c0 + kChunk;
        for (std::size_t k = kb; k < ke; ++k) {
          const SampleIndex nk = sample_of[k];
          const SampleIndex lo = std::max({SampleIndex{0}, b0 - nk, c0});
          const SampleIndex hi = std::min({length_of[k], b1 - nk, c1});
          if (lo >= hi) continue;
          const double* gr = &g_re[(k - kb) * m];
          const double* gi = &g_im[(k - kb) * m];
          const std::size_t count = static_cast<std::size_t>(hi - lo);
          if (S == 1) {
            const double a = sources.amplitude[k];
            if (a == 0.0) continue;
            double* __restrict y = signal.channel(0) + (nk + lo);
            for (std::size_t i = 0; i < m; ++i) {
              const double pr = a * gr[i], pi = a * gi[i];
              const double* __restrict tr = &table_re[i * L + static_cast<std::size_t>(lo)];
              const double* __restrict ti = &table_im[i * L + static_cast<std::size_t>(lo)];
              for (std::size_t j = 0; j < count; ++j) y[j] += pr * ti[j] + pi * tr[j];
            }
          } else {
            double* __restrict g = mixed.data();
            std::fill(g, g + count, 0.0);
            for (std::size_t i = 0; i < m; ++i) {
              const double pr = gr[i], pi = gi[i];
              const double* __restrict tr = &table_re[i * L + static_cast<std::size_t>(lo)];
              const double* __restrict ti = &table_im[i * L + static_cast<std::size_t>(lo)];
              for (std::size_t j = 0; j < count; ++j) g[j] += pr * ti[j] + pi * tr[j];
            }
            for (std::size_t s = 0; s < S; ++s) {
              const double a = sources.amplitude[k * S + s];
              if (a == 0.0) continue;
              double* __restrict y = signal.channel(s) + (nk + lo);
              for (std::size_t j = 0; j < count; ++j) y[j] += a * g[j];
            }
          }
        }
      }
    }
  }, tbb::simple_partitioner());
  return signal;
}

}  // namespace millsound::acoustics
