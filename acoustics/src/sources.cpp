// Impact list -> source terms: counted filter, time order, amplitude law (Eq. 2's u_max scaling) and the
// spatial attenuation delta(x) of Eq. 1 for every (impact, sensor) pair.
//   prepare_sources            the fast path: O(K) bucket sort by time (exactly the (t, row) order of a
//                              comparison sort), then one vectorised pass per chunk of impacts in list order
//                              (sources_kernel.hpp, no libm call in the common case), then the rows are put
//                              in time order (skipped when the list is already in time order, as a DEM writes).
//   prepare_sources_reference  the plain version (std::sort, model.hpp's functions per pair); tests compare.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdint>
#include <functional>
#include <limits>
#include <numeric>
#include <stdexcept>
#include <utility>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "millsound/acoustics/model.hpp"
#include "millsound/acoustics/synthesis.hpp"
#include "synthesis_detail.hpp"

#define MILLSOUND_SIMD_ISA baseline
#include "sources_kernel.hpp"
#undef MILLSOUND_SIMD_ISA

namespace millsound::acoustics {
namespace {

void check_columns(const ImpactList& impacts, const AcousticsConfig& config) {
  if (config.sensors.empty())
    throw std::invalid_argument("acoustics.sensors is empty: add at least one sensor to synthesise a signal");
  const std::size_t rows = impacts.size();
  if (impacts.vn_mps.size() != rows || impacts.theta_rad.size() != rows || impacts.axial_m.size() != rows ||
      impacts.x_m.size() != rows || impacts.y_m.size() != rows || impacts.energy_J.size() != rows ||
      impacts.peak_force_N.size() != rows || impacts.counted.size() != rows)
    throw std::invalid_argument("ImpactList columns differ in length: fill every column for every row");
}

// Positions 0..n-1 sorted by (t[position], position), as std::sort on those pairs would give, in O(n) for
// any spread-out set of times: a stable counting pass into ~n/4 buckets over [t_min, t_max] (bucket index
// floor((t - t_min) B / (t_max - t_min)) is monotone in t, so the buckets are in time order; 32-bit counts
// stay in L2), then each bucket sorted (insertion sort keeps the position order of equal times; large
// buckets: std::sort on (t, position)). 32-bit positions: the temporaries are 5 bytes per impact, since on
// a VM their first-touch page faults cost more than the sort.
std::vector<std::size_t> time_order(const double* t, std::size_t n) {
  std::vector<std::size_t> order;
  detail::assign_prefaulted(order, n);
  if (n == 0) return order;
  const auto [lo, hi] = std::minmax_element(t, t + n);
  const double t_min = *lo, span = *hi - *lo;
  const std::size_t buckets = std::max<std::size_t>(1, n / 4);
  const double per_bucket = static_cast<double>(buckets) / span;
  if (!(span > 0.0) || !std::isfinite(per_bucket) || n > std::numeric_limits<std::uint32_t>::max()) {
    std::vector<std::pair<double, std::size_t>> keyed(n);  // all equal, a span too small to divide, or huge
    for (std::size_t i = 0; i < n; ++i) keyed[i] = {t[i], i};
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
    return order;
  }
  auto bucket = [&](double x) { return std::min(buckets - 1, static_cast<std::size_t>((x - t_min) * per_bucket)); };
  std::vector<std::uint32_t> next(buckets + 1, 0);  // counts, then the next free slot of each bucket
  for (std::size_t i = 0; i < n; ++i) ++next[bucket(t[i]) + 1];
  for (std::size_t b = 0; b < buckets; ++b) next[b + 1] += next[b];
  std::vector<std::uint32_t> sorted;
  detail::assign_prefaulted(sorted, n);
  for (std::size_t i = 0; i < n; ++i) sorted[next[bucket(t[i])]++] = static_cast<std::uint32_t>(i);  // next[b] -> end of b
  constexpr std::ptrdiff_t kInsertionMax = 32;
  auto before = [&](std::uint32_t a, std::uint32_t b) { return t[a] < t[b] || (t[a] == t[b] && a < b); };
  auto first = sorted.begin();
  for (std::size_t b = 0; b < buckets; ++b) {
    const auto last = sorted.begin() + static_cast<std::ptrdiff_t>(next[b]);
    if (last - first > kInsertionMax) {
      std::sort(first, last, before);
    } else if (first != last) {
      for (auto it = first + 1; it < last; ++it)  // stable: moves only past larger t
        for (auto j = it; j > first && t[*j] < t[*(j - 1)]; --j) std::iter_swap(j, j - 1);
    }
    first = last;
  }
  for (std::size_t i = 0; i < n; ++i) order[i] = sorted[i];
  return order;
}

}  // namespace

SourceTerms prepare_sources(const ImpactList& impacts, const AcousticsConfig& config) {
  check_columns(impacts, config);
  const std::size_t rows = impacts.size(), sensors = config.sensors.size();
  SourceTerms sources;
  sources.impacts_in_list = rows;
  for (const Sensor& sensor : config.sensors) sources.sensor_names.push_back(sensor.name);

  // Kept rows (all rows unless counted_only drops some), checked finite. `kept` is built only when rows
  // are dropped: large temporaries cost more in first-touch page faults than their contents cost to compute.
  std::size_t used = 0;
  bool in_time_order = true;
  double last_t = 0.0;
  for (std::size_t i = 0; i < rows; ++i) {
    if (config.counted_only && impacts.counted[i] == 0) continue;
    if (!std::isfinite(impacts.t_s[i]) || !std::isfinite(impacts.vn_mps[i]))
      throw std::invalid_argument("impact row " + std::to_string(i) + " has a non-finite t_s or vn_mps");
    if (used > 0 && impacts.t_s[i] < last_t) in_time_order = false;
    last_t = impacts.t_s[i];
    ++used;
  }
  std::vector<std::size_t> kept;  // kept rows in list order (empty = every row)
  if (used < rows) {
    kept.reserve(used);
    for (std::size_t i = 0; i < rows; ++i)
      if (!(config.counted_only && impacts.counted[i] == 0)) kept.push_back(i);
  }
  sources.impacts_used = used;

  // Rows in (t, row) order, the total order of prepare_sources_reference: row_of[k] (empty = list order).
  std::vector<std::size_t> row_of;
  if (!in_time_order) {
    if (kept.empty()) {
      row_of = time_order(impacts.t_s.data(), used);
    } else {
      std::vector<double> kept_t(used);
      for (std::size_t q = 0; q < used; ++q) kept_t[q] = impacts.t_s[kept[q]];
      row_of = time_order(kept_t.data(), used);
      for (std::size_t& r : row_of) r = kept[r];
    }
  } else if (!kept.empty()) {
    row_of = std::move(kept);
  }

  const AmplitudeReference reference = amplitude_reference(config);
  detail::SourcePlan plan;
  plan.law = config.amplitude_law;
  plan.reference_force_N = reference.peak_force_N;
  plan.reference_energy_J = reference.energy_J;
  plan.body_mass_kg = reference.body_mass_kg;
  plan.body_force_at_1mps_N = reference.body_force_at_1mps_N;
  plan.alpha_per_m = config.alpha_per_m;
  plan.delta_threshold = config.delta_threshold;
  plan.radius_m = config.geometry.radius_m;
  plan.period_m = config.geometry.length_m;
  plan.drum_angle0_rad = config.geometry.drum_angle0_rad;
  plan.omega_rad_per_s = config.geometry.omega_rad_per_s;
  plan.sensors = sensors;
  plan.sensor = config.sensors.data();
  const bool avx2 = detail::avx2::available();
  bool plate = false, shell = false;  // some sensor measures in the plate plane / on the shell
  for (const Sensor& sensor : config.sensors) {
    plate |= sensor.mount == SensorMount::plate;
    shell |= sensor.mount != SensorMount::plate;
  }
  // Columns the kernel reads (the others are never gathered).
  const std::vector<double>* columns[8] = {&impacts.t_s, &impacts.theta_rad, &impacts.axial_m, &impacts.x_m,
                                           &impacts.y_m, &impacts.vn_mps, &impacts.energy_J, &impacts.peak_force_N};
  const bool needed[8] = {true, shell, shell, plate, plate, true, config.amplitude_law != AmplitudeLaw::peak_force,
                          config.amplitude_law == AmplitudeLaw::peak_force};

  detail::assign_prefaulted(sources.t_s, used);
  detail::assign_prefaulted(sources.amplitude, used * sensors);
  const std::size_t chunks = (used + detail::kSourceChunk - 1) / detail::kSourceChunk;
  // Integer counts: the reduction is exact, so its order cannot change the result.
  sources.pairs_skipped_far = tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, chunks, 8), std::size_t{0},
                                                   [&](const tbb::blocked_range<std::size_t>& range, std::size_t skipped) {
    double gathered[8][detail::kSourceChunk];
    for (std::size_t c = range.begin(); c != range.end(); ++c) {
      const std::size_t k0 = c * detail::kSourceChunk, count = std::min(detail::kSourceChunk, used - k0);
      const double* column[8];
      for (int j = 0; j < 8; ++j) {
        if (row_of.empty()) {  // list order: the columns are read in place
          column[j] = columns[j]->data() + k0;
        } else if (needed[j]) {  // gathered through the time order
          const double* from = columns[j]->data();
          for (std::size_t q = 0; q < count; ++q) gathered[j][q] = from[row_of[k0 + q]];
          column[j] = gathered[j];
        } else {
          column[j] = gathered[5];  // never read (any valid column)
        }
      }
      std::copy_n(column[0], count, sources.t_s.data() + k0);
      detail::SourceChunk chunk;
      chunk.count = count;
      chunk.t_s = column[0];
      chunk.theta_rad = column[1];
      chunk.axial_m = column[2];
      chunk.x_m = column[3];
      chunk.y_m = column[4];
      chunk.vn_mps = column[5];
      chunk.energy_J = column[6];
      chunk.peak_force_N = column[7];
      double* out = sources.amplitude.data() + k0 * sensors;
      skipped += avx2 ? detail::avx2::source_amplitudes(plan, chunk, out) : detail::baseline::source_amplitudes(plan, chunk, out);
    }
    return skipped;
  }, std::plus<>());
  return sources;
}

