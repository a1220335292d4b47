// `direct` synthesis, the paper's formulation (section 4): every impact adds its modes over a truncation
// window. With T_i[j] = e^{s_i j dt} tabulated once (std::exp per entry, so the table is exact) and the
// impact's phasor G_i = c_i e^{s_i tau_k}, sample n_k + j receives a_ks Im(G_i T_i[j])
//   = a_ks (Re G_i Im T_i[j] + Im G_i Re T_i[j])   FLOPS: 2 FMA per impact, mode and sample.
// The same kernel is compiled for the baseline ISA and for AVX2+FMA (picked at run time; results are
// reproducible on a given machine for any thread count, and agree across the two ISAs to rounding).
// The output is cut into fixed blocks of samples (independent of the thread count) processed in parallel;
// within a block impacts are taken in batches and the table in L1-sized chunks, each in a fixed order, so
// the result is bitwise reproducible for any number of threads.
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#define MILLSOUND_DIRECT_ISA baseline
#include "direct_kernel.hpp"
#undef MILLSOUND_DIRECT_ISA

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

  detail::DirectProblem problem;
  problem.m = m;
  problem.sensors = S;
  problem.impacts = K;
  problem.samples = grid.samples;
  problem.table_length = table_length;
  problem.table_re = table_re.data();
  problem.table_im = table_im.data();
  problem.sample_of = sample_of.data();
  problem.length_of = length_of.data();
  problem.tau_of = tau_of.data();
  problem.amplitude = sources.amplitude.data();
  problem.subsample = &subsample;
  problem.output = signal.data.data();
  const bool avx2 = detail::avx2::available();
  constexpr SampleIndex kBlock = 16384;  // output samples per task (fixed, so results do not depend on threads)
  const SampleIndex blocks = (N + kBlock - 1) / kBlock;
  tbb::parallel_for(SampleIndex{0}, blocks, [&](SampleIndex block) {
    const SampleIndex b0 = block * kBlock, b1 = std::min(N, b0 + kBlock);
    if (avx2) {
      detail::avx2::direct_block(problem, b0, b1);
    } else {
      detail::baseline::direct_block(problem, b0, b1);
    }
  }, tbb::simple_partitioner());
  return signal;
}

}  // namespace millsound::acoustics
