// Signal features of one window (features.hpp): peaks, band mean squares (Parseval), the transient band's bursts
// and Campbell's shot-noise rate, envelope statistics.
#include "millsound/study/features.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/signal_io.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::study {
namespace {

constexpr std::size_t kMinSamples = 16;
constexpr double kPulseRecordS = 0.5;
constexpr double kTransientFloor = 1e-12;  // transient mean square below this fraction of the whole: rounding only  // impulse response length for tau_h: e^{-57 * 0.5} ~ 4e-13, nothing left

using Complex = std::complex<double>;

// Single-sided power weight of bin k of an n-point real FFT: 2 except DC and (even n) Nyquist.
double side_weight(std::size_t k, std::size_t n) { return (k == 0 || (n % 2 == 0 && k == n / 2)) ? 1.0 : 2.0; }

// The transient band's filter: 0 below cut_hz, a raised-cosine edge taper_hz wide, 1 above (a brick wall would make
// each impact's pulse ring for tens of samples, and one burst cross a threshold several times).
double transient_gain(double f_hz, double cut_hz, double taper_hz) {
  if (f_hz < cut_hz) return 0.0;
  if (f_hz >= cut_hz + taper_hz) return 1.0;
  return 0.5 - 0.5 * std::cos(std::numbers::pi * (f_hz - cut_hz) / taper_hz);
}

std::vector<double> inverse(std::vector<Complex> spectrum, std::size_t n) {
  std::vector<double> y(n);
  acoustics::fft_inverse(n, spectrum.data(), y.data());  // unnormalised, destroys its input (a copy here)
  for (double& v : y) v /= static_cast<double>(n);
  return y;
}

// The spectrum of the transient band of x, from x's transform.
std::vector<Complex> transient_spectrum(const std::vector<Complex>& x_hat, double df_hz, double cut_hz, double taper_hz) {
  std::vector<Complex> y_hat(x_hat.size());
  for (std::size_t k = 0; k < x_hat.size(); ++k) y_hat[k] = transient_gain(static_cast<double>(k) * df_hz, cut_hz, taper_hz) * x_hat[k];
  return y_hat;
}

// Squared Hilbert envelope x^2 + (H x)^2 of the signal x whose transform is x_hat (H: -i sign(f)).
std::vector<double> envelope_squared(const std::vector<double>& x, const std::vector<Complex>& x_hat, std::size_t n) {
  std::vector<Complex> h_hat(x_hat.size());
  for (std::size_t k = 1; k < x_hat.size(); ++k)
    if (!(n % 2 == 0 && k == n / 2)) h_hat[k] = Complex(0.0, -1.0) * x_hat[k];
  std::vector<double> e2 = inverse(std::move(h_hat), n);
  for (std::size_t k = 0; k < n; ++k) e2[k] = x[k] * x[k] + e2[k] * e2[k];
  return e2;
}

std::vector<Complex> transform(const double* x, std::size_t n) {
  std::vector<double> in(x, x + n);
  std::vector<Complex> out(n / 2 + 1);
  acoustics::fft_forward(n, in.data(), out.data());
  return out;
}

double mean_square(const std::vector<double>& y) {
  double s = 0.0;
  for (double v : y) s += v * v;
  return y.empty() ? 0.0 : s / static_cast<double>(y.size());
}

// E[y^4] / E[y^2]^2; 0 for a silent signal.
double kurtosis(const std::vector<double>& y) {
  double s2 = 0.0, s4 = 0.0;
  for (double v : y) s2 += v * v, s4 += v * v * v * v;
  if (!(s2 > 0.0)) return 0.0;
  const double n = static_cast<double>(y.size());
  return (s4 / n) / ((s2 / n) * (s2 / n));
}

}  // namespace

double transient_cut_hz(const SignalSettings& signal) {
  double f_max = 0.0;
  for (double f : signal.mode_frequencies_hz) f_max = std::max(f_max, f);
  return f_max + 2.0 * signal.spectrum.peak_band_hz;
}