SourceTerms prepare_sources_reference(const ImpactList& impacts, const AcousticsConfig& config) {
  check_columns(impacts, config);
  const std::size_t rows = impacts.size();

  SourceTerms sources;
  sources.impacts_in_list = rows;
  for (const Sensor& sensor : config.sensors) sources.sensor_names.push_back(sensor.name);

  std::vector<std::size_t> order;  // rows in time order, ties in list order
  order.reserve(rows);
  bool in_time_order = true;
  for (std::size_t i = 0; i < rows; ++i) {
    if (config.counted_only && impacts.counted[i] == 0) continue;
    if (!std::isfinite(impacts.t_s[i]) || !std::isfinite(impacts.vn_mps[i]))
      throw std::invalid_argument("impact row " + std::to_string(i) + " has a non-finite t_s or vn_mps");
    if (!order.empty() && impacts.t_s[i] < impacts.t_s[order.back()]) in_time_order = false;
    order.push_back(i);
  }
  if (!in_time_order) {  // a DEM writes in time order; other lists are sorted by the total order (t, row)
    std::vector<std::pair<double, std::size_t>> keyed(order.size());
    for (std::size_t k = 0; k < order.size(); ++k) keyed[k] = {impacts.t_s[order[k]], order[k]};
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t k = 0; k < order.size(); ++k) order[k] = keyed[k].second;
  }

  const std::size_t used = order.size();
  const std::size_t sensors = config.sensors.size();
  sources.impacts_used = used;
  sources.t_s.resize(used);
  sources.amplitude.assign(used * sensors, 0.0);
  const AmplitudeReference reference = amplitude_reference(config);
  const Geometry& geometry = config.geometry;
  // Integer counts: the reduction is exact, so its order cannot change the result.
  sources.pairs_skipped_far = tbb::parallel_reduce(tbb::blocked_range<std::size_t>(0, used, 1024), std::size_t{0},
                                                   [&](const tbb::blocked_range<std::size_t>& range, std::size_t skipped) {
    for (std::size_t k = range.begin(); k != range.end(); ++k) {
      const std::size_t i = order[k];
      const double t = impacts.t_s[i];
      sources.t_s[k] = t;
      const double scale =
          amplitude_scale(config.amplitude_law, reference, impacts.vn_mps[i], impacts.energy_J[i], impacts.peak_force_N[i]);
      const double lab_minus_drum = drum_angle(t, geometry.omega_rad_per_s, geometry.drum_angle0_rad);  // lab = drum + this
      for (std::size_t s = 0; s < sensors; ++s) {
        const Sensor& sensor = config.sensors[s];
        double distance = 0.0;
        switch (sensor.mount) {
          case SensorMount::shell:
            distance = shell_distance(geometry.radius_m, geometry.length_m, impacts.theta_rad[i] - sensor.theta_rad,
                                      impacts.axial_m[i] - sensor.axial_m);
            break;
          case SensorMount::lab:
            distance = shell_distance(geometry.radius_m, geometry.length_m,
                                      impacts.theta_rad[i] + lab_minus_drum - sensor.theta_rad,
                                      impacts.axial_m[i] - sensor.axial_m);
            break;
          case SensorMount::plate:
            distance = std::hypot(impacts.x_m[i] - sensor.x_m, impacts.y_m[i] - sensor.y_m);
            break;
        }
        const double delta = spatial_attenuation(config.alpha_per_m, distance);  // Eq. 1
        if (delta < config.delta_threshold) {
          ++skipped;
        } else {
          sources.amplitude[k * sensors + s] = scale * delta;
        }
      }
    }
    return skipped;
  }, std::plus<>());
  return sources;
}

