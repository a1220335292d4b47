#pragma once
// Single-sided amplitude spectra (FFTW, plans made once and cached) and peak extraction P_1..P_m.
// Normalisation: A_k = 2 |X_k| / sum_n w_n for 0 < k < N/2 (|X_k| / sum w for k = 0 and the Nyquist bin),
// X_k = sum_n w_n x_n e^{-2 pi i k n / N}: a sinusoid of amplitude A [Pa] on a bin reads A with either window.
// Welch (K > 1 segments of length L = floor(2N / (K + 1)), 50% overlap): A_k = sqrt(mean over segments of
// A_k,seg^2), so a stationary sinusoid still reads A.
#include <complex>
#include <cstddef>
#include <filesystem>
#include <span>
#include <string>
#include <vector>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/signal.hpp"

namespace millsound::acoustics {

/// Amplitude spectrum of every channel, bins k = 0..N/2 at f_k = k df.
struct Spectrum {
  double df_hz = 0.0;                  // bin spacing = sample_rate / segment length [Hz]
  std::size_t bins = 0;                // N/2 + 1
  std::vector<std::string> channels;
  std::vector<double> amplitude;       // channel-major [c * bins + k] [Pa]

  double frequency_hz(std::size_t k) const { return static_cast<double>(k) * df_hz; }
  const double* channel(std::size_t c) const { return amplitude.data() + c * bins; }
};

/// Amplitude spectrum with the options' window and Welch segments.
Spectrum amplitude_spectrum(const Signal& signal, const SpectrumOptions& options);

/// One spectral peak.
struct Peak {
  double f_hz = 0.0;
  double amplitude_pa = 0.0;
};

/// Peaks of one channel: P_i per mode (max within f_i +- band) and the global top-k local maxima.
struct ChannelPeaks {
  std::string sensor;
  std::vector<Peak> modes;  // P_1..P_m in mode order
  std::vector<Peak> top;    // descending amplitude
};

/// The bins [first, last] of a mode's peak band f_hz +- band_hz on a spectrum of `bins` bins spaced df_hz apart
/// (the nearest bin when the band holds none): where find_peaks looks for P_i.
struct BinRange {
  std::size_t first = 0, last = 0;
};
BinRange peak_band_bins(double f_hz, double band_hz, double df_hz, std::size_t bins);

/// P_1..P_m and top-k per channel.
std::vector<ChannelPeaks> find_peaks(const Spectrum& spectrum, std::span<const Mode> modes,
                                     const SpectrumOptions& options);

/// Forward real FFT of size n with a cached FFTW plan: out[0..n/2] = sum_j in[j] e^{-2 pi i k j / n}.
/// Thread-safe: plans are created once per size under a mutex (FFTW planning is not thread-safe) and
/// executed with the new-array interface.
void fft_forward(std::size_t n, const double* in, std::complex<double>* out);
/// Inverse (unnormalised) of fft_forward: out[j] = sum_k X_k e^{+2 pi i k j / n} for a Hermitian X.
/// `in` is overwritten (FFTW c2r destroys its input).
void fft_inverse(std::size_t n, std::complex<double>* in, double* out);
/// Number of plans in the cache (for tests).
std::size_t fft_plan_count();
/// Imports FFTW wisdom from a file (returns false if unreadable); plans made afterwards use it.
bool load_fftw_wisdom(const std::filesystem::path& path);
/// Exports the accumulated FFTW wisdom (atomic write).
void save_fftw_wisdom(const std::filesystem::path& path);

}  // namespace millsound::acoustics
