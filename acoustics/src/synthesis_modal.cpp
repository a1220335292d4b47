// `modal` synthesis: exact, no truncation window. For mode i at sensor s the signal is Im z[n] with
//   z[n] = w_i z[n-1] + sum_{impacts k landing in sample n} a_ks c_i e^{s_i tau_k},   w_i = e^{s_i dt},
// where tau_k = t_n - t_k in [0, dt) is the exact sub-sample delay (Eq. 2 sampled exactly; the recursion
// only propagates e^{s_i (t_n - t_k)} one sample at a time). Impacts before the grid start enter z[0] with
// e^{s_i (t_0 - t_k)} directly.
// Cost: per impact the m phasors c_i e^{s_i tau_k} once for all sensors (table + short series, no libm call;
// modal_kernel.hpp) and 2 FMA per mode and sensor; per sample 1 complex multiply per mode and sensor (twice:
// see below). The kernels are compiled for the baseline ISA and for AVX2+FMA (picked at run time).
// Parallel in time: the samples are cut into fixed blocks; each block runs the recursion from a zero state
// (block 0 from the ring-down of earlier impacts) over all sensors x modes at once, then a short serial scan
// carries the end states Z_b = e_b + w^{len_b} Z_{b-1} across blocks and a second parallel pass adds the
// carried state's ring-down Im(w^{j+1} Z_{b-1}) to block b. Fixed blocks and orders: bitwise identical for
// any thread count.
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <tbb/parallel_for.h>
#include <tbb/partitioner.h>

#define MILLSOUND_SIMD_ISA baseline
#include "modal_kernel.hpp"
#undef MILLSOUND_SIMD_ISA

namespace millsound::acoustics {

Signal synthesise_modal(const SourceTerms& sources, std::span<const Mode> mode_table, const SampleGrid& grid) {
  using detail::SampleIndex;
  Signal signal = detail::empty_signal(sources, grid);
  const std::size_t S = sources.sensors(), N = grid.samples, K = sources.impacts();
  const detail::ModeArrays modes(mode_table);
  const std::size_t m = modes.m;
  if (N == 0 || S == 0 || m == 0) return signal;
  const double dt = 1.0 / grid.sample_rate_hz;

  // Modes padded to a multiple of 4 slots (zero amplitude, s = 0) so the per-impact loops run at full width.
  const std::size_t slots = (m + 3) / 4 * 4;
  std::vector<double> omega(slots, 0.0), neg_beta(slots, 0.0), w_re(slots, 1.0), w_im(slots, 0.0);
  double omega_max = 0.0, beta_max = 0.0;
  for (std::size_t i = 0; i < m; ++i) {
    omega[i] = modes.s_im[i];
    neg_beta[i] = modes.s_re[i];
    const std::complex<double> w = std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * dt);  // e^{s_i dt}
    w_re[i] = w.real();
    w_im[i] = w.imag();
    omega_max = std::max(omega_max, std::abs(modes.s_im[i]));
    beta_max = std::max(beta_max, std::abs(modes.s_re[i]));
  }
  const bool uniform_beta = std::all_of(modes.s_re.begin(), modes.s_re.end(), [&](double v) { return v == modes.s_re[0]; });

