// The acoustics facade used by `millsound run` / `millsound synth` and embedding programs.
#include "millsound/acoustics/pipeline.hpp"

#include <chrono>
#include <cstdint>
#include <cmath>
#include <limits>
#include <string_view>
#include <sstream>
#include <stdexcept>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/json_fields.hpp"
#include "millsound/acoustics/signal_io.hpp"

namespace millsound::acoustics {

AcousticsResult analyse_impacts(const ImpactList& impacts, const AcousticsConfig& config) {
  AcousticsResult result;
  result.signal = synthesise(impacts, config, &result.sources, &result.synthesis_s);
  result.sources.amplitude.clear();
  result.sources.amplitude.shrink_to_fit();
  for (std::size_t c = 0; c < result.signal.channels.size(); ++c) {
    const double* y = result.signal.channel(c);
    for (std::size_t n = 0; n < result.signal.samples; ++n)
      if (!std::isfinite(y[n])) {
        std::ostringstream message;
        message.precision(17);
        message << "synthesis produced a non-finite pressure (" << y[n] << ") at sensor '" << result.signal.channels[c]
                << "', sample " << n << " (t = " << result.signal.time_s(n)
                << " s): check the modes, the impact list's vn_mps/energy_J and the response file for huge or invalid values";
        throw std::runtime_error(message.str());
      }
  }
  const auto start = std::chrono::steady_clock::now();
  result.spectrum = amplitude_spectrum(result.signal, config.spectrum);
  result.peaks = find_peaks(result.spectrum, config.modes, config.spectrum);
  result.spectrum_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

nlohmann::json peaks_json(const std::vector<Peak>& peaks) {
  nlohmann::json out = nlohmann::json::array();
  for (const Peak& p : peaks) out.push_back({{"f_hz", p.f_hz}, {"amplitude_pa", p.amplitude_pa}});
  return out;
}

std::vector<Peak> peaks_from(const JsonFields<std::invalid_argument>& f, const char* key) {
  const nlohmann::json& a = f.required(key);
  if (!a.is_array()) f.fail(std::string("'") + key + "' must be an array of {f_hz, amplitude_pa}");
  std::vector<Peak> out;
  for (const nlohmann::json& p : a) {
    const JsonFields<std::invalid_argument> pf(p, "synthesis summary peak", "expected {f_hz, amplitude_pa}");
    out.push_back({pf.required_number("f_hz"), pf.required_number("amplitude_pa")});
  }
  return out;
}

/// An enum written by its to_string name, read back by its parse function (which names the accepted values).
template <class Enum>
Enum enum_from(const JsonFields<std::invalid_argument>& f, const char* key, Enum (*parse)(std::string_view)) {
  const nlohmann::json& v = f.required(key);
  if (!v.is_string()) f.fail(std::string("'") + key + "' must be a name, got " + v.dump());
  try {
    return parse(v.get<std::string>());
  } catch (const std::invalid_argument& e) {
    f.fail(std::string("'") + key + "': " + e.what());
  }
}

/// A field's array of names (sensor names, file names).
std::vector<std::string> names_of(const JsonFields<std::invalid_argument>& f, const nlohmann::json& v, const char* key) {
  std::vector<std::string> out;
  if (!v.is_array()) f.fail(std::string("'") + key + "' must be an array of names");
  for (const nlohmann::json& n : v) {
    if (!n.is_string()) f.fail(std::string("'") + key + "' must be an array of names");
    out.push_back(n.get<std::string>());
  }
  return out;
}

std::size_t count_of(const JsonFields<std::invalid_argument>& f, const char* key) {
  const nlohmann::json& v = f.required(key);  // unsigned as read from a file, maybe signed as built in memory
  if (!v.is_number_integer() || v.get<std::int64_t>() < 0) f.fail(std::string("'") + key + "' must be a non-negative integer");
  return v.get<std::size_t>();
}

}  // namespace

void to_json(nlohmann::json& j, const SynthesisSummary& s) {
  nlohmann::json peaks = nlohmann::json::array();
  for (const ChannelPeaks& channel : s.peaks)
    peaks.push_back({{"sensor", channel.sensor}, {"modes", peaks_json(channel.modes)}, {"top", peaks_json(channel.top)}});
  j = {
      {"method", to_string(s.method)},
      {"impacts", s.impacts},
      {"impacts_in_list", s.impacts_in_list},
      {"pairs_skipped_far", s.pairs_skipped_far},
      {"samples", s.samples},
      {"sample_rate_hz", s.sample_rate_hz},
      {"start_s", s.start_s},
      {"duration_s", s.duration_s},
      {"sensors", s.sensor_names.size()},
      {"sensor_names", s.sensor_names},
      {"amplitude_law", to_string(s.amplitude_law)},
      {"spectrum_window", to_string(s.spectrum_window)},
      {"welch_segments", s.welch_segments},
      {"spectrum_df_hz", s.spectrum_df_hz},
      {"synthesis_s", s.synthesis_s},
      {"spectrum_s", s.spectrum_s},
      {"peaks", peaks},
  };
  if (s.direct_window_s) j["direct_window_s"] = std::isfinite(*s.direct_window_s) ? nlohmann::json(*s.direct_window_s) : nlohmann::json("inf");
  if (s.response_path) j["response_path"] = *s.response_path;
  if (!s.files.empty()) j["files"] = s.files;
}

void from_json(const nlohmann::json& j, SynthesisSummary& s) {
  s = SynthesisSummary{};
  const JsonFields<std::invalid_argument> f(j, "synthesis summary", "expected the acoustics summary of a synthesis (synthesise_to_directory)");
  s.method = enum_from(f, "method", parse_synthesis_method);
  s.impacts = count_of(f, "impacts");
  s.impacts_in_list = count_of(f, "impacts_in_list");
  s.pairs_skipped_far = count_of(f, "pairs_skipped_far");
  s.samples = count_of(f, "samples");
  s.sample_rate_hz = f.required_number("sample_rate_hz");
  s.start_s = f.required_number("start_s");
  s.duration_s = f.required_number("duration_s");
  s.sensor_names = names_of(f, f.required("sensor_names"), "sensor_names");
  s.amplitude_law = enum_from(f, "amplitude_law", parse_amplitude_law);
  s.spectrum_window = enum_from(f, "spectrum_window", parse_spectrum_window);
  s.welch_segments = static_cast<int>(count_of(f, "welch_segments"));
  s.spectrum_df_hz = f.required_number("spectrum_df_hz");
  s.synthesis_s = f.required_number("synthesis_s");
  s.spectrum_s = f.required_number("spectrum_s");
  const nlohmann::json& peaks = f.required("peaks");
  if (!peaks.is_array()) f.fail("'peaks' must be an array, one record per sensor");
  for (const nlohmann::json& ch : peaks) {
    const JsonFields<std::invalid_argument> cf(ch, "synthesis summary peaks", "expected {sensor, modes, top}");
    const nlohmann::json& sensor = cf.required("sensor");
    if (!sensor.is_string()) cf.fail("'sensor' must be a name");
    s.peaks.push_back({sensor.get<std::string>(), peaks_from(cf, "modes"), peaks_from(cf, "top")});
  }
  if (const nlohmann::json* w = f.find("direct_window_s"))
    s.direct_window_s = w->is_string() && w->get<std::string>() == "inf" ? std::numeric_limits<double>::infinity() : f.finite(*w, "direct_window_s");
  if (const nlohmann::json* r = f.find("response_path")) {
    if (!r->is_string()) f.fail("'response_path' must be a path");
    s.response_path = r->get<std::string>();
  }
  if (const nlohmann::json* files = f.find("files")) s.files = names_of(f, *files, "files");
}

SynthesisSummary summarise(const AcousticsResult& result, const AcousticsConfig& config) {
  SynthesisSummary s;
  s.method = config.method;
  s.impacts = result.sources.impacts_used;
  s.impacts_in_list = result.sources.impacts_in_list;
  s.pairs_skipped_far = result.sources.pairs_skipped_far;
  s.samples = result.signal.samples;
  s.sample_rate_hz = result.signal.sample_rate_hz;
  s.start_s = result.signal.start_s;
  s.duration_s = static_cast<double>(result.signal.samples) / result.signal.sample_rate_hz;
  s.sensor_names = result.signal.channels;
  s.amplitude_law = config.amplitude_law;
  s.spectrum_window = config.spectrum.window;
  s.welch_segments = config.spectrum.welch_segments;
  s.spectrum_df_hz = result.spectrum.df_hz;
  s.synthesis_s = result.synthesis_s;
  s.spectrum_s = result.spectrum_s;
  s.peaks = result.peaks;
  if (config.method == SynthesisMethod::direct) s.direct_window_s = config.direct_window_s;
  if (config.method == SynthesisMethod::response) s.response_path = config.response_path.string();
  return s;
}

SynthesisSummary synthesise_to_directory(const ImpactList& impacts, const AcousticsConfig& config,
                                         const std::filesystem::path& out_dir) {
  const AcousticsResult result = analyse_impacts(impacts, config);
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) throw std::runtime_error("cannot create output directory '" + out_dir.string() + "': " + ec.message());
  // refused before a byte is written when the disk cannot hold it: signal.wav (4 B a value), signal.csv and
  // spectrum.csv (at most 25 B a value, %.17g and a separator)
  const double values = static_cast<double>(result.signal.samples) * static_cast<double>(result.signal.channels.size());
  const double bytes = values * (4.0 + 25.0) + static_cast<double>(result.spectrum.bins) * static_cast<double>(result.spectrum.channels.size() + 1) * 25.0;
  const std::filesystem::space_info space = std::filesystem::space(out_dir, ec);
  if (!ec && bytes > static_cast<double>(space.available)) {
    std::ostringstream m;
    m.precision(3);
    m << "the AE outputs (signal.wav, signal.csv, spectrum.csv) need about " << bytes * 1e-9 << " GB and '" << out_dir.string()
      << "' has " << static_cast<double>(space.available) * 1e-9 << " GB free; shorten the signal window or free space";
    throw std::invalid_argument(m.str());
  }
  StagedFiles files;  // all three appear together or not at all
  write_signal_wav(files.stage(out_dir / "signal.wav"), result.signal);
  write_signal_csv(files.stage(out_dir / "signal.csv"), result.signal);
  write_spectrum_csv(files.stage(out_dir / "spectrum.csv"), result.spectrum);
  files.commit();
  SynthesisSummary summary = summarise(result, config);
  summary.files = {"signal.wav", "signal.csv", "spectrum.csv"};
  return summary;
}

}  // namespace millsound::acoustics