SampleGrid signal_grid(const SourceTerms& sources, const AcousticsConfig& config) {
  SampleGrid grid;
  grid.sample_rate_hz = config.sample_rate_hz;
  const bool any = !sources.t_s.empty();
  grid.start_s = std::isfinite(config.start_s) ? config.start_s : (any ? sources.t_s.front() : 0.0);
  const double end = std::isfinite(config.end_s) ? config.end_s
                                                 : (any ? sources.t_s.back() : grid.start_s) + config.tail_s;
  if (!(end >= grid.start_s))
    throw std::invalid_argument("acoustics.end_s (" + std::to_string(end) + " s) is before the signal start (" +
                                std::to_string(grid.start_s) + " s): set end_s later or leave it unset");
  // Samples at start + n/fs for n = 0 .. floor((end - start) fs) (1e-9 absorbs rounding of an exact end).
  const double samples = std::floor((end - grid.start_s) * grid.sample_rate_hz + 1e-9) + 1.0;
  const double sensors = static_cast<double>(std::max<std::size_t>(1, config.sensors.size()));
  if (!(samples * sensors <= kMaxSignalValues)) {
    char text[320];
    std::snprintf(text, sizeof text,
                  "the signal window %.6g s to %.6g s at %.6g Hz is %.4g samples x %.0f sensor(s) = %.3g values, above the "
                  "limit of %.3g (%.3g GB in memory); shorten the window (synth --start/--end, a run's time.record_s) or "
                  "lower acoustics.sample_rate_hz",
                  grid.start_s, end, grid.sample_rate_hz, samples, sensors, samples * sensors, kMaxSignalValues, 8e-9 * kMaxSignalValues);
    throw std::invalid_argument(text);
  }
  grid.samples = static_cast<std::size_t>(samples);
  return grid;
}

}  // namespace millsound::acoustics
