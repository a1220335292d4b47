// Method dispatch, the plain reference implementation of Eq. 3, and helpers shared by the methods.
#include "millsound/acoustics/synthesis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <stdexcept>

#include <tbb/parallel_for.h>

#if defined(__linux__)
#include <sys/mman.h>
#include <unistd.h>
#endif

#include "millsound/acoustics/signal_io.hpp"
#include "synthesis_detail.hpp"

namespace millsound::acoustics {
namespace detail {

ModeArrays::ModeArrays(std::span<const Mode> modes) : m(modes.size()) {
  for (const Mode& mode : modes) {
    s_re.push_back(-mode.beta_per_s);
    s_im.push_back(2.0 * std::numbers::pi * mode.f_hz);
    c_re.push_back(mode.amplitude_pa * std::cos(mode.phase_rad));
    c_im.push_back(mode.amplitude_pa * std::sin(mode.phase_rad));
  }
}

SubSampleExp::SubSampleExp(const ModeArrays& modes, double sample_rate_hz) : modes_(modes) {
  const double dt = 1.0 / sample_rate_hz;
  double max_s_dt = 0.0;
  for (std::size_t i = 0; i < modes.m; ++i) max_s_dt = std::max(max_s_dt, std::hypot(modes.s_re[i], modes.s_im[i]) * dt);
  uniform_beta_ = std::all_of(modes.s_re.begin(), modes.s_re.end(), [&](double v) { return v == modes.s_re[0]; });
  s_re0_ = modes.m > 0 ? modes.s_re[0] : 0.0;
  table_size_ = std::max<std::size_t>(1, static_cast<std::size_t>(std::ceil(max_s_dt / 2e-3)));
  step_s_ = dt / static_cast<double>(table_size_);
  inv_step_ = 1.0 / step_s_;
  table_re_.resize(table_size_ * modes.m);
  table_im_.resize(table_size_ * modes.m);
  for (std::size_t j = 0; j < table_size_; ++j)
    for (std::size_t i = 0; i < modes.m; ++i) {
      const std::complex<double> e =
          std::complex<double>(modes.c_re[i], modes.c_im[i]) *
          std::exp(std::complex<double>(modes.s_re[i], modes.s_im[i]) * (static_cast<double>(j) * step_s_));
      table_re_[j * modes.m + i] = e.real();
      table_im_[j * modes.m + i] = e.imag();
    }
}

void SubSampleExp::phasors(double tau_s, double* __restrict out_re, double* __restrict out_im) const {
  const std::size_t m = modes_.m;
  const double position = tau_s * inv_step_;
  std::size_t j = position > 0.0 ? static_cast<std::size_t>(position) : 0;
  if (j >= table_size_) j = table_size_ - 1;
  const double r = tau_s - static_cast<double>(j) * step_s_;  // |s r| <= 2e-3 (slightly more at the clamp)
  const double* __restrict tr = table_re_.data() + j * m;
  const double* __restrict ti = table_im_.data() + j * m;
  const double* __restrict sr = modes_.s_re.data();
  const double* __restrict si = modes_.s_im.data();
  if (uniform_beta_) {
    // e^{s_i r} = e^{-beta r} (cos w_i r + i sin w_i r): one real Taylor factor per impact, and per mode
    // cos/sin Taylor polynomials of |theta| <= 2e-3 (errors theta^6/720, theta^7/5040 < 1e-19). FLOPS ~ 17/mode
    const double y = s_re0_ * r;
    const double decay = 1.0 + y * (1.0 + y * 0.5 * (1.0 + y * (1.0 / 3.0) * (1.0 + y * 0.25)));
    for (std::size_t i = 0; i < m; ++i) {
      const double theta = si[i] * r, theta2 = theta * theta;
      const double c = decay * (1.0 - theta2 * (0.5 - theta2 * (1.0 / 24.0)));
      const double sn = decay * theta * (1.0 - theta2 * (1.0 / 6.0 - theta2 * (1.0 / 120.0)));
      out_re[i] = tr[i] * c - ti[i] * sn;
      out_im[i] = tr[i] * sn + ti[i] * c;
    }
    return;
  }
  for (std::size_t i = 0; i < m; ++i) {  // independent across modes: vectorised
    const double xr = sr[i] * r, xi = si[i] * r;
    // Horner for 1 + x(1 + x/2(1 + x/3(1 + x/4))): FLOPS ~ 24
    double qr = 1.0 + xr * 0.25, qi = xi * 0.25;
    double pr = 1.0 + (xr * qr - xi * qi) * (1.0 / 3.0), pi = (xr * qi + xi * qr) * (1.0 / 3.0);
    qr = 1.0 + (xr * pr - xi * pi) * 0.5;
    qi = (xr * pi + xi * pr) * 0.5;
    pr = 1.0 + xr * qr - xi * qi;
    pi = xr * qi + xi * qr;
    out_re[i] = tr[i] * pr - ti[i] * pi;
    out_im[i] = tr[i] * pi + ti[i] * pr;
  }
}

}  // namespace detail

namespace detail {

void prefault(void* data, std::size_t bytes) {
#if defined(__linux__)
  constexpr std::size_t kMinBytes = 256 * 1024;  // smaller buffers come from the heap, already mapped
  constexpr int kPopulateWrite = 23;             // MADV_POPULATE_WRITE (linux/mman.h), absent from older headers
  if (data == nullptr || bytes < kMinBytes) return;
  const auto page = static_cast<std::uintptr_t>(sysconf(_SC_PAGESIZE));
  const auto begin = (reinterpret_cast<std::uintptr_t>(data) + page - 1) & ~(page - 1);
  const auto end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(page - 1);
  if (end > begin) (void)madvise(reinterpret_cast<void*>(begin), end - begin, kPopulateWrite);  // EINVAL: older kernel
#else
  (void)data;
  (void)bytes;
#endif
}

Signal empty_signal(const SourceTerms& sources, const SampleGrid& grid) {
  Signal signal;
  signal.sample_rate_hz = grid.sample_rate_hz;
  signal.start_s = grid.start_s;
  signal.samples = grid.samples;
  signal.channels = sources.sensor_names;
  assign_prefaulted(signal.data, grid.samples * sources.sensors(), 0.0);
  return signal;
}

}  // namespace detail

Signal synthesise_reference(const SourceTerms& sources, std::span<const Mode> modes, const SampleGrid& grid,
                            double window_s) {
  Signal signal = detail::empty_signal(sources, grid);
  const std::size_t S = sources.sensors();
  tbb::parallel_for(std::size_t{0}, S, [&](std::size_t s) {
    double* y = signal.channel(s);
    for (std::size_t k = 0; k < sources.impacts(); ++k) {
      const double a = sources.amplitude[k * S + s];
      if (a == 0.0) continue;
      const detail::GridPosition position = detail::grid_position(sources.t_s[k], grid);
      for (std::int64_t n = std::max<std::int64_t>(0, position.n); n < static_cast<std::int64_t>(grid.samples); ++n) {
        const double tau = position.tau_s + static_cast<double>(n - position.n) / grid.sample_rate_hz;
        if (!(tau < window_s)) break;
        double sum = 0.0;
        for (const Mode& mode : modes)  // Eq. 2: u_max e^{-beta t} sin(2 pi f t + phi)
          sum += mode.amplitude_pa * std::exp(-mode.beta_per_s * tau) *
                 std::sin(2.0 * std::numbers::pi * mode.f_hz * tau + mode.phase_rad);
        y[n] += a * sum;  // Eq. 3 with delta(x) and the amplitude law folded into a
      }
    }
  });
  return signal;
}

std::vector<double> modal_impulse_response(std::span<const Mode> modes, double sample_rate_hz, std::size_t samples) {
  std::vector<double> h(samples, 0.0);
  for (std::size_t j = 0; j < samples; ++j) {
    const double t = static_cast<double>(j) / sample_rate_hz;
    for (const Mode& mode : modes)
      h[j] += mode.amplitude_pa * std::exp(-mode.beta_per_s * t) * std::sin(2.0 * std::numbers::pi * mode.f_hz * t + mode.phase_rad);
  }
  return h;
}

std::vector<double> load_response(const AcousticsConfig& config) {
  const Signal recording = read_signal(config.response_path);
  if (recording.channels.empty() || recording.samples == 0)
    throw std::runtime_error("response file '" + config.response_path.string() + "' holds no samples");
  if (std::abs(recording.sample_rate_hz - config.sample_rate_hz) > 1e-6 * config.sample_rate_hz)
    throw std::runtime_error("response file '" + config.response_path.string() + "' is sampled at " +
                             std::to_string(recording.sample_rate_hz) + " Hz but acoustics.sample_rate_hz = " +
                             std::to_string(config.sample_rate_hz) + " Hz: resample the response or change the rate");
  return std::vector<double>(recording.channel(0), recording.channel(0) + recording.samples);
}

Signal synthesise(const ImpactList& impacts, const AcousticsConfig& config, SourceTerms* sources_out,
                  double* wall_time_s) {
  config.validate();
  std::vector<double> response;
  if (config.method == SynthesisMethod::response) response = load_response(config);
  const auto start = std::chrono::steady_clock::now();
  SourceTerms sources = prepare_sources(impacts, config);
  const SampleGrid grid = signal_grid(sources, config);
  Signal signal;
  switch (config.method) {
    case SynthesisMethod::modal: signal = synthesise_modal(sources, config.modes, grid); break;
    case SynthesisMethod::direct: signal = synthesise_direct(sources, config.modes, grid, config.direct_window_s); break;
    case SynthesisMethod::response: signal = synthesise_response(sources, response, grid); break;
  }
  if (wall_time_s != nullptr) *wall_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (sources_out != nullptr) *sources_out = std::move(sources);
  return signal;
}

double relative_l2_error(const Signal& a, const Signal& reference) {
  if (a.samples != reference.samples || a.channels.size() != reference.channels.size() || a.data.size() != reference.data.size())
    throw std::invalid_argument("relative_l2_error: signals differ in shape (" + std::to_string(a.channels.size()) + "x" +
                                std::to_string(a.samples) + " vs " + std::to_string(reference.channels.size()) + "x" +
                                std::to_string(reference.samples) + ")");
  double diff = 0.0, norm = 0.0;
  for (std::size_t i = 0; i < a.data.size(); ++i) {
    const double d = a.data[i] - reference.data[i];
    diff += d * d;
    norm += reference.data[i] * reference.data[i];
  }
  if (norm == 0.0) return diff == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
  return std::sqrt(diff / norm);
}

}  // namespace millsound::acoustics