double transient_pulse_s(const std::vector<acoustics::Mode>& modes, double sample_rate_hz, double cut_hz, double taper_hz) {
  const auto n = static_cast<std::size_t>(std::llround(kPulseRecordS * sample_rate_hz));
  const std::vector<double> h = acoustics::modal_impulse_response(modes, sample_rate_hz, n);
  const std::vector<double> y = inverse(transient_spectrum(transform(h.data(), n), sample_rate_hz / static_cast<double>(n), cut_hz, taper_hz), n);
  const double dt = 1.0 / sample_rate_hz;
  double s2 = 0.0, s4 = 0.0;
  for (double v : y) s2 += v * v * dt, s4 += v * v * v * v * dt;
  if (!(s4 > 0.0))
    throw std::invalid_argument("the modes' impulse response has no content above " + acoustics::number_text(cut_hz, 6) +
                                " Hz (every mode starts at zero: phase 0 or pi); the transient features need an impact's onset jump");
  return s2 * s2 / s4;
}

FeatureSettings feature_settings(const SignalSettings& signal, const std::vector<acoustics::Mode>& modes) {
  FeatureSettings f;
  f.transient_cut_hz = transient_cut_hz(signal);
  f.transient_pulse_s = transient_pulse_s(modes, signal.sample_rate_hz, f.transient_cut_hz, f.transient_taper_hz);
  return f;
}

double shot_noise_rate(double kurtosis, double pulse_s) {
  // Campbell: excess kurtosis = (E[a^4]/E[a^2]^2) / (lambda tau_h); equal pulses give lambda = 1 / (tau_h (k - 3))
  return kurtosis > 3.0 && pulse_s > 0.0 ? 1.0 / (pulse_s * (kurtosis - 3.0)) : 0.0;
}

std::size_t count_bursts(const std::vector<double>& envelope, double threshold, std::size_t dead_samples) {
  std::size_t count = 0, last = 0;
  bool above = false, any = false;
  for (std::size_t k = 0; k < envelope.size(); ++k) {
    const bool now = std::abs(envelope[k]) > threshold;
    if (now && !above && (!any || k - last > dead_samples)) ++count, last = k, any = true;
    else if (now && !above) last = k;  // a re-crossing within the dead time extends the burst
    above = now;
  }
  return count;
}

