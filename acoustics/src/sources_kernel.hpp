// Source preparation kernel (private to acoustics/src): amplitude law, sensor distance and delta(x) (Eqs. 1-2)
// for one chunk of impacts, in one vectorised pass (no libm call in the common case). Included by sources.cpp
// (baseline ISA) and sources_avx2.cpp (AVX2 + FMA, chosen at run time), each inside its own namespace
// detail::MILLSOUND_SIMD_ISA. Agrees with prepare_sources_reference (model.hpp's functions with std::exp,
// std::pow, std::remainder, std::hypot) to a few ulp; tests/acoustics checks it.
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstddef>
#include <numbers>

#include "simd.hpp"
#include "synthesis_detail.hpp"

namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA {

// The chunk's columns padded to whole vectors (the pad repeats the last impact; its results are dropped).
struct PaddedColumn {
  alignas(32) double v[kSourceChunk];
  void load(const double* src, std::size_t count) {
    std::copy(src, src + count, v);
    for (std::size_t q = count; q % kVec != 0; ++q) v[q] = src[count - 1];
  }
};

// x wrapped to [-period/2, period/2] when |x| > period/2 (std::remainder's result up to the rounding of
// n * period; exact with FMA), else x itself, bit for bit.
inline VecD wrap_periodic(VecD x, double period, double inv_period) {
  const VecD n = round_nearest(x * inv_period);
  const VecD wrapped = x - n * period;
  const VecD magnitude = x < 0.0 ? -x : x;
  return magnitude > 0.5 * period ? wrapped : x;
}

/// amplitude[q * sensors + s] = scale(impact q) * delta(x_qs), 0 where delta < threshold; returns that count.
std::size_t source_amplitudes(const SourcePlan& p, const SourceChunk& chunk, double* amplitude) {
  const std::size_t count = chunk.count, S = p.sensors;
  if (count == 0) return 0;
  alignas(32) double scale[kSourceChunk];
  alignas(32) double delta[kSourceChunk];          // delta per impact, for the current sensor
  alignas(32) double exponents[kSourceChunk];     // -alpha x per impact, for the current sensor
  alignas(32) double amplitude_row[kSourceChunk];  // scale delta per impact, for the current sensor
  PaddedColumn vn, other;
  vn.load(chunk.vn_mps, count);
  switch (p.law) {  // u_max / u_max,ref (model.hpp amplitude_scale)
    case AmplitudeLaw::peak_force: {
      // F = F_peak from the list, else Hertz F(v) = F(1 m/s) v^{6/5} = F(1 m/s) e^{1.2 ln v}
      other.load(chunk.peak_force_N, count);
      for (std::size_t q = 0; q < count; q += kVec) {
        const VecD v = vload(vn.v + q), given = vload(other.v + q);
        const VecD hertz = p.body_force_at_1mps_N * vexp(1.2 * vlog(v));
        vstore(scale + q, (given > 0.0 ? given : hertz) / p.reference_force_N);
      }
      for (std::size_t q = 0; q < count; ++q)  // v outside the normal range of vlog/vexp: libm
        if (!(other.v[q] > 0.0) && !(vn.v[q] >= 1e-300 && vn.v[q] <= 1e250))
          scale[q] = p.body_force_at_1mps_N * std::pow(vn.v[q], 1.2) / p.reference_force_N;
      break;
    }
    case AmplitudeLaw::energy:
    case AmplitudeLaw::sqrt_energy: {
      other.load(chunk.energy_J, count);
      for (std::size_t q = 0; q < count; q += kVec) {
        const VecD v = vload(vn.v + q), given = vload(other.v + q);
        const VecD ratio = (given > 0.0 ? given : 0.5 * p.body_mass_kg * v * v) / p.reference_energy_J;
        if (p.law == AmplitudeLaw::energy) {
          vstore(scale + q, ratio);
        } else {
          vstore(scale + q, vsqrt(ratio));
        }
      }
      break;
    }
  }

  PaddedColumn t, theta, axial;
  t.load(chunk.t_s, count);
  theta.load(chunk.theta_rad, count);
  axial.load(chunk.axial_m, count);
  PaddedColumn& x = vn;  // reused for the plate columns
  PaddedColumn& y = other;
  bool plate_loaded = false;
  constexpr double kTwoPi = 2.0 * std::numbers::pi, kInvTwoPi = 1.0 / kTwoPi;
  const double inv_period = p.period_m > 0.0 ? 1.0 / p.period_m : 0.0;
  std::size_t skipped = 0;
  for (std::size_t s = 0; s < S; ++s) {
    const Sensor& sensor = p.sensor[s];
    if (sensor.mount == SensorMount::plate && !plate_loaded) {
      x.load(chunk.x_m, count);
      y.load(chunk.y_m, count);
      plate_loaded = true;
    }
    VecI out_of_range = VecI{}, far_count = VecI{};
    for (std::size_t q = 0; q < count; q += kVec) {
      VecD distance;
      if (sensor.mount == SensorMount::plate) {
        const VecD dx = vload(x.v + q) - sensor.x_m, dy = vload(y.v + q) - sensor.y_m;
        distance = vsqrt(dx * dx + dy * dy);
      } else {  // shell geodesic (model.hpp shell_distance); lab mounts add the drum angle at the impact time
        VecD dtheta = vload(theta.v + q);
        if (sensor.mount == SensorMount::lab) dtheta = dtheta + drum_angle(vload(t.v + q), p.omega_rad_per_s, p.drum_angle0_rad);
        dtheta = dtheta - sensor.theta_rad;
        const VecD arc = p.radius_m * wrap_periodic(dtheta, kTwoPi, kInvTwoPi);
        VecD dz = vload(axial.v + q) - sensor.axial_m;
        if (p.period_m > 0.0) dz = wrap_periodic(dz, p.period_m, inv_period);
        distance = vsqrt(arc * arc + dz * dz);
      }
      const VecD exponent = -p.alpha_per_m * distance;  // Eq. 1: delta = e^{-alpha x}
      vstore(exponents + q, exponent);
      const VecI in_range = exponent >= -708.0;
      out_of_range |= ~in_range;  // beyond vexp's range (x > 708 / alpha, ~51 m by default) or NaN: see below
      const VecD d = vexp(in_range ? exponent : VecD{});
      vstore(delta + q, d);
      const VecI far = d < p.delta_threshold;
      vstore(amplitude_row + q, far ? VecD{} : vload(scale + q) * d);
      far_count -= far;  // far = -1 where true
    }
    std::int64_t far_pairs = 0;
    for (std::size_t l = 0; l < kVec; ++l) far_pairs += far_count[l];
    for (std::size_t q = count; q % kVec != 0; ++q) far_pairs -= delta[q] < p.delta_threshold ? 1 : 0;  // padding
    bool any_out_of_range = false;
    for (std::size_t l = 0; l < kVec; ++l) any_out_of_range |= out_of_range[l] != 0;
    if (any_out_of_range) {
      for (std::size_t q = 0; q < count; ++q) {
        if (exponents[q] >= -708.0) continue;
        const double d = std::exp(exponents[q]);  // the vector pass used e^0 = 1 here
        const bool far = d < p.delta_threshold;
        far_pairs += (far ? 1 : 0) - (delta[q] < p.delta_threshold ? 1 : 0);
        amplitude_row[q] = far ? 0.0 : scale[q] * d;
      }
    }
    skipped += static_cast<std::size_t>(far_pairs);
    if (S == 1) {
      std::copy_n(amplitude_row, count, amplitude);
    } else {
      for (std::size_t q = 0; q < count; ++q) amplitude[q * S + s] = amplitude_row[q];
    }
  }
  return skipped;
}

}  // namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA
