// WAV (libsndfile) and CSV files of signals and spectra; every write goes through a temp file + rename.
#include "millsound/acoustics/signal_io.hpp"

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <sndfile.h>

#include "millsound/acoustics/atomic_file.hpp"

namespace millsound::acoustics {
namespace {

namespace fs = std::filesystem;

std::string lower_extension(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext;
}

// Writes a CSV table: header, then rows of (first column value, one value per channel), %.17g.
template <class FirstColumn>
void write_table(const fs::path& path, const char* first_name, const std::vector<std::string>& channels, std::size_t rows,
                 const double* data, std::size_t stride, FirstColumn first) {
  write_file_atomically(path, [&](const fs::path& temp) {
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (file == nullptr) throw std::runtime_error("cannot create '" + path.string() + "' (check that the directory exists and is writable)");
    std::string out = first_name;
    for (const std::string& name : channels) out += "," + name;
    out += '\n';
    bool ok = true;
    char number[32];
    auto put = [&](double v) {  // %.17g: round-trips every double
      const auto result = std::to_chars(number, number + sizeof number, v, std::chars_format::general, 17);
      out.append(number, result.ptr);
    };
    for (std::size_t r = 0; r < rows; ++r) {
      put(first(r));
      for (std::size_t c = 0; c < channels.size(); ++c) {
        out += ',';
        put(data[c * stride + r]);
      }
      out += '\n';
      if (out.size() > (1u << 20)) {
        ok = ok && std::fwrite(out.data(), 1, out.size(), file) == out.size();
        out.clear();
      }
    }
    ok = ok && std::fwrite(out.data(), 1, out.size(), file) == out.size();
    ok = (std::fclose(file) == 0) && ok;
    if (!ok) throw std::runtime_error("write error on '" + path.string() + "' (disk full?)");
  });
}

Signal read_signal_csv(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw std::runtime_error("signal CSV '" + path.string() + "': cannot open the file (check the path)");
  auto fail = [&](std::size_t line, const std::string& what) -> void {
    throw std::runtime_error("signal CSV '" + path.string() + "', line " + std::to_string(line) + ": " + what);
  };
  std::string line;
  std::size_t line_no = 0;
  auto split = [](const std::string& text) {
    std::vector<std::string> cells;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = text.find(',', start);
      std::string cell = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      while (!cell.empty() && (cell.back() == '\r' || cell.back() == ' ' || cell.back() == '"')) cell.pop_back();
      while (!cell.empty() && (cell.front() == ' ' || cell.front() == '"')) cell.erase(cell.begin());
      cells.push_back(cell);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    return cells;
  };
  std::vector<std::string> header;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    header = split(line);
    break;
  }
  if (header.empty()) throw std::runtime_error("signal CSV '" + path.string() + "' is empty: expected a header 't_s,<channel>...'");
  if (header[0] != "t_s" || header.size() < 2) fail(line_no, "header must be 't_s' followed by at least one channel column");
  Signal signal;
  signal.channels.assign(header.begin() + 1, header.end());
  std::vector<double> times;
  std::vector<std::vector<double>> columns(signal.channels.size());
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r" || line[0] == '#') continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != header.size())
      fail(line_no, "has " + std::to_string(cells.size()) + " cells but the header has " + std::to_string(header.size()) + " (truncated row?)");
    for (std::size_t c = 0; c < cells.size(); ++c) {
      double v = 0.0;
      const auto [end, ec] = std::from_chars(cells[c].data(), cells[c].data() + cells[c].size(), v);
      if (cells[c].empty() || ec != std::errc() || end != cells[c].data() + cells[c].size() || !std::isfinite(v))
        fail(line_no, "column " + std::to_string(c + 1) + " ('" + header[c] + "'): '" + cells[c] + "' is not a finite number");
      (c == 0 ? times : columns[c - 1]).push_back(v);
    }
  }
  if (times.size() < 2) throw std::runtime_error("signal CSV '" + path.string() + "' has fewer than 2 samples; the sample rate cannot be derived");
  const double dt = (times.back() - times.front()) / static_cast<double>(times.size() - 1);
  if (!(dt > 0.0)) throw std::runtime_error("signal CSV '" + path.string() + "': t_s must increase");
  for (std::size_t n = 0; n < times.size(); ++n)
    if (std::abs(times[n] - (times.front() + static_cast<double>(n) * dt)) > 1e-6 * dt)
      throw std::runtime_error("signal CSV '" + path.string() + "': sample " + std::to_string(n) + " at t_s = " + std::to_string(times[n]) +
                               " is off the uniform grid (dt = " + std::to_string(dt) + " s); resample to a uniform rate");
  signal.sample_rate_hz = 1.0 / dt;
  const double rounded = std::round(signal.sample_rate_hz);
  if (std::abs(rounded - signal.sample_rate_hz) < 1e-6 * rounded) signal.sample_rate_hz = rounded;
  signal.start_s = times.front();
  signal.samples = times.size();
  for (const auto& column : columns) signal.data.insert(signal.data.end(), column.begin(), column.end());
  return signal;
}