SignalFeatures signal_features(const double* x, std::size_t n, const SignalSettings& st, const FeatureSettings& fs) {
  if (n < kMinSamples)
    throw std::invalid_argument("a window of " + std::to_string(n) + " samples is too short for its features (need " +
                                std::to_string(kMinSamples) + " or more)");
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(x[k])) throw std::invalid_argument("sample " + std::to_string(k) + " of the window is not finite");
  SignalFeatures out;
  // the peaks exactly as the sweep measured them (window, Welch segments, band)
  acoustics::Signal win;
  win.sample_rate_hz = st.sample_rate_hz;
  win.samples = n;
  win.channels = {"x"};
  win.data.assign(x, x + n);
  std::vector<acoustics::Mode> modes(st.mode_frequencies_hz.size());
  for (std::size_t m = 0; m < modes.size(); ++m) modes[m].f_hz = st.mode_frequencies_hz[m];
  const std::vector<acoustics::ChannelPeaks> peaks = acoustics::find_peaks(acoustics::amplitude_spectrum(win, st.spectrum), modes, st.spectrum);
  for (const acoustics::Peak& p : peaks.front().modes) out.peaks_pa.push_back(p.amplitude_pa);

  // the whole window, rectangular: mean square per band by Parseval, sum_n x^2 / n = sum_k w_k |X_k|^2 / n^2
  const std::vector<Complex> x_hat = transform(x, n);
  const double df = st.sample_rate_hz / static_cast<double>(n), n2 = static_cast<double>(n) * static_cast<double>(n);
  for (const acoustics::Mode& m : modes) {
    const acoustics::BinRange b = acoustics::peak_band_bins(m.f_hz, st.spectrum.peak_band_hz, df, x_hat.size());
    double ms = 0.0;
    for (std::size_t k = b.first; k <= b.last; ++k) ms += side_weight(k, n) * std::norm(x_hat[k]) / n2;
    out.band_ms_pa2.push_back(ms);
  }
  out.broadband_ms_pa2 = mean_square(win.data);
  double peak = 0.0;
  for (double v : win.data) peak = std::max(peak, std::abs(v));
  out.crest_factor = out.broadband_ms_pa2 > 0.0 ? peak / std::sqrt(out.broadband_ms_pa2) : 0.0;

  // Hilbert envelope of the whole signal
  double e2 = 0.0, e4 = 0.0;
  for (double v : envelope_squared(win.data, x_hat, n)) e2 += v, e4 += v * v;
  const double nn = static_cast<double>(n);
  out.envelope_kurtosis = e2 > 0.0 ? (e4 / nn) / ((e2 / nn) * (e2 / nn)) : 0.0;

  // the transient band: bursts of its envelope and Campbell's rate. A band holding only rounding (below 1e-12 of the
  // whole signal's mean square; an impact's jump puts ~1e-4 there) has neither.
  const std::vector<Complex> y_hat = transient_spectrum(x_hat, df, fs.transient_cut_hz, fs.transient_taper_hz);
  const std::vector<double> y = inverse(y_hat, n);
  out.transient_ms_pa2 = mean_square(y);
  if (!(out.transient_ms_pa2 > kTransientFloor * out.broadband_ms_pa2)) return out;
  out.transient_kurtosis = kurtosis(y);
  std::vector<double> envelope = envelope_squared(y, y_hat, n);
  for (double& v : envelope) v = std::sqrt(v);
  const double window_s = nn / st.sample_rate_hz;
  const auto dead = static_cast<std::size_t>(std::llround(fs.burst_dead_time_s * st.sample_rate_hz));
  out.burst_rate_per_s = static_cast<double>(count_bursts(envelope, fs.burst_threshold_rms * std::sqrt(out.transient_ms_pa2), dead)) / window_s;
  out.shot_rate_per_s = shot_noise_rate(out.transient_kurtosis, fs.transient_pulse_s);
  return out;
}

ConditionFeatures condition_features(const ConditionResult& c, std::size_t sensor, const FeatureSettings& settings) {
  ConditionFeatures cf;
  if (sensor < c.peaks.size())
    for (const acoustics::Peak& p : c.peaks[sensor]) cf.features.peaks_pa.push_back(p.amplitude_pa);
  if (!c.signal) {
    cf.note = c.signal_note;
    return cf;
  }
  const std::filesystem::path file = c.dir / "signal.csv";
  if (!std::filesystem::is_regular_file(file)) {
    cf.note = c.name + ": no signal.csv (output of the AE signal off?)";
    return cf;
  }
  acoustics::Signal s;
  try {
    s = acoustics::read_signal(file);
  } catch (const std::exception& e) {
    cf.note = e.what();
    return cf;
  }
  const std::string name = sensor < c.sensors.size() ? c.sensors[sensor] : std::string();
  const auto it = std::find(s.channels.begin(), s.channels.end(), name);
  if (it == s.channels.end()) {
    cf.note = file.string() + ": no channel '" + name + "' (the fit sensor)";
    return cf;
  }
  if (s.samples != c.signal->samples) {
    cf.note = file.string() + ": " + std::to_string(s.samples) + " samples, its summary says " + std::to_string(c.signal->samples);
    return cf;
  }
  cf.features = signal_features(s.channel(static_cast<std::size_t>(it - s.channels.begin())), s.samples, *c.signal, settings);
  cf.from_signal = true;
  return cf;
}

}  // namespace millsound::study