  // Sub-sample table: nearest entry j h (h = dt / L) leaves |r| <= h/2 with omega |r| <= 0.03 and
  // beta |r| <= 1e-3 (the series in modal_kernel.hpp are exact to < 2e-17 there; 0.055 < 0.06 leaves margin).
  const std::size_t entries = std::max<std::size_t>(
      1, static_cast<std::size_t>(std::max(std::ceil(omega_max * dt / 0.055), std::ceil(beta_max * dt / 1.8e-3))));
  const double step = dt / static_cast<double>(entries);
  std::vector<double> table_re((entries + 1) * slots, 0.0), table_im((entries + 1) * slots, 0.0);
  for (std::size_t j = 0; j <= entries; ++j)
    for (std::size_t i = 0; i < m; ++i) {
      const std::complex<double> e =
          std::complex<double>(modes.c_re[i], modes.c_im[i]) *
          std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * (static_cast<double>(j) * step));  // exact
      table_re[j * slots + i] = e.real();
      table_im[j * slots + i] = e.imag();
    }

  // Sensor tiles of 4 (vectorised over sensors), the rest one by one (vectorised over the padded slots).
  std::vector<detail::ModalTile> tiles;
  std::vector<std::size_t> lane_slot;  // slot (mode) index of every lane
  for (std::size_t s0 = 0; s0 < S;) {
    const std::size_t width = S - s0 >= 4 ? 4 : 1;
    detail::ModalTile tile{s0, width, width == 1 ? slots : m, lane_slot.size()};
    for (std::size_t i = 0; i < tile.slots; ++i)
      for (std::size_t s = 0; s < width; ++s) lane_slot.push_back(i);
    tiles.push_back(tile);
    s0 += width;
  }
  const std::size_t lanes = lane_slot.size();

  detail::ModalPlan plan;
  plan.slots = slots;
  plan.sensors = S;
  plan.samples = N;
  plan.start_s = grid.start_s;
  plan.sample_rate_hz = grid.sample_rate_hz;
  plan.dt_s = dt;
  plan.uniform_beta = uniform_beta;
  plan.neg_beta0 = modes.s_re[0];
  plan.table_re = table_re.data();
  plan.table_im = table_im.data();
  plan.step_s = step;
  plan.inv_step = 1.0 / step;
  plan.last_entry = static_cast<double>(entries);
  plan.last_entry_index = static_cast<std::int64_t>(entries);
  plan.omega = omega.data();
  plan.neg_beta = neg_beta.data();
  plan.w_re = w_re.data();
  plan.w_im = w_im.data();
  plan.t_s = sources.t_s.data();
  plan.amplitude = sources.amplitude.data();
  plan.tiles = tiles.size();
  plan.tile = tiles.data();
  plan.output = signal.data.data();

  // Impacts are sorted, so [0, k_first) lie before the grid start and [k_first, k_end) inside it.
  auto sample_of = [&](std::size_t k) { return detail::grid_position(sources.t_s[k], grid).n; };
  auto first_at_or_after = [&](std::size_t lo, SampleIndex n) {  // first k >= lo with sample_of(k) >= n
    std::size_t hi = K;
    while (lo < hi) {
      const std::size_t mid = (lo + hi) / 2;
      if (sample_of(mid) < n) lo = mid + 1; else hi = mid;
    }
    return lo;
  };
  const std::size_t k_first = first_at_or_after(0, 0);
  const std::size_t k_end = first_at_or_after(k_first, static_cast<SampleIndex>(N));

  // State per lane; impacts before the start contribute their ring-down to z[0].
  std::vector<double> z_re(lanes, 0.0), z_im(lanes, 0.0);
  for (std::size_t k = 0; k < k_first; ++k) {
    const double age = grid.start_s - sources.t_s[k];  // t_0 - t_k > 0
    for (std::size_t i = 0; i < m; ++i) {
      const std::complex<double> e = std::complex<double>(modes.c_re[i], modes.c_im[i]) *
                                     std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * age);
      for (const detail::ModalTile& tile : tiles)
        for (std::size_t s = 0; s < tile.width; ++s) {
          const double a = sources.amplitude[k * S + tile.sensor0 + s];
          z_re[tile.lane0 + i * tile.width + s] += a * e.real();
          z_im[tile.lane0 + i * tile.width + s] += a * e.imag();
        }
    }
  }

  // Fixed time blocks (independent of the thread count) and the impacts each one injects.
  constexpr std::size_t kBlockSamples = 2048;
  const std::size_t blocks = (N + kBlockSamples - 1) / kBlockSamples;
  std::vector<std::size_t> block_start(blocks + 1), block_k(blocks + 1);
  for (std::size_t b = 0; b <= blocks; ++b) {
    block_start[b] = std::min(N, b * kBlockSamples);
    block_k[b] = b == 0 ? k_first : b == blocks ? k_end : first_at_or_after(block_k[b - 1], static_cast<SampleIndex>(block_start[b]));
  }
  const bool avx2 = detail::avx2::available();

  // Pass 1: every block from a zero state (block 0 from the earlier impacts' ring-down).
  std::vector<double> end_re(blocks * lanes, 0.0), end_im(blocks * lanes, 0.0);
  std::copy(z_re.begin(), z_re.end(), end_re.begin());
  std::copy(z_im.begin(), z_im.end(), end_im.begin());
  tbb::parallel_for(std::size_t{0}, blocks, [&](std::size_t b) {
    const auto n0 = static_cast<SampleIndex>(block_start[b]), n1 = static_cast<SampleIndex>(block_start[b + 1]);
    double* zr = end_re.data() + b * lanes;
    double* zi = end_im.data() + b * lanes;
    if (avx2) {
      detail::avx2::modal_block(plan, n0, n1, block_k[b], block_k[b + 1], zr, zi);
    } else {
      detail::baseline::modal_block(plan, n0, n1, block_k[b], block_k[b + 1], zr, zi);
    }
  }, tbb::simple_partitioner());

  // Serial scan: carried[b] = true state at the last sample of block b = end[b] + w^{len_b} carried[b-1].
  std::vector<double> carried_re(end_re), carried_im(end_im);
  for (std::size_t b = 1; b < blocks; ++b) {
    const double len = static_cast<double>(block_start[b + 1] - block_start[b]);
    std::vector<std::complex<double>> w_len(m);
    for (std::size_t i = 0; i < m; ++i)
      w_len[i] = std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * (len * dt));  // exact
    for (std::size_t l = 0; l < lanes; ++l) {
      if (lane_slot[l] >= m) continue;  // padding slot: always zero
      const std::complex<double> z = std::complex<double>(end_re[b * lanes + l], end_im[b * lanes + l]) +
                                     w_len[lane_slot[l]] * std::complex<double>(carried_re[(b - 1) * lanes + l], carried_im[(b - 1) * lanes + l]);
      carried_re[b * lanes + l] = z.real();
      carried_im[b * lanes + l] = z.imag();
    }
  }

  // Pass 2: add the ring-down of the state carried into each block b >= 1.
  tbb::parallel_for(std::size_t{1}, std::max<std::size_t>(blocks, 1), [&](std::size_t b) {
    std::vector<double> cr(carried_re.begin() + static_cast<std::ptrdiff_t>((b - 1) * lanes), carried_re.begin() + static_cast<std::ptrdiff_t>(b * lanes));
    std::vector<double> ci(carried_im.begin() + static_cast<std::ptrdiff_t>((b - 1) * lanes), carried_im.begin() + static_cast<std::ptrdiff_t>(b * lanes));
    const auto n0 = static_cast<SampleIndex>(block_start[b]), n1 = static_cast<SampleIndex>(block_start[b + 1]);
    if (avx2) {
      detail::avx2::modal_ringdown(plan, n0, n1, cr.data(), ci.data());
    } else {
      detail::baseline::modal_ringdown(plan, n0, n1, cr.data(), ci.data());
    }
  }, tbb::simple_partitioner());
  return signal;
}

}  // namespace millsound::acoustics
