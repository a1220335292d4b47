#pragma once
// E80 (and, with an estimator that has them, the impact rate and power draw) from a recording (paper section 4
// and its last sentence: the AE signal as a monitor of the flow inside): the recording cut into windows of the
// fit's signal length, each window's features (features.hpp: spectrum and peaks P_1..P_m, band energies, transient
// bursts) taken with exactly the settings the fit was made with (SignalSettings, FeatureSettings), and the fit
// file's estimator (estimators.hpp; Eq. 6 for files that hold none) applied to each window.
#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

#include "millsound/acoustics/signal.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/estimators.hpp"

namespace millsound::study {

/// One window of a recording and its estimate.
struct WindowEstimate {
  double start_s = 0.0, end_s = 0.0;   ///< time of its first sample and one past its last [s]
  std::vector<double> peaks_pa;        ///< the fit's P_i in this window [Pa], in fit.peaks order
  double e80_J = 0.0;                  ///< the estimator's E80 [J] (NaN when the fit file holds no E80 estimator)
  std::vector<Estimate> estimates;     ///< every target the estimator has, E80 first
  bool in_range = true;                ///< every feature within the range the fit was trained on (to 1e-5 relative)
};

/// A recording read with a fit.
struct RecordingEstimate {
  std::string channel;                 ///< the recording's channel that was read
  std::string channel_note;            ///< how it was chosen
  double sample_rate_hz = 0.0;
  std::size_t window_samples = 0;      ///< samples per window (the fit's signal length, or the whole recording)
  std::size_t unused_samples = 0;      ///< samples after the last whole window, not read
  std::string estimator;               ///< the estimators applied (FittedEstimator::label(); eq6 for an old fit file)
  std::vector<WindowEstimate> windows;
  std::vector<Estimate> mean;          ///< per target: mean over the windows, with the estimator's LOO RMSE
  double e80_mean_J = 0.0;             ///< mean of the windows' estimates [J]
  double e80_window_sd_J = 0.0;        ///< their sample standard deviation (0 for one window) [J]
  double loo_rmse_J = 0.0;             ///< the fit's leave-one-out RMSE: the uncertainty of one window's estimate [J]
  std::size_t out_of_range = 0;        ///< windows with a peak outside the training range
};

/// Options of predict_recording.
struct RecordingOptions {
  std::string channel;                 ///< channel name or 0-based index; empty = the fit's sensor (by name, else index)
  double scale_pa_per_unit = 1.0;      ///< the recording's unit in Pa (1: the file is in Pa, as millsound writes it)
};

/// Reads `recording` with `fit`. Throws std::invalid_argument (what is wrong and how to fix it) when the fit
/// records no signal settings, the sample rate differs from the fit's (no resampling: an anti-alias filter would
/// change the amplitudes the fit compares), the recording is shorter than the fit's shortest signal, or the
/// channel cannot be chosen. A recording as long as the fitted signals (samples_min..samples_max) is one window;
/// a longer one is cut into floor(N / samples) windows of the fit's median length.
RecordingEstimate predict_recording(const Eq6Fit& fit, const FittedEstimator& estimator, const acoustics::Signal& recording,
                                    const RecordingOptions& options = {});
/// The same with the fit's own Eq. 6 (eq6_estimator(fit)).
RecordingEstimate predict_recording(const Eq6Fit& fit, const acoustics::Signal& recording, const RecordingOptions& options = {});

/// The estimator applied to a finished condition: its features from its signal.csv when the estimator needs more
/// than the peaks (else from its summary's peaks, as Eq. 6 always did). Throws std::runtime_error naming the
/// condition when a feature is missing.
std::vector<Estimate> predict_condition(const FittedEstimator& estimator, const ConditionResult& condition);

/// estimates.csv: one row per window, `start_s,end_s,e80_J,P<i>_pa...,<other targets>...,in_range`, %.17g, then each
/// target's estimator, `e80_J_estimator,<other target>_estimator...` ("none": the fit file holds no E80 estimator);
/// written atomically.
void write_estimates_csv(const std::filesystem::path& path, const Eq6Fit& fit, const RecordingEstimate& estimate);

/// Draws estimates.csv (E80 per window, its one-second running mean, the fit's uncertainty band) into `png` with
/// plot_predict.py; `loo_rmse_j` is the fit's leave-one-out RMSE as text ("nan" when it has none). Throws
/// std::runtime_error with the script's output when it fails.
void plot_estimates(const std::filesystem::path& python, const std::filesystem::path& script, const std::filesystem::path& csv,
                    const std::filesystem::path& png, const std::string& loo_rmse_j);

}  // namespace millsound::study
