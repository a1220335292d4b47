// E80 from a recording with a saved Eq. 6 fit: the recording's windows read with the fit's own signal settings.
#include "millsound/study/predict.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/acoustics/spectrum.hpp"
#include "millsound/drum/script.hpp"
#include "millsound/study/features.hpp"

namespace millsound::study {
namespace {

std::string channel_list(const acoustics::Signal& s) {
  std::string out;
  for (std::size_t c = 0; c < s.channels.size(); ++c) out += (c ? ", " : "") + std::to_string(c) + " = '" + s.channels[c] + "'";
  return out;
}

// The channel to read: --channel by name or 0-based index; else the fit's sensor by name, the only channel,
// or the fit's sensor index (WAV channels carry no names).
std::size_t choose_channel(const Eq6Fit& fit, const acoustics::Signal& s, const std::string& wanted, std::string& note) {
  const std::size_t n = s.channels.size();
  if (n == 0) throw std::invalid_argument("the recording has no channel");
  if (!wanted.empty()) {
    for (std::size_t c = 0; c < n; ++c)
      if (s.channels[c] == wanted) return note = "channel '" + wanted + "' (--channel)", c;
    if (std::all_of(wanted.begin(), wanted.end(), [](unsigned char ch) { return std::isdigit(ch); }) && wanted.size() < 6) {
      const std::size_t c = std::stoul(wanted);
      if (c < n) return note = "channel " + wanted + " (--channel)", c;
    }
    throw std::invalid_argument("--channel " + wanted + ": no such channel; the recording has " + channel_list(s) +
                                " (give a name or a 0-based index)");
  }
  for (std::size_t c = 0; c < n; ++c)
    if (s.channels[c] == fit.sensor_name) return note = "channel '" + fit.sensor_name + "', the fit's sensor", c;
  if (n == 1) return note = "the recording's only channel, read as the fit's sensor '" + fit.sensor_name + "'", 0;
  if (fit.sensor < n)
    return note = "channel " + std::to_string(fit.sensor) + " read as the fit's sensor '" + fit.sensor_name +
                  "' (its index among the fitted runs' sensors; --channel chooses another)",
           fit.sensor;
  throw std::invalid_argument("the recording has " + channel_list(s) + " and none is the fit's sensor '" + fit.sensor_name +
                              "': choose one with --channel NAME|INDEX");
}

}  // namespace

RecordingEstimate predict_recording(const Eq6Fit& fit, const FittedEstimator& estimator, const acoustics::Signal& rec,
                                    const RecordingOptions& opt) {
  if (!fit.signal)
    throw std::invalid_argument("the fit cannot read a recording: " + fit.signal_note +
                                " (a fit reads recordings only with the sample rate, spectrum settings and signal length "
                                "its peaks were measured with)");
  const SignalSettings& st = *fit.signal;
  if (!(opt.scale_pa_per_unit > 0.0) || !std::isfinite(opt.scale_pa_per_unit))
    throw std::invalid_argument("--scale " + acoustics::number_text(opt.scale_pa_per_unit, 6) + ": must be a positive number of Pa per unit of the recording");
  if (!(std::abs(rec.sample_rate_hz - st.sample_rate_hz) <= 1e-6 * st.sample_rate_hz))
    throw std::invalid_argument("the recording is sampled at " + acoustics::number_text(rec.sample_rate_hz, 6) + " Hz, the fit's peaks at " +
                                acoustics::number_text(st.sample_rate_hz, 6) + " Hz: resample it to " + acoustics::number_text(st.sample_rate_hz, 6) +
                                " Hz first (e.g. `sox IN -r " + acoustics::number_text(st.sample_rate_hz, 6) +
                                " OUT.wav`); millsound does not resample, since an anti-alias filter changes the peak amplitudes the fit compares");
  if (rec.samples < st.samples_min)
    throw std::invalid_argument("the recording holds " + std::to_string(rec.samples) + " samples (" +
                                acoustics::number_text(static_cast<double>(rec.samples) / st.sample_rate_hz, 6) + " s), the fit's peaks were measured on " +
                                std::to_string(st.samples_min) + " or more (" +
                                acoustics::number_text(static_cast<double>(st.samples_min) / st.sample_rate_hz, 6) +
                                " s): a spectral peak's amplitude depends on the record length, so a shorter recording cannot be read with this fit");
  RecordingEstimate out;
  out.estimator = estimator.label();
  const std::size_t c = choose_channel(fit, rec, opt.channel, out.channel_note);
  out.channel = rec.channels[c];
  out.sample_rate_hz = st.sample_rate_hz;
  const std::size_t n = rec.samples;
  const std::size_t nw = n <= st.samples_max ? 1 : n / st.samples;
  out.window_samples = n <= st.samples_max ? n : st.samples;
  out.unused_samples = n - nw * out.window_samples;
  const double* x = rec.channel(c);
  for (std::size_t k = 0; k < n; ++k)
    if (!std::isfinite(x[k]))
      throw std::invalid_argument("the recording's channel '" + out.channel + "' holds a non-finite value at sample " + std::to_string(k) +
                                  " (t = " + acoustics::number_text(rec.time_s(k), 6) + " s)");
  for (std::size_t p : fit.peaks)
    if (p < 1 || p > st.mode_frequencies_hz.size())
      throw std::invalid_argument("the fit uses P" + std::to_string(p) + " but records " + std::to_string(st.mode_frequencies_hz.size()) + " modes");
  std::vector<double> win(out.window_samples);
  for (std::size_t w = 0; w < nw; ++w) {
    const std::size_t first = w * out.window_samples;
    for (std::size_t k = 0; k < win.size(); ++k) win[k] = opt.scale_pa_per_unit * x[first + k];
    WindowEstimate e;
    e.e80_J = std::nan("");  // no E80 estimator: no E80
    // the fit's rate exactly: a CSV's rate from its time column may differ in the last bits
    e.start_s = rec.start_s + static_cast<double>(first) / st.sample_rate_hz;
    e.end_s = e.start_s + static_cast<double>(win.size()) / st.sample_rate_hz;
    const SignalFeatures f = signal_features(win.data(), win.size(), st, estimator.settings);
    for (std::size_t p : fit.peaks) e.peaks_pa.push_back(f.peaks_pa[p - 1]);
    try {
      e.estimates = apply_estimator(estimator, f, &e.in_range);
    } catch (const std::invalid_argument& err) {
      throw std::invalid_argument("window " + std::to_string(w) + " (t = " + acoustics::number_text(e.start_s, 6) + " s): " + err.what());
    }
    for (const Estimate& est : e.estimates)
      if (est.target == Target::e80) e.e80_J = est.value;
    if (!e.in_range) ++out.out_of_range;
    out.windows.push_back(std::move(e));
  }
  // per target: the mean over the windows and the window-to-window sd
  for (std::size_t t = 0; t < out.windows.front().estimates.size(); ++t) {  // the same targets in every window
    Estimate m = out.windows.front().estimates[t];
    double sum = 0.0;
    for (const WindowEstimate& e : out.windows) sum += e.estimates[t].value;
    m.value = sum / static_cast<double>(nw);
    out.mean.push_back(m);
  }
  double sum = 0.0;
  for (const WindowEstimate& e : out.windows) sum += e.e80_J;
  out.e80_mean_J = sum / static_cast<double>(nw);
  if (nw > 1) {
    double ss = 0.0;
    for (const WindowEstimate& e : out.windows) ss += (e.e80_J - out.e80_mean_J) * (e.e80_J - out.e80_mean_J);
    out.e80_window_sd_J = std::sqrt(ss / static_cast<double>(nw - 1));
  }
  out.loo_rmse_J = std::nan("");
  for (const Estimate& m : out.mean)
    if (m.target == Target::e80) out.loo_rmse_J = m.loo_rmse;
  return out;
}

RecordingEstimate predict_recording(const Eq6Fit& fit, const acoustics::Signal& rec, const RecordingOptions& opt) {
  return predict_recording(fit, eq6_estimator(fit), rec, opt);
}

std::vector<Estimate> predict_condition(const FittedEstimator& est, const ConditionResult& c) {
  SignalFeatures f;
  bool peaks_only = true;
  std::string needs_signal;  // the first estimator that reads more than the peaks
  for (const FittedEstimator::PerTarget& t : est.targets)
    if (t.kind != EstimatorKind::mean && t.kind != EstimatorKind::eq6 && t.kind != EstimatorKind::eq6_nnls && t.kind != EstimatorKind::peaks) {
      if (peaks_only) needs_signal = t.name;
      peaks_only = false;
    }
  if (peaks_only) {
    peak_row(c, est.sensor, est.peaks);  // throws naming the condition when the sensor or a peak is missing
    for (const acoustics::Peak& p : c.peaks[est.sensor]) f.peaks_pa.push_back(p.amplitude_pa);
  } else {
    ConditionFeatures cf = condition_features(c, est.sensor, est.settings);
    if (!cf.from_signal)
      throw std::runtime_error(c.name + ": estimator '" + needs_signal + "' needs the signal's features, and " + cf.note);
    f = std::move(cf.features);
  }
  try {
    return apply_estimator(est, f);
  } catch (const std::invalid_argument& e) {
    throw std::runtime_error(c.name + ": " + e.what());
  }
}

void write_estimates_csv(const std::filesystem::path& path, const Eq6Fit& fit, const RecordingEstimate& est) {
  std::ostringstream o;
  o << "start_s,end_s,e80_J";
  for (std::size_t p : fit.peaks) o << ",P" << p << "_pa";
  const std::vector<Estimate>& targets = est.windows.empty() ? std::vector<Estimate>{} : est.windows.front().estimates;
  for (const Estimate& t : targets)
    if (t.target != Target::e80) o << ',' << to_string(t.target);
  o << ",in_range,e80_J_estimator";
  for (const Estimate& t : targets)
    if (t.target != Target::e80) o << ',' << to_string(t.target) << "_estimator";
  o << '\n';
  for (const WindowEstimate& e : est.windows) {
    o << acoustics::number_text(e.start_s, 17) << ',' << acoustics::number_text(e.end_s, 17) << ',' << acoustics::number_text(e.e80_J, 17);
    for (double p : e.peaks_pa) o << ',' << acoustics::number_text(p, 17);
    for (const Estimate& t : e.estimates)
      if (t.target != Target::e80) o << ',' << acoustics::number_text(t.value, 17);
    o << ',' << (e.in_range ? 1 : 0);
    const auto e80 = std::find_if(e.estimates.begin(), e.estimates.end(), [](const Estimate& t) { return t.target == Target::e80; });
    o << ',' << (e80 != e.estimates.end() ? e80->estimator : std::string("none"));  // the fit file holds no E80 estimator
    for (const Estimate& t : e.estimates)
      if (t.target != Target::e80) o << ',' << t.estimator;
    o << '\n';
  }
  acoustics::write_text_atomically(path, o.str());
}

void plot_estimates(const std::filesystem::path& python, const std::filesystem::path& script, const std::filesystem::path& csv,
                    const std::filesystem::path& png, const std::string& loo_rmse_j) {
  std::filesystem::path log = png;
  log.replace_extension(".plot.log");
  const auto remove_log = [&log] {
    std::error_code ec;
    std::filesystem::remove(log, ec);
  };
  try {
    drum::run_python_script(python, script, {csv.string(), png.string(), loo_rmse_j}, log, " -- " + csv.string() + " is written");
  } catch (...) {
    remove_log();
    throw;
  }
  remove_log();
}

}  // namespace millsound::study