/// A RIFF/WAVE file whose data chunk declares more bytes than the file holds is truncated (libsndfile reads the
/// frames present and says nothing). Throws naming both sizes; other formats and a streaming header (size 0 or
/// 0xFFFFFFFF, written before the length was known) pass.
void check_wav_length(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  char id[4];
  unsigned char size_le[4];
  const auto u32 = [&] { return std::uint32_t(size_le[0]) | std::uint32_t(size_le[1]) << 8 | std::uint32_t(size_le[2]) << 16 | std::uint32_t(size_le[3]) << 24; };
  if (!in.read(id, 4) || std::string(id, 4) != "RIFF" || !in.read(reinterpret_cast<char*>(size_le), 4) || !in.read(id, 4) ||
      std::string(id, 4) != "WAVE")
    return;
  const std::uintmax_t file_bytes = fs::file_size(path);
  std::uintmax_t offset = 12;
  while (in.read(id, 4) && in.read(reinterpret_cast<char*>(size_le), 4)) {
    const std::uint32_t chunk = u32();
    offset += 8;
    if (std::string(id, 4) == "data") {
      if (chunk != 0 && chunk != 0xFFFFFFFFu && offset + chunk > file_bytes)
        throw std::runtime_error("audio file '" + path.string() + "' is truncated: its header declares " + std::to_string(chunk) +
                                 " bytes of samples, the file holds " + std::to_string(file_bytes - std::min(file_bytes, offset)) +
                                 " (" + std::to_string(file_bytes) + " bytes in all); copy the recording again");
      return;
    }
    offset += chunk + (chunk & 1u);  // chunks are padded to an even size
    if (offset > file_bytes) return;  // the header itself is cut: libsndfile reports it
    in.seekg(static_cast<std::streamoff>(offset));
  }
}

Signal read_signal_sndfile(const fs::path& path) {
  check_wav_length(path);
  SF_INFO info{};
  SNDFILE* file = sf_open(path.c_str(), SFM_READ, &info);
  if (file == nullptr)
    throw std::runtime_error("cannot read audio file '" + path.string() + "': " + sf_strerror(nullptr) + " (give a WAV/FLAC/AIFF or a .csv)");
  Signal signal;
  signal.sample_rate_hz = info.samplerate;
  signal.samples = static_cast<std::size_t>(info.frames);
  for (int c = 0; c < info.channels; ++c) signal.channels.push_back("channel" + std::to_string(c));
  std::vector<double> interleaved(signal.samples * static_cast<std::size_t>(info.channels));
  const sf_count_t read = sf_readf_double(file, interleaved.data(), info.frames);
  sf_close(file);
  if (read != info.frames)
    throw std::runtime_error("audio file '" + path.string() + "' is truncated: read " + std::to_string(read) + " of " + std::to_string(info.frames) + " frames");
  const std::size_t C = static_cast<std::size_t>(info.channels);
  signal.data.resize(interleaved.size());
  for (std::size_t n = 0; n < signal.samples; ++n)
    for (std::size_t c = 0; c < C; ++c) signal.data[c * signal.samples + n] = interleaved[n * C + c];
  return signal;
}

}  // namespace

void write_signal_wav(const fs::path& path, const Signal& signal) {
  const std::size_t C = signal.channels.size();
  if (C == 0) throw std::invalid_argument("write_signal_wav: the signal has no channels");
  if (signal.sample_rate_hz != std::round(signal.sample_rate_hz) || signal.sample_rate_hz < 1 || signal.sample_rate_hz > 2147483647.0)
    throw std::invalid_argument("write_signal_wav: sample rate " + std::to_string(signal.sample_rate_hz) + " Hz is not a whole number of Hz");
  write_file_atomically(path, [&](const fs::path& temp) {
    SF_INFO info{};
    info.samplerate = static_cast<int>(signal.sample_rate_hz);
    info.channels = static_cast<int>(C);
    info.format = SF_FORMAT_WAV | SF_FORMAT_FLOAT;
    SNDFILE* file = sf_open(temp.c_str(), SFM_WRITE, &info);
    if (file == nullptr) throw std::runtime_error("cannot create WAV '" + path.string() + "': " + sf_strerror(nullptr));
    // no PEAK chunk: libsndfile stamps it with the wall-clock time, so the same signal written twice differed
    sf_command(file, SFC_SET_ADD_PEAK_CHUNK, nullptr, SF_FALSE);
    constexpr std::size_t kFrames = 8192;
    std::vector<float> interleaved(kFrames * C);
    bool ok = true;
    for (std::size_t n0 = 0; n0 < signal.samples && ok; n0 += kFrames) {
      const std::size_t count = std::min(kFrames, signal.samples - n0);
      for (std::size_t n = 0; n < count; ++n)
        for (std::size_t c = 0; c < C; ++c) interleaved[n * C + c] = static_cast<float>(signal.channel(c)[n0 + n]);
      ok = sf_writef_float(file, interleaved.data(), static_cast<sf_count_t>(count)) == static_cast<sf_count_t>(count);
    }
    const std::string error = ok ? "" : sf_strerror(file);
    ok = (sf_close(file) == 0) && ok;
    if (!ok) throw std::runtime_error("write error on WAV '" + path.string() + "': " + error);
  });
}

void write_signal_csv(const fs::path& path, const Signal& signal) {
  write_table(path, "t_s", signal.channels, signal.samples, signal.data.data(), signal.samples,
              [&](std::size_t n) { return signal.time_s(n); });
}

void write_spectrum_csv(const fs::path& path, const Spectrum& spectrum) {
  write_table(path, "f_hz", spectrum.channels, spectrum.bins, spectrum.amplitude.data(), spectrum.bins,
              [&](std::size_t k) { return spectrum.frequency_hz(k); });
}

Signal read_signal(const fs::path& path) {
  if (!fs::exists(path)) throw std::runtime_error("recording '" + path.string() + "' does not exist (check the path)");
  return lower_extension(path) == ".csv" ? read_signal_csv(path) : read_signal_sndfile(path);
}

}  // namespace millsound::acoustics
