// FFTW plan cache, single-sided amplitude spectra (rect / Hann, Welch) and peaks P_1..P_m.
#include "millsound/acoustics/spectrum.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <memory>
#include <mutex>
#include <numbers>
#include <stdexcept>

#include <fftw3.h>
#include <tbb/parallel_for.h>

#include "fft_buffer.hpp"
#include "millsound/acoustics/atomic_file.hpp"

namespace millsound::acoustics {
namespace {

// One forward (r2c) and one inverse (c2r) plan per size, made on aligned scratch arrays. FFTW's planner is not
// thread-safe, so creation (and wisdom I/O) is serialised; execution via the new-array interface is.
struct PlanPair {
  fftw_plan forward = nullptr;
  fftw_plan inverse = nullptr;
};

std::mutex& planner_mutex() {
  static std::mutex mutex;
  return mutex;
}

// The cache owns its plans: FFTW never frees a plan by itself, so the destructor (run at exit) destroys them.
// The constructor touches planner_mutex() first, so the mutex is constructed earlier and destroyed later than the
// cache (statics are destroyed in reverse order of construction) and the destructor can hold it.
struct PlanCache {
  std::map<std::size_t, PlanPair> plans;
  PlanCache() { planner_mutex(); }
  PlanCache(const PlanCache&) = delete;
  PlanCache& operator=(const PlanCache&) = delete;
  ~PlanCache() {
    std::lock_guard<std::mutex> lock(planner_mutex());
    for (auto& [n, pair] : plans) destroy(pair);
    plans.clear();
  }
  static void destroy(PlanPair& pair) {
    if (pair.forward != nullptr) fftw_destroy_plan(pair.forward);
    if (pair.inverse != nullptr) fftw_destroy_plan(pair.inverse);
    pair = PlanPair{};
  }
};

// Plans live until exit; call only with planner_mutex() held.
std::map<std::size_t, PlanPair>& plan_cache() {
  static PlanCache cache;
  return cache.plans;
}

const PlanPair& plans_for(std::size_t n) {
  std::lock_guard<std::mutex> lock(planner_mutex());
  auto& cache = plan_cache();
  auto found = cache.find(n);
  if (found != cache.end()) return found->second;
  detail::FftBuffer<double> real(n);
  detail::FftBuffer<fftw_complex> spectrum(n / 2 + 1);
  PlanPair pair;
  const int size = static_cast<int>(n);
  pair.forward = fftw_plan_dft_r2c_1d(size, real.data(), spectrum.data(), FFTW_ESTIMATE);
  pair.inverse = fftw_plan_dft_c2r_1d(size, spectrum.data(), real.data(), FFTW_ESTIMATE);
  if (pair.forward == nullptr || pair.inverse == nullptr) {
    PlanCache::destroy(pair);  // the one that was made, if any
    throw std::runtime_error("FFTW could not plan a transform of size " + std::to_string(n));
  }
  try {
    return cache.emplace(n, pair).first->second;
  } catch (...) {
    PlanCache::destroy(pair);
    throw;
  }
}

bool aligned(const void* p) { return fftw_alignment_of(static_cast<double*>(const_cast<void*>(p))) == 0; }

}  // namespace

void fft_forward(std::size_t n, const double* in, std::complex<double>* out) {
  if (n == 0 || n > static_cast<std::size_t>(INT32_MAX)) throw std::invalid_argument("fft_forward: size " + std::to_string(n) + " out of range");
  const PlanPair& plans = plans_for(n);
  if (aligned(in) && aligned(out)) {
    fftw_execute_dft_r2c(plans.forward, const_cast<double*>(in), reinterpret_cast<fftw_complex*>(out));
    return;
  }
  detail::FftBuffer<double> a(n);
  detail::FftBuffer<fftw_complex> b(n / 2 + 1);
  std::copy(in, in + n, a.data());
  fftw_execute_dft_r2c(plans.forward, a.data(), b.data());
  std::copy(reinterpret_cast<std::complex<double>*>(b.data()), reinterpret_cast<std::complex<double>*>(b.data()) + n / 2 + 1, out);
}

void fft_inverse(std::size_t n, std::complex<double>* in, double* out) {
  if (n == 0 || n > static_cast<std::size_t>(INT32_MAX)) throw std::invalid_argument("fft_inverse: size " + std::to_string(n) + " out of range");
  const PlanPair& plans = plans_for(n);
  if (aligned(in) && aligned(out)) {
    fftw_execute_dft_c2r(plans.inverse, reinterpret_cast<fftw_complex*>(in), out);
    return;
  }
  detail::FftBuffer<fftw_complex> a(n / 2 + 1);
  detail::FftBuffer<double> b(n);
  std::copy(in, in + n / 2 + 1, reinterpret_cast<std::complex<double>*>(a.data()));
  fftw_execute_dft_c2r(plans.inverse, a.data(), b.data());
  std::copy(b.data(), b.data() + n, out);
}

std::size_t fft_plan_count() {
  std::lock_guard<std::mutex> lock(planner_mutex());
  return plan_cache().size();
}

bool load_fftw_wisdom(const std::filesystem::path& path) {
  std::lock_guard<std::mutex> lock(planner_mutex());
  return fftw_import_wisdom_from_filename(path.c_str()) != 0;
}

void save_fftw_wisdom(const std::filesystem::path& path) {
  std::lock_guard<std::mutex> lock(planner_mutex());
  char* text = fftw_export_wisdom_to_string();
  if (text == nullptr) throw std::runtime_error("FFTW could not export its wisdom");
  const std::string wisdom(text);
  fftw_free(text);
  write_text_atomically(path, wisdom);
}

Spectrum amplitude_spectrum(const Signal& signal, const SpectrumOptions& options) {
  const std::size_t N = signal.samples, C = signal.channels.size();
  if (N < 2) throw std::invalid_argument("amplitude_spectrum: the signal has " + std::to_string(N) + " samples; need at least 2 (lengthen end_s)");
  const std::size_t K = static_cast<std::size_t>(std::max(1, options.welch_segments));
  // Welch: K segments of length Ls, hop Ls/2 (50% overlap) covering (K + 1) Ls / 2 <= N samples.
  const std::size_t Ls = K == 1 ? N : (2 * N) / (K + 1);
  if (Ls < 2) throw std::invalid_argument("spectrum.welch_segments = " + std::to_string(K) + " leaves segments shorter than 2 samples: use fewer segments");
  const std::size_t hop = K == 1 ? 0 : Ls / 2;
  std::vector<double> window(Ls, 1.0);
  if (options.window == SpectrumWindow::hann)  // periodic Hann: sum w = Ls/2 exactly
    for (std::size_t n = 0; n < Ls; ++n) window[n] = 0.5 * (1.0 - std::cos(2.0 * std::numbers::pi * static_cast<double>(n) / static_cast<double>(Ls)));
  double window_sum = 0.0;
  for (double w : window) window_sum += w;

  Spectrum spectrum;
  spectrum.bins = Ls / 2 + 1;
  spectrum.df_hz = signal.sample_rate_hz / static_cast<double>(Ls);
  spectrum.channels = signal.channels;
  spectrum.amplitude.assign(C * spectrum.bins, 0.0);
  plans_for(Ls);  // plan once before the parallel section
  tbb::parallel_for(std::size_t{0}, C, [&](std::size_t c) {
    detail::FftBuffer<double> segment(Ls);
    detail::FftBuffer<fftw_complex> transform(spectrum.bins);
    std::vector<double> power(spectrum.bins, 0.0);
    for (std::size_t q = 0; q < K; ++q) {
      const double* x = signal.channel(c) + q * hop;
      for (std::size_t n = 0; n < Ls; ++n) segment[n] = x[n] * window[n];
      fft_forward(Ls, segment.data(), reinterpret_cast<std::complex<double>*>(transform.data()));
      for (std::size_t k = 0; k < spectrum.bins; ++k) {
        // single-sided: 2|X_k|/sum w, except DC and (even Ls) Nyquist which have no mirror image
        const double scale = (k == 0 || (Ls % 2 == 0 && k == Ls / 2)) ? 1.0 / window_sum : 2.0 / window_sum;
        const double a = std::hypot(transform[k][0], transform[k][1]) * scale;
        power[k] += a * a;
      }
    }
    double* out = spectrum.amplitude.data() + c * spectrum.bins;
    for (std::size_t k = 0; k < spectrum.bins; ++k) out[k] = std::sqrt(power[k] / static_cast<double>(K));
  });
  return spectrum;
}

BinRange peak_band_bins(double f_hz, double band_hz, double df_hz, std::size_t bins) {
  // bins within f +- band; if the band holds no bin, the nearest bin
  const double lo_f = f_hz - band_hz, hi_f = f_hz + band_hz;
  std::size_t lo = static_cast<std::size_t>(std::max(0.0, std::ceil(lo_f / df_hz)));
  std::size_t hi = static_cast<std::size_t>(std::max(0.0, std::floor(hi_f / df_hz)));
  hi = std::min(hi, bins - 1);
  if (lo > hi) lo = hi = std::min(bins - 1, static_cast<std::size_t>(std::llround(f_hz / df_hz)));
  return {lo, hi};
}

std::vector<ChannelPeaks> find_peaks(const Spectrum& spectrum, std::span<const Mode> modes, const SpectrumOptions& options) {
  std::vector<ChannelPeaks> result;
  const std::size_t B = spectrum.bins;
  for (std::size_t c = 0; c < spectrum.channels.size(); ++c) {
    const double* a = spectrum.channel(c);
    ChannelPeaks peaks;
    peaks.sensor = spectrum.channels[c];
    for (const Mode& mode : modes) {
      const BinRange band = peak_band_bins(mode.f_hz, options.peak_band_hz, spectrum.df_hz, B);
      std::size_t best = band.first;
      for (std::size_t k = band.first; k <= band.last; ++k)
        if (a[k] > a[best]) best = k;
      peaks.modes.push_back({spectrum.frequency_hz(best), a[best]});
    }
    std::vector<std::size_t> maxima;
    for (std::size_t k = 1; k + 1 < B; ++k)
      if (a[k] > a[k - 1] && a[k] >= a[k + 1]) maxima.push_back(k);
    std::stable_sort(maxima.begin(), maxima.end(), [&](std::size_t x, std::size_t y) { return a[x] > a[y]; });
    const std::size_t top = std::min(maxima.size(), static_cast<std::size_t>(std::max(0, options.top_k)));
    for (std::size_t q = 0; q < top; ++q) peaks.top.push_back({spectrum.frequency_hz(maxima[q]), a[maxima[q]]});
    result.push_back(std::move(peaks));
  }
  return result;
}

}  // namespace millsound::acoustics
