// Calibration of the AE model from a measured single-impact recording (paper section 2.2): fit
//   y(t) = sum_{i=1..m} A_i e^{-beta_i (t - t0)} sin(2 pi f_i (t - t0) + phi_i),   t >= t0    (Eqs. 2-3)
// to the samples. The initial estimate comes from the matrix-pencil method (Hua & Sarkar 1990: Hankel
// matrix, Eigen SVD, 2m dominant singular vectors, eigenvalues of the shifted pencil = the 2m poles
// z = e^{(-beta + i 2 pi f)/fs}, the positive-frequency member of each conjugate pair kept), refined by
// Levenberg-Marquardt on all parameters with an analytic Jacobian. The result is a Table-1-like list of
// Modes that a scene file accepts (`[[acoustics.modes]]`).
#pragma once

#include <cstddef>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/config.hpp"

namespace millsound::acoustics {

/// Whether the modes share one temporal attenuation beta (the paper's choice, beta = 57 1/s) or each has its own.
enum class BetaModel { shared, per_mode };

/// What to fit and how.
struct CalibrationOptions {
  std::size_t modes = 6;               ///< m, number of damped sinusoids (paper: 6)
  BetaModel beta = BetaModel::shared;  ///< one beta for all modes (paper) or one per mode
  /// Impact time t0 [s] measured from sample 0 (phases and amplitudes refer to it); nullopt = detected onset.
  std::optional<double> t0_s;
  /// Onset detection: first sample with |y| >= onset_fraction * max|y|, then back to the end of the quiet
  /// pre-trigger stretch (see calibrate()).
  double onset_fraction = 0.1;
  std::optional<double> duration_s;     ///< fitted window length after t0 [s]; nullopt = to the end of the data
  std::size_t max_iterations = 200;     ///< Levenberg-Marquardt iteration cap
  double tolerance = 1e-10;             ///< LM stops when an accepted step lowers the cost by less than this (relative)
  /// Samples (from t0) the matrix pencil sees; its SVD costs O(N^3), and a few ms of ringing pin the poles
  /// well enough for LM, which then uses the whole window.
  std::size_t pencil_samples = 400;
  std::size_t channel = 0;              ///< channel of a multi-channel recording to fit (0-based)
  double scale_pa = 1.0;                ///< Pa per recording unit (integer-PCM WAV reads as +-1 full scale)
};

/// A fitted mode table and how good the fit is.
struct CalibrationResult {
  std::vector<Mode> modes;           ///< sorted by frequency; amplitude_pa >= 0, phase_rad in (-pi, pi]
  double residual_rel = 0.0;         ///< ||y - model|| / ||y|| over the fitted window
  double initial_residual_rel = 0.0; ///< the same for the matrix-pencil estimate (before LM)
  std::size_t iterations = 0;        ///< LM iterations (accepted or rejected steps)
  bool converged = false;            ///< LM met its tolerance (false = hit max_iterations)
  double t0_s = 0.0;                 ///< time origin of the modes, from sample 0 [s]
  bool t0_detected = false;          ///< t0 came from onset detection rather than the options
  std::size_t first_sample = 0;      ///< first fitted sample
  std::size_t samples = 0;           ///< fitted samples
  double sample_rate_hz = 0.0;
  std::size_t pencil_order = 0;      ///< number of poles the pencil kept (2m, more if noise needed it)
  BetaModel beta = BetaModel::shared;
  std::vector<std::string> warnings; ///< suspicious results (near-duplicate modes, beta at its bound, ...)
};

/// Fits options.modes damped sinusoids to samples taken at sample_rate_hz. Throws std::invalid_argument for
/// input that cannot be fitted (non-finite samples, all zeros, too short, bad options), naming what and where,
/// and std::runtime_error if the fit itself breaks down (non-finite estimate); never returns NaN parameters.
CalibrationResult calibrate(std::span<const double> samples, double sample_rate_hz, const CalibrationOptions& options = {});

/// The model sum_i A_i e^{-beta_i (t-t0)} sin(2 pi f_i (t-t0) + phi_i) at t = n / fs, n < samples (0 before t0).
std::vector<double> damped_sinusoid_sum(std::span<const Mode> modes, double sample_rate_hz, std::size_t samples,
                                        double t0_s = 0.0);

/// One channel of a recording, in Pa.
struct Recording {
  std::vector<double> samples;  ///< [Pa] (file values times scale_pa)
  double sample_rate_hz = 0.0;
  double start_s = 0.0;         ///< time of sample 0 in the file's clock (CSV t_s of the first row; 0 for WAV)
  std::string channel_name;
  std::size_t channels = 0;     ///< channels in the file
};

/// Reads channel options.channel of a WAV (or other libsndfile format) or CSV (`t_s,<value>...`) recording,
/// scaled by options.scale_pa. Throws naming the file for unreadable input or a channel that does not exist.
Recording read_recording(const std::filesystem::path& path, const CalibrationOptions& options = {});

/// calibration.json content: `modes` [{f_hz, amplitude_pa, phase_rad, beta_per_s}], `residual_rel`, `fit` metadata.
nlohmann::json calibration_to_json(const CalibrationResult& result);
/// The modes as a TOML fragment of `[[acoustics.modes]]` tables a scene file accepts; `source` goes in a comment.
std::string calibration_modes_toml(const CalibrationResult& result, const std::string& source = "");

/// What calibrate_recording_to_directory fitted and wrote: the fit, the recording it came from, the files.
struct CalibrationRun {
  CalibrationResult fit;
  double t0_recording_s = 0.0;        ///< t0 on the recording's own clock (start_s + fit.t0_s)
  std::filesystem::path recording;
  std::size_t channel = 0;            ///< the fitted channel (0-based) ...
  std::string channel_name;
  std::size_t channels = 0;           ///< ... of this many in the file
  double scale_pa = 1.0;              ///< Pa per recording unit
  double start_s = 0.0;               ///< time of sample 0 on the file's clock (CSV t_s; 0 for WAV)
  std::filesystem::path calibration_json, modes_toml;  ///< the files written
};

/// calibration.json: calibration_to_json(run.fit) with fit.t0_recording_s and the `source` record {path,
/// channel, channel_name, channels, scale_pa, start_s}.
nlohmann::json calibration_file_json(const CalibrationRun& run);

/// Reads `recording`, fits it, writes out_dir/calibration.json and out_dir/modes.toml (atomically, together)
/// and returns what it fitted and wrote. Called by `millsound calibrate`.
CalibrationRun calibrate_recording_to_directory(const std::filesystem::path& recording, const CalibrationOptions& options,
                                                const std::filesystem::path& out_dir);

/// "shared" | "per_mode" -> BetaModel; throws std::invalid_argument listing the accepted names.
BetaModel parse_beta_model(const std::string& name);
const char* to_string(BetaModel model);

}  // namespace millsound::acoustics
