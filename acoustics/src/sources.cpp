// Impact list -> source terms: counted filter, time order, amplitude law (Eq. 2's u_max scaling) and the
// spatial attenuation delta(x) of Eq. 1 for every (impact, sensor) pair.
#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_reduce.h>

#include "millsound/acoustics/model.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics {

SourceTerms prepare_sources(const ImpactList& impacts, const AcousticsConfig& config) {
  if (config.sensors.empty())
    throw std::invalid_argument("acoustics.sensors is empty: add at least one sensor to synthesise a signal");
  const std::size_t rows = impacts.size();
  if (impacts.vn_mps.size() != rows || impacts.theta_rad.size() != rows || impacts.axial_m.size() != rows ||
      impacts.x_m.size() != rows || impacts.y_m.size() != rows || impacts.energy_J.size() != rows ||
      impacts.peak_force_N.size() != rows || impacts.counted.size() != rows)
    throw std::invalid_argument("ImpactList columns differ in length: fill every column for every row");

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
      const double drum_angle = geometry.drum_angle0_rad + geometry.omega_rad_per_s * t;  // lab = drum + this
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
                                      impacts.theta_rad[i] + drum_angle - sensor.theta_rad,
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
  grid.samples = static_cast<std::size_t>(std::floor((end - grid.start_s) * grid.sample_rate_hz + 1e-9)) + 1;
  return grid;
}

}  // namespace millsound::acoustics
