#pragma once
// Synthesis of the AE signal P(x, t) = eps delta(x) sum_i u_i(t) (Eq. 3) summed over impacts, three ways:
//   modal    exact: per mode and sensor a complex one-pole recursion z[n] = e^{s dt} z[n-1] + injections,
//            s = -beta + i 2 pi f, each impact injected with its exact sub-sample phase e^{s tau};
//            signal = sum_i Im z_i. Cost O(samples x modes x sensors + impacts x modes x (1 + sensors)): the
//            phasors once per impact for all sensors (table + short series, no libm call), 2 FMA per mode
//            and sensor to inject them.
//   direct   the paper's formulation: each impact adds its modes over a truncation window from a
//            precomputed table e^{s j dt}; cost O(impacts x modes x window samples (+ sensors)).
//   response an arbitrary impulse response convolved with the impact train (FFTW overlap-add); sub-sample
//            impact times via 16 phases of band-limited shifted responses (timing error <= dt/32); exact for
//            on-grid impacts.
// Every method is deterministic for any thread count (TBB over sensors / blocks, fixed-order sums).
#include <cstddef>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/impacts.hpp"
#include "millsound/acoustics/signal.hpp"

namespace millsound::acoustics {

/// Impacts reduced to what synthesis needs, sorted by time: per impact and sensor the factor
/// a = scale(impact) * delta(x_impact,sensor) multiplying the Table-1 modes (0 where delta < threshold).
struct SourceTerms {
  std::vector<double> t_s;                 // impact times, ascending [s]
  std::vector<double> amplitude;           // [impact * sensors + sensor], dimensionless
  std::vector<std::string> sensor_names;
  std::size_t impacts_in_list = 0;         // rows in the input list
  std::size_t impacts_used = 0;            // rows kept (counted filter, finite) = t_s.size()
  std::size_t pairs_skipped_far = 0;       // (impact, sensor) pairs with delta < delta_threshold

  std::size_t sensors() const { return sensor_names.size(); }
  std::size_t impacts() const { return t_s.size(); }
};

/// Time axis of a synthesised signal.
struct SampleGrid {
  double start_s = 0.0;
  double sample_rate_hz = 1e5;
  std::size_t samples = 0;
};

/// Builds the source terms: filters (counted_only), amplitude law, sensor distances, delta threshold.
/// O(impacts x sensors) in one vectorised pass plus an O(impacts) sort when the list is not in time order.
SourceTerms prepare_sources(const ImpactList& impacts, const AcousticsConfig& config);

/// Plain reference of prepare_sources (std::sort, model.hpp's laws with std::exp/std::pow per pair; for
/// tests): the same impacts in the same order, amplitudes equal to a few ulp.
SourceTerms prepare_sources_reference(const ImpactList& impacts, const AcousticsConfig& config);

/// The grid from config.start_s/end_s (NaN = first impact / last impact + tail_s), at config.sample_rate_hz.
SampleGrid signal_grid(const SourceTerms& sources, const AcousticsConfig& config);

/// Exact modal recursion (default method). Impacts before the grid start contribute their ring-down.
Signal synthesise_modal(const SourceTerms& sources, std::span<const Mode> modes, const SampleGrid& grid);

/// Paper's direct sum with a truncation window [s]; window_s = infinity gives the exact signal.
Signal synthesise_direct(const SourceTerms& sources, std::span<const Mode> modes, const SampleGrid& grid,
                         double window_s);

/// Impulse response h (h[j] = signal of a unit source j samples after the impact) convolved with the train.
Signal synthesise_response(const SourceTerms& sources, std::span<const double> response, const SampleGrid& grid);

/// Plain reference: Eq. 3 evaluated term by term with std::exp / std::sin (slow; for tests).
Signal synthesise_reference(const SourceTerms& sources, std::span<const Mode> modes, const SampleGrid& grid,
                            double window_s = std::numeric_limits<double>::infinity());

/// The modes' response to one reference impact at distance 0 sampled on j = 0..samples-1 (for `response`
/// inputs and tests): h[j] = sum_i A_i e^{-beta_i j dt} sin(2 pi f_i j dt + phi_i).
std::vector<double> modal_impulse_response(std::span<const Mode> modes, double sample_rate_hz,
                                           std::size_t samples);

/// The impulse response a `response` synthesis convolves with: channel 0 of config.response_path, which must hold
/// samples at config.sample_rate_hz. Throws std::runtime_error naming the file otherwise (a scene checks it at
/// load time, before a run's first step, through this same function).
std::vector<double> load_response(const AcousticsConfig& config);

/// Runs the configured method end to end (prepare, grid, synthesise; loads config.response_path for
/// `response`). wall_time_s, if given, receives the wall time of the synthesis step alone.
Signal synthesise(const ImpactList& impacts, const AcousticsConfig& config, SourceTerms* sources_out = nullptr,
                  double* wall_time_s = nullptr);

/// Relative L2 difference ||a - b|| / ||b|| over all channels (b the reference); throws on shape mismatch.
double relative_l2_error(const Signal& a, const Signal& reference);

}  // namespace millsound::acoustics
