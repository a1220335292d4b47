#pragma once
// What one window of a sensor's signal tells about the flow, from the signal alone (issue 17 pt 2): the paper's
// six spectral peaks P_1..P_m (Fig. 4b, measured as the sweep measured them), the mean square in each mode's band
// and over the whole band, and the impacts themselves — every impact starts its ring-down with a jump (Eq. 2's
// phase phi_i makes u_i(0) != 0), whose broadband transient lies above every mode: counted as bursts, and read as
// shot noise (Campbell's theorem: for pulses a_k h(t - t_k) at rate lambda the excess kurtosis is
// (E[a^4] / E[a^2]^2) / (lambda tau_h), tau_h = (int h^2)^2 / int h^4; so lambda_eff = 1 / (tau_h kurtosis_excess)
// is the rate of the impacts the sensor effectively hears, the near ones weighted most). `millsound report`
// computes them for every condition from its signal.csv and `millsound predict` for every window of a recording,
// through this one function.
#include <cstddef>
#include <string>
#include <vector>

#include "millsound/acoustics/config.hpp"
#include "millsound/study/analysis.hpp"

namespace millsound::study {

/// How the transient features are measured (recorded in a fit file with the SignalSettings).
struct FeatureSettings {
  double transient_cut_hz = 0.0;      ///< the transient band starts here [Hz]: above every mode's peak band
  double transient_taper_hz = 1e4;    ///< its raised-cosine edge: full gain from cut + taper [Hz] (shorter pulses than a brick wall)
  double transient_pulse_s = 0.0;     ///< tau_h of one impact's pulse in the transient band [s] (Campbell's rate)
  double burst_threshold_rms = 4.0;   ///< a burst: the transient signal's Hilbert envelope rising above this many of its RMS
  double burst_dead_time_s = 2e-4;    ///< rises closer than this to the last one belong to the same burst [s] (a pulse's sidelobes)
};

/// The transient band's lower edge for these settings: the highest mode's frequency plus two peak bands.
double transient_cut_hz(const SignalSettings& signal);
/// tau_h = (sum h^2 dt)^2 / (sum h^4 dt) of the modes' impulse response (Eq. 2, acoustics::modal_impulse_response)
/// through the transient band's filter (cut_hz, taper_hz), over 0.5 s at the sample rate [s].
double transient_pulse_s(const std::vector<acoustics::Mode>& modes, double sample_rate_hz, double cut_hz, double taper_hz);
/// The settings of a sweep's conditions: cut from the signal settings, pulse from the scene's modes.
FeatureSettings feature_settings(const SignalSettings& signal, const std::vector<acoustics::Mode>& modes);

/// The features of one window of one channel (all in Pa, Pa^2, 1/s or dimensionless as named).
struct SignalFeatures {
  std::vector<double> peaks_pa;         ///< P_1..P_m: max amplitude within f_i +- band (the sweep's spectrum settings)
  std::vector<double> band_ms_pa2;      ///< mean square of the signal within f_i +- band, by Parseval [Pa^2]
  double broadband_ms_pa2 = 0.0;        ///< mean square of the whole signal, RMS^2 [Pa^2]
  double transient_ms_pa2 = 0.0;        ///< mean square above transient_cut_hz [Pa^2]
  double crest_factor = 0.0;            ///< max |x| / RMS
  double envelope_kurtosis = 0.0;       ///< kurtosis E[e^4] / E[e^2]^2 of the Hilbert envelope e = |x + i H x|
  double transient_kurtosis = 0.0;      ///< kurtosis E[y^4] / E[y^2]^2 of the transient signal y
  double burst_rate_per_s = 0.0;        ///< bursts of the transient signal's envelope per second
  double shot_rate_per_s = 0.0;         ///< Campbell's rate 1 / (tau_h (kurtosis - 3)) [1/s]; 0 when kurtosis <= 3
                                        ///< or the transient band holds only rounding (then bursts are 0 too)
};

/// Features of samples x[0..n) at the settings' sample rate. Throws std::invalid_argument when n is too short
/// for a spectrum (< 16 samples) or a sample is not finite.
SignalFeatures signal_features(const double* x, std::size_t n, const SignalSettings& signal, const FeatureSettings& settings);

/// Campbell's shot-noise rate from a kurtosis (the formula of the header) [1/s]; 0 when kurtosis <= 3.
double shot_noise_rate(double kurtosis, double pulse_s);

/// Rising crossings of |envelope| above `threshold`, a crossing within `dead_samples` of the previous one not counted.
std::size_t count_bursts(const std::vector<double>& envelope, double threshold, std::size_t dead_samples);

/// A condition's features: from its signal.csv when the condition records its signal settings and the file holds
/// the fit sensor's channel; otherwise only the peaks, from its summary (`note` says why).
struct ConditionFeatures {
  SignalFeatures features;
  bool from_signal = false;
  std::string note;
};
ConditionFeatures condition_features(const ConditionResult& condition, std::size_t sensor, const FeatureSettings& settings);

}  // namespace millsound::study
