#pragma once
// Signal and spectrum files: WAV (libsndfile) and CSV with full double precision. Every write is atomic.
#include <filesystem>

#include "millsound/acoustics/signal.hpp"
#include "millsound/acoustics/spectrum.hpp"

namespace millsound::acoustics {

/// WAV, 32-bit float, one channel per sensor, at the (integer) sample rate. Values are pressures in Pa written
/// as-is (no normalisation; float WAV allows |x| > 1, players clip it when listening).
void write_signal_wav(const std::filesystem::path& path, const Signal& signal);
/// CSV: header `t_s,<channel>...`, one row per sample, %.17g.
void write_signal_csv(const std::filesystem::path& path, const Signal& signal);
/// CSV: header `f_hz,<channel>...`, one row per bin, amplitudes in Pa, %.17g.
void write_spectrum_csv(const std::filesystem::path& path, const Spectrum& spectrum);
/// Reads a recording: `.wav`/`.flac`/`.aiff`... via libsndfile (float formats as stored, integer PCM scaled to
/// +-1 full scale), or `.csv` with header `t_s,<channel>...` (uniform time step, which gives the rate).
/// Throws std::runtime_error naming the file (and line/column for CSV) on unreadable or malformed input.
Signal read_signal(const std::filesystem::path& path);

}  // namespace millsound::acoustics
