// `millsound predict FIT.json SUMMARY.json|DIR|RECORDING [--json]`: E80, impact rate and power draw of new conditions
// from their AE signal, each target by the fit file's estimator for it (Eq. 6 on E80 for a file without one), or of a
// recording (WAV/FLAC/AIFF or signal CSV) read window by window with the fit's own settings.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "commands.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/signal_io.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/estimators.hpp"
#include "millsound/study/json_file.hpp"
#include "millsound/study/predict.hpp"

namespace millsound::cli {
namespace {

struct PredictArgs {
  std::string fit;
  std::string target;
  bool json = false;
  std::string channel;
  double scale = 1.0;
  std::string out;
  bool no_plots = false;
  std::string script;
  std::string python = "/usr/bin/python3";
};

// {"impacts_per_s": "why", ...}: the targets the fit file holds no estimator for.
nlohmann::json unfitted_json(const study::FittedEstimator& e) {
  nlohmann::json u = nlohmann::json::object();
  for (const auto& x : e.unfitted) u[study::to_string(x.target)] = x.why;
  return u;
}

// A recording, not a summary: an audio file libsndfile reads, or a signal CSV (header t_s,<channel>...).
bool is_recording(const std::filesystem::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".wav" || ext == ".flac" || ext == ".aiff" || ext == ".aif" || ext == ".ogg" || ext == ".csv";
}

int predict_recording_command(const PredictArgs& a, const study::Eq6Fit& fit, const study::FittedEstimator& estimator) {
  namespace fs = std::filesystem;
  acoustics::Signal rec;
  try {
    rec = acoustics::read_signal(a.target);
  } catch (const std::exception& e) {
    throw UsageError(a.target + ": " + e.what());
  }
  study::RecordingOptions opt;
  opt.channel = a.channel;
  opt.scale_pa_per_unit = a.scale;
  study::RecordingEstimate est;
  try {
    est = study::predict_recording(fit, estimator, rec, opt);
  } catch (const std::invalid_argument& e) {
    throw UsageError(a.target + " with " + a.fit + ": " + e.what());
  }
  fs::path script;
  if (!a.out.empty() && !a.no_plots) {
    check_python(a.python);
    script = find_script("plot_predict.py", a.script, "MILLSOUND_PREDICT_SCRIPT", MILLSOUND_REPORT_SOURCE_DIR);
  }
  const double win_s = static_cast<double>(est.window_samples) / est.sample_rate_hz;
  const auto loo = [&] { return std::isfinite(est.loo_rmse_J) ? acoustics::number_text(est.loo_rmse_J, 3) + " J" : std::string("n/a"); };
  nlohmann::json estimates = nlohmann::json::object();
  for (const study::Estimate& m : est.mean) {
    estimates[study::to_string(m.target)] = {{"predicted", m.value},
                                             {"loo_rmse", std::isfinite(m.loo_rmse) ? nlohmann::json(m.loo_rmse) : nlohmann::json()},
                                             {"estimator", m.estimator}};
    if (const study::FittedEstimator::PerTarget* t = estimator.find(m.target); t && t->kind == study::EstimatorKind::mean)
      estimates[study::to_string(m.target)]["note"] = study::mean_estimator_note(estimator, *t);
  }
  if (a.json) {
    nlohmann::json j = {{"recording", a.target},
                        {"channel", est.channel},
                        {"channel_note", est.channel_note},
                        {"sample_rate_hz", est.sample_rate_hz},
                        {"window_samples", est.window_samples},
                        {"windows", est.windows.size()},
                        {"unused_samples", est.unused_samples},
                        {"e80_predicted_J", std::isfinite(est.e80_mean_J) ? nlohmann::json(est.e80_mean_J) : nlohmann::json()},
                        {"e80_window_sd_J", est.e80_window_sd_J},
                        {"loo_rmse_J", std::isfinite(est.loo_rmse_J) ? nlohmann::json(est.loo_rmse_J) : nlohmann::json()},
                        {"windows_out_of_range", est.out_of_range},
                        {"estimator", est.estimator},
                        {"estimates", estimates}};
    if (!estimator.unfitted.empty()) j["unfitted"] = unfitted_json(estimator);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("%s: %s, %g Hz, %zu window%s of %.6g s (%zu samples)", a.target.c_str(), est.channel_note.c_str(), est.sample_rate_hz,
                est.windows.size(), est.windows.size() == 1 ? "" : "s", win_s, est.window_samples);
    if (est.unused_samples) std::printf(", last %.6g s not read", static_cast<double>(est.unused_samples) / est.sample_rate_hz);
    std::printf("\n");
    // per target: the estimate +- the LOO RMSE and its estimator, E80 first; a target without an estimator says why
    for (const study::Target t : study::kTargets) {
      const auto m = std::find_if(est.mean.begin(), est.mean.end(), [&](const study::Estimate& x) { return x.target == t; });
      if (m == est.mean.end()) {
        for (const auto& u : estimator.unfitted)
          if (u.target == t) std::printf("%s: no estimator fitted (%s)\n", study::title_of(t), u.why.c_str());
        continue;
      }
      if (t == study::Target::e80)
        std::printf("E80 predicted %.4g J +- %s (estimator %s; the fit's leave-one-out RMSE, the uncertainty of one window's estimate)\n",
                    est.e80_mean_J, loo().c_str(), m->estimator.c_str());
      else
        std::printf("%s predicted %.4g %s +- %s %s (estimator %s; leave-one-out RMSE)\n", study::title_of(t), m->value, study::unit_of(t),
                    acoustics::number_text(m->loo_rmse, 3, "n/a").c_str(), study::unit_of(t), m->estimator.c_str());
      if (const study::FittedEstimator::PerTarget* p = estimator.find(t); p && p->kind == study::EstimatorKind::mean)
        std::printf("  note: %s\n", study::mean_estimator_note(estimator, *p).c_str());
    }
    if (est.windows.size() > 1 && std::isfinite(est.e80_mean_J))
      std::printf("window-to-window sd %.3g J over %zu windows (standard error of the mean %.3g J)\n", est.e80_window_sd_J, est.windows.size(),
                  est.e80_window_sd_J / std::sqrt(static_cast<double>(est.windows.size())));
  }
  if (est.out_of_range)
    std::fprintf(stderr, "warning: %zu of %zu windows have a peak outside the range the fit was trained on: the estimate there is an extrapolation\n",
                 est.out_of_range, est.windows.size());
  if (!a.out.empty()) {
    const fs::path dir = a.out;
    std::error_code ec;
    fs::create_directories(dir, ec);
    if (ec) throw UsageError("--out " + a.out + ": cannot create the directory (" + ec.message() + ")");
    study::write_estimates_csv(dir / "estimates.csv", fit, est);
    if (!script.empty()) study::plot_estimates(a.python, script, dir / "estimates.csv", dir / "estimates.png", acoustics::number_text(est.loo_rmse_J, 17));
    if (!a.json) std::printf("wrote %s%s\n", (dir / "estimates.csv").c_str(), script.empty() ? "" : (" and " + (dir / "estimates.png").string()).c_str());
  }
  return 0;
}

int predict_command(const PredictArgs& a) {
  namespace fs = std::filesystem;
  study::Eq6Fit fit;
  study::FittedEstimator estimator;
  try {
    const nlohmann::json j = study::read_json_file<UsageError>(a.fit);
    fit = study::eq6_from_json(j);
    estimator = study::estimator_of_fit_file(j, fit);  // a file from before the estimators: Eq. 6
  } catch (const std::invalid_argument& e) {
    throw UsageError(a.fit + ": " + e.what());
  }
  if (fs::is_regular_file(a.target) && is_recording(a.target)) return predict_recording_command(a, fit, estimator);
  if (!a.out.empty() || !a.channel.empty() || a.scale != 1.0)
    throw UsageError("--out, --channel and --scale read a recording (.wav, .flac, .aiff, .ogg or a signal .csv); " + a.target +
                     " is a summary or a directory of them");
  // every condition is read and predicted before anything is printed: a summary that is not a drum run's (a
  // plate impact, a damaged file) or lacks the fit's peaks is bad input, named with its file
  std::vector<study::ConditionResult> conds;
  std::vector<std::vector<study::Estimate>> predicted;
  const fs::path t = a.target;
  try {
    const auto json_of = [](const fs::path& p) {
      nlohmann::json j = study::read_json_file<UsageError>(p);
      if (!j.is_object()) return j;
      drum::SceneKind kind = drum::SceneKind::drum;
      try {
        kind = drum::summary_kind(j);
      } catch (const drum::SummaryError& e) {
        throw UsageError(p.string() + ": " + e.what());
      }
      if (kind != drum::SceneKind::drum)
        throw UsageError(p.string() + ": a \"" + drum::to_string(kind) + "\" run's summary; predict takes a drum run's summary.json (with e80_J and AE peaks)");
      return j;
    };
    if (fs::is_directory(t) && fs::exists(t / "summary.json")) {
      conds.push_back(study::condition_from_summary(json_of(t / "summary.json"), t.filename().string(), t, (t / "summary.json").string()));
    } else if (fs::is_directory(t)) {
      conds = study::load_conditions(t);
      if (conds.empty()) throw UsageError(a.target + ": no finished condition (no summary.json here or in its sub-directories)");
    } else {
      conds.push_back(study::condition_from_summary(json_of(t), t.parent_path().filename().string(), t.parent_path(), t.string()));
    }
    for (const auto& c : conds) predicted.push_back(study::predict_condition(estimator, c));
  } catch (const UsageError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  nlohmann::json out = nlohmann::json::array();
  if (!a.json) {
    std::printf("estimator %s\n%-24s", estimator.label().c_str(), "condition");
    for (const auto& t : estimator.targets)
      std::printf(" %14s %14s %9s", (std::string(study::title_of(t.target)) + " pred.").c_str(), "simulated", "error");
    std::printf("\n");
  }
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const auto& c = conds[i];
    nlohmann::json row = {{"name", c.name}};
    nlohmann::json estimates = nlohmann::json::object();
    if (!a.json) std::printf("%-24s", c.name.c_str());
    for (const study::Estimate& e : predicted[i]) {
      const double sim = study::target_value(c, e.target);
      if (e.target == study::Target::e80) row["e80_predicted_J"] = e.value, row["e80_J"] = sim;
      estimates[study::to_string(e.target)] = {{"predicted", e.value}, {"simulated", sim},
                                               {"loo_rmse", std::isfinite(e.loo_rmse) ? nlohmann::json(e.loo_rmse) : nlohmann::json()},
                                               {"estimator", e.estimator}};
      if (const study::FittedEstimator::PerTarget* p = estimator.find(e.target); p && p->kind == study::EstimatorKind::mean)
        estimates[study::to_string(e.target)]["note"] = study::mean_estimator_note(estimator, *p);
      if (!a.json) std::printf(" %14.6g %14.6g %8.2f%%", e.value, sim, sim != 0.0 ? 100.0 * (e.value - sim) / sim : 0.0);
    }
    if (!a.json) std::printf("\n");
    row["estimates"] = estimates;
    out.push_back(row);
  }
  if (a.json) {
    std::printf("%s\n", out.dump(2).c_str());
  } else {
    for (const auto& t : estimator.targets)
      if (t.kind == study::EstimatorKind::mean) std::printf("note: %s\n", study::mean_estimator_note(estimator, t).c_str());
    for (const auto& u : estimator.unfitted) std::printf("%s: no estimator fitted (%s)\n", study::title_of(u.target), u.why.c_str());
  }
  return 0;
}

}  // namespace

void add_predict(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<PredictArgs>(app, action, "predict", "Predict E80, impact rate and power draw from the AE signal with a saved fit (each target's estimator, printed with its name; Eq. 6 for a fit file without one): of a run, a sweep, or a recording", predict_command);
  cmd->add_option("fit", args->fit, "Fit file (eq6_fit.json written by `millsound report`)")->required()->check(existing_file());
  cmd->add_option("target", args->target,
                  "A run's summary.json, its directory, a sweep directory, or a recording (.wav/.flac/.aiff/.ogg, or a signal .csv "
                  "with header t_s,<channel>...) read in windows of the fit's signal length")
      ->required()
      ->check(existing_path());
  cmd->add_flag("--json", args->json, "Print the predictions as JSON");
  cmd->add_option("--channel", args->channel, "Recording: the channel to read, by name or 0-based index (default: the fit's sensor)");
  cmd->add_option("--scale", args->scale, "Recording: Pa per unit of the file (default 1: the file is in Pa, as millsound's signal.wav)")
      ->check(number_between(1e-300, 1e300));
  cmd->add_option("--out", args->out, "Recording: write DIR/estimates.csv (one estimate per window and target, with each target's estimator) and DIR/estimates.png");
  cmd->add_flag("--no-plots", args->no_plots, "Recording: write estimates.csv without the figure");
  cmd->add_option("--script", args->script, "Plotting script (default: <prefix>/share/millsound/report/plot_predict.py, else the source tree's)");
  cmd->add_option("--python", args->python, "Python 3 with numpy and matplotlib (default Debian's /usr/bin/python3)");
}

}  // namespace millsound::cli
