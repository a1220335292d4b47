// `response` synthesis: y_s = h * x_s, the impulse response h convolved with the impact train
// x_s[n] = sum_k a_ks [n = round((t_k - t_0) fs)] by FFTW overlap-add. Impact times are rounded to the nearest
// sample (timing error <= dt/2); for on-grid impacts the result is exact up to FFT rounding (~1e-15 relative).
// Cost per sensor: (N + L) / M transforms of size F >= 2L (M = F - L + 1 new samples each), empty segments skipped.
#include <algorithm>
#include <cmath>
#include <complex>
#include <vector>

#include <tbb/parallel_for.h>

#include "fft_buffer.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "synthesis_detail.hpp"

namespace millsound::acoustics {
namespace {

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

  // Train index q = n + (L - 1), so impacts up to L - 1 samples before the start still ring into the grid.
  const SampleIndex offset = static_cast<SampleIndex>(L) - 1;
  const std::size_t train_length = static_cast<std::size_t>(N + offset);
  std::vector<SampleIndex> train_index(K);
  for (std::size_t k = 0; k < K; ++k) {
    const SampleIndex n = static_cast<SampleIndex>(std::llround((sources.t_s[k] - grid.start_s) * grid.sample_rate_hz));
    train_index[k] = (n < -offset || n >= N) ? -1 : n + offset;
  }

  const std::size_t F = fast_fft_size(std::max<std::size_t>(2 * L, 1024));
  const std::size_t M = F - L + 1;  // new train samples per segment
  const std::size_t bins = F / 2 + 1;
  std::vector<std::complex<double>> H(bins);
  {
    detail::FftBuffer<double> padded(F);
    std::fill(padded.data(), padded.data() + F, 0.0);
    std::copy(response.begin(), response.end(), padded.data());
    fft_forward(F, padded.data(), H.data());
    for (auto& h : H) h /= static_cast<double>(F);  // FFTW's inverse is unnormalised
  }

  tbb::parallel_for(std::size_t{0}, S, [&](std::size_t s) {
    std::vector<double> train(train_length, 0.0);
    for (std::size_t k = 0; k < K; ++k)
      if (train_index[k] >= 0) train[static_cast<std::size_t>(train_index[k])] += sources.amplitude[k * S + s];
    detail::FftBuffer<double> block(F);
    detail::FftBuffer<fftw_complex> X(bins);
    auto* Xc = reinterpret_cast<std::complex<double>*>(X.data());
    double* y = signal.channel(s);
    for (std::size_t q0 = 0; q0 < train_length; q0 += M) {
      const std::size_t count = std::min(M, train_length - q0);
      if (std::all_of(train.begin() + static_cast<std::ptrdiff_t>(q0), train.begin() + static_cast<std::ptrdiff_t>(q0 + count),
                      [](double v) { return v == 0.0; }))
        continue;
      std::fill(block.data(), block.data() + F, 0.0);
      std::copy(train.begin() + static_cast<std::ptrdiff_t>(q0), train.begin() + static_cast<std::ptrdiff_t>(q0 + count), block.data());
      fft_forward(F, block.data(), Xc);
      for (std::size_t k = 0; k < bins; ++k) Xc[k] *= H[k];
      fft_inverse(F, Xc, block.data());
      // block[j] is the output at train index q0 + j, i.e. signal sample q0 + j - offset
      for (std::size_t j = 0; j < F; ++j) {
        const SampleIndex n = static_cast<SampleIndex>(q0 + j) - offset;
        if (n < 0) continue;
        if (n >= N) break;
        y[n] += block[j];
      }
    }
  });
  return signal;
}

}  // namespace millsound::acoustics
