// `response` synthesis: y_s = h * x_s, the impulse response h convolved with the impact train
// x_s by FFTW overlap-add. Sub-sample timing: each impact's offset before its sample is quantised to one of 16
// phases (error <= dt/32), and phase q is convolved with h advanced by q/16 sample through a band-limited
// shift of its spectrum (so a measured h's onset jump rings slightly, as any band-limited interpolation does).
// On-grid impacts use phase 0 = h itself: exact up to FFT rounding (~1e-15 relative).
// Cost per sensor: (N + L) / M segments (M = F - L + 1, F >= 2L), each 1 + (phases present) transforms of size F;
// empty segments skipped.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <numbers>
#include <vector>

#include <tbb/parallel_for.h>

#include "fft_buffer.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "synthesis_detail.hpp"

namespace millsound::acoustics {
namespace {

constexpr detail::SampleIndex kPhases = 16;  // sub-sample phases: timing quantised to dt/32 at worst

// Smallest 2^a 3^b 5^c >= n (sizes FFTW transforms fastest).
std::size_t fast_fft_size(std::size_t n) {
  for (std::size_t size = std::max<std::size_t>(n, 1);; ++size) {
    std::size_t r = size;
    for (std::size_t p : {2u, 3u, 5u})
      while (r % p == 0) r /= p;
    if (r == 1) return size;
  }
}

}  // namespace

Signal synthesise_response(const SourceTerms& sources, std::span<const double> response, const SampleGrid& grid) {
  using detail::SampleIndex;
  Signal signal = detail::empty_signal(sources, grid);
  const std::size_t S = sources.sensors(), K = sources.impacts(), L = response.size();
  const SampleIndex N = static_cast<SampleIndex>(grid.samples);
  if (N == 0 || S == 0 || K == 0 || L == 0) return signal;

  // Train index i = n + (L - 1), so impacts up to L - 1 samples before the start still ring into the grid.
  // Each impact also gets a sub-sample phase q in 0..kPhases-1: it sits u = q / kPhases of a sample before the
  // train sample, and is convolved with h advanced by that fraction (band-limited shift, H e^{i 2 pi f u dt}).
  const SampleIndex offset = static_cast<SampleIndex>(L) - 1;
  const std::size_t train_length = static_cast<std::size_t>(N + offset);
  std::vector<SampleIndex> train_index(K);
  std::vector<std::uint8_t> phase_of(K);
  for (std::size_t k = 0; k < K; ++k) {
    const double p = (sources.t_s[k] - grid.start_s) * grid.sample_rate_hz;
    SampleIndex n = static_cast<SampleIndex>(std::ceil(p - 1e-9));  // first sample at or after t_k (see grid_position)
    SampleIndex q = std::llround(std::max(0.0, static_cast<double>(n) - p) * kPhases);
    if (q == kPhases) {  // a whole sample early: the previous sample with no shift
      q = 0;
      n -= 1;
    }
    phase_of[k] = static_cast<std::uint8_t>(q);
    train_index[k] = (n < -offset || n >= N) ? -1 : n + offset;
  }

  const std::size_t F = fast_fft_size(std::max<std::size_t>(2 * L, 1024));
  const std::size_t M = F - L + 1;  // new train samples per segment
  const std::size_t bins = F / 2 + 1;
  std::vector<std::complex<double>> H(bins * kPhases);  // [q * bins + b], normalised by 1/F (FFTW is unnormalised)
  {
    detail::FftBuffer<double> padded(F);
    std::fill(padded.data(), padded.data() + F, 0.0);
    std::copy(response.begin(), response.end(), padded.data());
    fft_forward(F, padded.data(), H.data());
    for (std::size_t b = 0; b < bins; ++b) H[b] /= static_cast<double>(F);
    for (SampleIndex q = 1; q < kPhases; ++q)
      for (std::size_t b = 0; b < bins; ++b) {
        const double angle = 2.0 * std::numbers::pi * static_cast<double>(b) * static_cast<double>(q) /
                             (static_cast<double>(kPhases) * static_cast<double>(F));  // advance by q/kPhases sample
        H[static_cast<std::size_t>(q) * bins + b] = H[b] * std::polar(1.0, angle);
      }
  }

  tbb::parallel_for(std::size_t{0}, S, [&](std::size_t s) {
    detail::FftBuffer<double> block(F);
    detail::FftBuffer<fftw_complex> X(bins), Y(bins);
    auto* Xc = reinterpret_cast<std::complex<double>*>(X.data());
    auto* Yc = reinterpret_cast<std::complex<double>*>(Y.data());
    std::vector<double> phase_train(static_cast<std::size_t>(kPhases) * M);
    std::vector<std::uint8_t> used(kPhases);
    double* y = signal.channel(s);
    std::size_t k = 0;
    while (k < K && train_index[k] < 0 && sources.t_s[k] < grid.start_s) ++k;  // before the train (sorted)
    for (std::size_t i0 = 0; i0 < train_length; i0 += M) {
      const std::size_t count = std::min(M, train_length - i0);
      std::fill(phase_train.begin(), phase_train.end(), 0.0);
      std::fill(used.begin(), used.end(), 0);
      bool any = false;
      for (; k < K && (train_index[k] < 0 || static_cast<std::size_t>(train_index[k]) < i0 + count); ++k) {
        if (train_index[k] < 0) continue;
        const double a = sources.amplitude[k * S + s];
        if (a == 0.0) continue;
        phase_train[phase_of[k] * M + (static_cast<std::size_t>(train_index[k]) - i0)] += a;
        used[phase_of[k]] = 1;
        any = true;
      }
      if (!any) continue;
      std::fill(Yc, Yc + bins, std::complex<double>(0.0, 0.0));
      for (SampleIndex q = 0; q < kPhases; ++q) {  // fixed phase order
        if (!used[static_cast<std::size_t>(q)]) continue;
        std::fill(block.data(), block.data() + F, 0.0);
        std::copy(phase_train.begin() + static_cast<std::ptrdiff_t>(q * static_cast<SampleIndex>(M)),
                  phase_train.begin() + static_cast<std::ptrdiff_t>(q * static_cast<SampleIndex>(M) + static_cast<SampleIndex>(count)),
                  block.data());
        fft_forward(F, block.data(), Xc);
        const std::complex<double>* Hq = H.data() + static_cast<std::size_t>(q) * bins;
        for (std::size_t b = 0; b < bins; ++b) Yc[b] += Xc[b] * Hq[b];
      }
      fft_inverse(F, Yc, block.data());
      // block[j] is the output at train index i0 + j, i.e. signal sample i0 + j - offset
      for (std::size_t j = 0; j < F; ++j) {
        const SampleIndex n = static_cast<SampleIndex>(i0 + j) - offset;
        if (n < 0) continue;
        if (n >= N) break;
        y[n] += block[j];
      }
    }
  });
  return signal;
}

}  // namespace millsound::acoustics
