#pragma once
// Wall-clock time of the run phases (steady clock; summary.json wall_s), private to drum/src.
#include <chrono>

namespace millsound::drum {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

}  // namespace millsound::drum
