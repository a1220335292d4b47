#pragma once
// A sampled multi-channel signal (one channel per sensor), the output of synthesis and input of spectra.
#include <cstddef>
#include <string>
#include <vector>

namespace millsound::acoustics {

/// Uniformly sampled signal; sample n of every channel is at time start_s + n / sample_rate_hz.
struct Signal {
  double sample_rate_hz = 0.0;          // [Hz]
  double start_s = 0.0;                 // time of sample 0 [s]
  std::size_t samples = 0;              // samples per channel
  std::vector<std::string> channels;    // channel (sensor) names
  std::vector<double> data;             // channel-major: data[c * samples + n], acoustic pressure [Pa]

  double* channel(std::size_t c) { return data.data() + c * samples; }
  const double* channel(std::size_t c) const { return data.data() + c * samples; }
  double time_s(std::size_t n) const { return start_s + static_cast<double>(n) / sample_rate_hz; }
};

}  // namespace millsound::acoustics
