// `millsound calibrate RECORDING --out DIR [--modes M] [--beta shared|per_mode] [...]`
#include <cstdio>
#include <optional>

#include "commands.hpp"
#include "millsound/acoustics/calibration.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/output.hpp"

namespace millsound::cli {
namespace {

/// residual_rel above 0.5: the modes explain less than 75 % of the recording's energy (1 - 0.5^2); a clean
/// single impact fits to the noise (5 % noise: 0.05), white noise reads 0.997.
constexpr double kDefaultMaxResidual = 0.5;

struct CalibrateArgs {
  std::string recording;
  std::string out;
  std::size_t modes = 6;
  std::string beta = "shared";
  std::optional<double> t0_s;        // default: the detected onset
  std::optional<double> duration_s;  // default: to the end
  std::size_t channel = 0;
  double scale_pa = 1.0;
  double max_residual = kDefaultMaxResidual;
  bool quiet = false;
};

int calibrate_command(const CalibrateArgs& a) {
  acoustics::CalibrationOptions o;
  o.modes = a.modes;
  o.beta = acoustics::parse_beta_model(a.beta);
  if (a.t0_s) o.t0_s = *a.t0_s;
  if (a.duration_s) o.duration_s = *a.duration_s;
  o.channel = a.channel;
  o.scale_pa = a.scale_pa;
  try {
    (void)acoustics::read_recording(a.recording, o);  // a missing, empty, truncated or non-audio file is bad input
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  drum::StagedDirectory dir(a.out);
  const acoustics::CalibrationResult fit = acoustics::calibrate_recording_to_directory(a.recording, o, dir.path()).fit;
  // the fit's verdict before anything is kept (the staging directory goes with `dir`)
  const double residual = fit.residual_rel;
  const bool converged = fit.converged;
  if (!converged || !(residual <= a.max_residual))
    throw NumericalFailure(a.recording + ": the " + std::to_string(a.modes) + "-mode fit " +
                           (converged ? "converged" : "did not converge (Levenberg-Marquardt hit its iteration cap)") +
                           " with residual_rel = " + std::to_string(residual) + (residual <= a.max_residual ? "" : " > --max-residual " + std::to_string(a.max_residual)) +
                           ": the recording is not a sum of " + std::to_string(a.modes) +
                           " decaying modes after t0 (noise, several impacts, or a wrong --t0/--duration); try other --modes, --t0 or "
                           "--duration, or accept the fit with a larger --max-residual; nothing written");
  dir.commit();
  if (!a.quiet)
    std::printf("%s: %zu modes fitted, residual %.3g (calibration.json, modes.toml)\n", a.out.c_str(), fit.modes.size(), fit.residual_rel);
  return 0;
}

}  // namespace

void add_calibrate(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<CalibrateArgs>(app, action, "calibrate", "Fit damped-sinusoid AE modes to a single-impact recording (WAV or CSV)", calibrate_command);
  cmd->add_option("recording", args->recording, "Recording: WAV or CSV (t_s,<value>...)")->required()->check(existing_file());
  cmd->add_option("--out,-o", args->out, "Output directory (calibration.json, modes.toml)")->required();
  cmd->add_option("--modes", args->modes, "Number of modes m (paper: 6)")->check(whole_number_at_least(1));
  cmd->add_option("--beta", args->beta, "shared (one β, the paper) | per_mode");
  cmd->add_option("--t0", args->t0_s, "Impact time in s from sample 0 (default: detected onset)")
      ->check(finite_number([](double v) { return v >= 0.0; }, "a time >= 0 s"));
  cmd->add_option("--duration", args->duration_s, "Fitted window length in s after t0 (default: to the end)")
      ->check(finite_number([](double v) { return v > 0.0; }, "a duration > 0 s"));
  cmd->add_option("--channel", args->channel, "Channel of a multi-channel recording (0-based)")->check(whole_number_at_least(0));
  cmd->add_option("--scale", args->scale_pa, "Pa per recording unit (integer PCM WAV reads as ±1)")
      ->capture_default_str()
      ->check(finite_number([](double v) { return v != 0.0; }, "a non-zero number of Pa per unit"));
  cmd->add_option("--max-residual", args->max_residual,
                  "Largest accepted residual_rel = ||y - model|| / ||y|| (above it, or when the fit does not converge: exit 3, nothing written)")
      ->capture_default_str()
      ->check(finite_number([](double v) { return v > 0.0; }, "a number > 0"));
  cmd->add_flag("--quiet,-q", args->quiet, "No summary line");
}

}  // namespace millsound::cli
