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

namespace millsound::study {
namespace {

constexpr double kRangeSlack = 1e-5;  // relative slack of the training-range check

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

RecordingEstimate predict_recording(const Eq6Fit& fit, const acoustics::Signal& rec, const RecordingOptions& opt) {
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
  std::vector<acoustics::Mode> modes(st.mode_frequencies_hz.size());
  for (std::size_t m = 0; m < modes.size(); ++m) modes[m].f_hz = st.mode_frequencies_hz[m];
  for (std::size_t p : fit.peaks)
    if (p < 1 || p > modes.size())
      throw std::invalid_argument("the fit uses P" + std::to_string(p) + " but records " + std::to_string(modes.size()) + " modes");
  acoustics::Signal win;
  win.sample_rate_hz = st.sample_rate_hz;  // the fit's rate exactly: a CSV's rate from its time column may differ in the last bits
  win.samples = out.window_samples;
  win.channels = {out.channel};
  win.data.resize(win.samples);
  double sum = 0.0;
  for (std::size_t w = 0; w < nw; ++w) {
    const std::size_t first = w * out.window_samples;
    for (std::size_t k = 0; k < win.samples; ++k) win.data[k] = opt.scale_pa_per_unit * x[first + k];
    win.start_s = rec.start_s + static_cast<double>(first) / st.sample_rate_hz;
    const acoustics::Spectrum spec = acoustics::amplitude_spectrum(win, st.spectrum);
    const std::vector<acoustics::ChannelPeaks> peaks = acoustics::find_peaks(spec, modes, st.spectrum);
    WindowEstimate e;
    e.start_s = win.start_s;
    e.end_s = win.start_s + static_cast<double>(win.samples) / st.sample_rate_hz;
    for (std::size_t i = 0; i < fit.peaks.size(); ++i) {
      const double p = peaks.front().modes[fit.peaks[i] - 1].amplitude_pa;
      e.peaks_pa.push_back(p);
      // outside by more than a float WAV's rounding (2^-24 ~ 6e-8 per sample; 1e-5 of slack): an extrapolation
      if (i < fit.peak_min_pa.size() && i < fit.peak_max_pa.size() &&
          (p < fit.peak_min_pa[i] * (1.0 - kRangeSlack) || p > fit.peak_max_pa[i] * (1.0 + kRangeSlack)))
        e.in_range = false;
    }
    e.e80_J = acoustics::predict_e80(fit.result, Eigen::Map<const Eigen::VectorXd>(e.peaks_pa.data(), static_cast<Eigen::Index>(e.peaks_pa.size())));
    if (!e.in_range) ++out.out_of_range;
    sum += e.e80_J;
    out.windows.push_back(std::move(e));
  }
  out.e80_mean_J = sum / static_cast<double>(nw);
  if (nw > 1) {
    double ss = 0.0;
    for (const WindowEstimate& e : out.windows) ss += (e.e80_J - out.e80_mean_J) * (e.e80_J - out.e80_mean_J);
    out.e80_window_sd_J = std::sqrt(ss / static_cast<double>(nw - 1));
  }
  out.loo_rmse_J = fit.result.loo_rmse_j.value_or(std::nan(""));
  return out;
}

void write_estimates_csv(const std::filesystem::path& path, const Eq6Fit& fit, const RecordingEstimate& est) {
  std::ostringstream o;
  o << "start_s,end_s,e80_J";
  for (std::size_t p : fit.peaks) o << ",P" << p << "_pa";
  o << ",in_range\n";
  for (const WindowEstimate& e : est.windows) {
    o << acoustics::number_text(e.start_s, 17) << ',' << acoustics::number_text(e.end_s, 17) << ',' << acoustics::number_text(e.e80_J, 17);
    for (double p : e.peaks_pa) o << ',' << acoustics::number_text(p, 17);
    o << ',' << (e.in_range ? 1 : 0) << '\n';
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
