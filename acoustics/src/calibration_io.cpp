// Calibration at the edges: reading a recording (WAV via libsndfile or CSV, through read_signal), writing
// calibration.json and the `[[acoustics.modes]]` TOML fragment, and the one-call driver for `millsound calibrate`.
#include <charconv>
#include <cmath>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/calibration.hpp"
#include "millsound/acoustics/signal_io.hpp"

namespace millsound::acoustics {
namespace {

namespace fs = std::filesystem;

// Shortest decimal that reads back as the same double, always with a '.' or exponent so TOML sees a float.
std::string toml_float(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, ec == std::errc() ? end : buf);
  if (s.find_first_of(".eE") == std::string::npos) s += ".0";
  return s;
}

// Text safe inside a one-line TOML comment (line breaks would end the comment).
std::string toml_comment_safe(const std::string& text) {
  std::string out;
  for (char c : text) out += (c == '\n' || c == '\r') ? ' ' : c;
  return out;
}

void write_text(const fs::path& temp, const fs::path& target, const std::string& text) {
  std::ofstream out(temp, std::ios::binary);
  if (!out) throw std::runtime_error("cannot create '" + temp.string() + "' to write '" + target.string() + "' (is the directory writable?)");
  out << text;
  out.close();
  if (!out) throw std::runtime_error("write error on '" + target.string() + "' (disk full?)");
}

}  // namespace

Recording read_recording(const fs::path& path, const CalibrationOptions& options) {
  if (!std::isfinite(options.scale_pa) || options.scale_pa == 0.0)
    throw std::invalid_argument("read_recording: scale_pa = " + std::to_string(options.scale_pa) +
                                " must be a finite, non-zero number of Pa per recording unit");
  const Signal signal = read_signal(path);
  const std::size_t channels = signal.channels.size();
  if (options.channel >= channels) {
    std::string names;
    for (std::size_t c = 0; c < channels; ++c) names += (c ? ", " : "") + std::to_string(c) + " = '" + signal.channels[c] + "'";
    throw std::invalid_argument("recording '" + path.string() + "': channel " + std::to_string(options.channel) +
                                " requested but the file has " + std::to_string(channels) + " channel(s) (" + names +
                                "); choose one of them (0-based)");
  }
  Recording rec;
  rec.sample_rate_hz = signal.sample_rate_hz;
  rec.start_s = signal.start_s;
  rec.channel_name = signal.channels[options.channel];
  rec.channels = channels;
  const double* data = signal.channel(options.channel);
  rec.samples.assign(data, data + signal.samples);
  for (double& v : rec.samples) v *= options.scale_pa;
  return rec;
}

nlohmann::json calibration_to_json(const CalibrationResult& result) {
  nlohmann::json modes = nlohmann::json::array();
  for (const Mode& m : result.modes)
    modes.push_back({{"f_hz", m.f_hz}, {"amplitude_pa", m.amplitude_pa}, {"phase_rad", m.phase_rad}, {"beta_per_s", m.beta_per_s}});
  nlohmann::json fit;
  fit["model"] = "sum_i amplitude_pa_i exp(-beta_i (t - t0)) sin(2 pi f_i (t - t0) + phase_i) (paper Eqs. 2-3)";
  fit["method"] = "matrix pencil (Hua-Sarkar, Eigen SVD) initial estimate + Levenberg-Marquardt";
  fit["beta_model"] = to_string(result.beta);
  fit["initial_residual_rel"] = result.initial_residual_rel;
  fit["iterations"] = result.iterations;
  fit["converged"] = result.converged;
  fit["t0_s"] = result.t0_s;
  fit["t0_detected"] = result.t0_detected;
  fit["first_sample"] = result.first_sample;
  fit["samples"] = result.samples;
  fit["sample_rate_hz"] = result.sample_rate_hz;
  fit["pencil_order"] = result.pencil_order;
  fit["warnings"] = result.warnings;
  return {{"modes", modes}, {"residual_rel", result.residual_rel}, {"fit", fit}};
}

std::string calibration_modes_toml(const CalibrationResult& result, const std::string& source) {
  std::string s;
  s += "# AE modes (paper Eq. 2) fitted by `millsound calibrate`";
  if (!source.empty()) s += " from " + toml_comment_safe(source);
  s += "\n# residual_rel = " + toml_float(result.residual_rel) + ", " + std::to_string(result.samples) + " samples at " +
       toml_float(result.sample_rate_hz) + " Hz, t0 = " + toml_float(result.t0_s) + " s after the first sample.\n";
  s += "# Paste into (or append to) a scene file; each table is one mode of the [acoustics] model.\n";
  for (const Mode& m : result.modes) {
    s += "\n[[acoustics.modes]]\n";
    s += "f_hz = " + toml_float(m.f_hz) + "\n";
    s += "amplitude_pa = " + toml_float(m.amplitude_pa) + "\n";
    s += "phase_rad = " + toml_float(m.phase_rad) + "\n";
    s += "beta_per_s = " + toml_float(m.beta_per_s) + "\n";
  }
  return s;
}

nlohmann::json calibration_file_json(const CalibrationRun& run) {
  nlohmann::json j = calibration_to_json(run.fit);
  j["fit"]["t0_recording_s"] = run.t0_recording_s;
  j["source"] = {{"path", run.recording.string()}, {"channel", run.channel}, {"channel_name", run.channel_name},
                 {"channels", run.channels}, {"scale_pa", run.scale_pa}, {"start_s", run.start_s}};
  return j;
}

CalibrationRun calibrate_recording_to_directory(const fs::path& recording, const CalibrationOptions& options, const fs::path& out_dir) {
  const Recording rec = read_recording(recording, options);
  CalibrationRun run;
  try {
    run.fit = calibrate(rec.samples, rec.sample_rate_hz, options);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument("recording '" + recording.string() + "', channel " + std::to_string(options.channel) +
                                ": " + e.what());
  }
  run.t0_recording_s = rec.start_s + run.fit.t0_s;
  run.recording = recording;
  run.channel = options.channel;
  run.channel_name = rec.channel_name;
  run.channels = rec.channels;
  run.scale_pa = options.scale_pa;
  run.start_s = rec.start_s;

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + out_dir.string() + "': " + ec.message());
  run.calibration_json = out_dir / "calibration.json";
  run.modes_toml = out_dir / "modes.toml";
  StagedFiles staged;  // both files appear together or not at all
  write_text(staged.stage(run.calibration_json), run.calibration_json, calibration_file_json(run).dump(2) + "\n");
  write_text(staged.stage(run.modes_toml), run.modes_toml, calibration_modes_toml(run.fit, recording.string()));
  staged.commit();
  return run;
}

}  // namespace millsound::acoustics
