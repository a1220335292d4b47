#pragma once
// Shared pieces of the synthesis methods (private to acoustics/src).
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdint>
#include <span>
#include <vector>

#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/synthesis.hpp"

namespace millsound::acoustics::detail {

using SampleIndex = std::int64_t;  // signed: impacts before the grid start have negative sample indices

/// Populates the pages of [data, data + bytes) for writing with one madvise(MADV_POPULATE_WRITE) call
/// (Linux >= 5.14; elsewhere, or for small ranges, nothing) instead of one page fault per 4 KB page on first
/// touch: on virtual machines a fault can cost ~20 us, more than computing the data the page holds.
void prefault(void* data, std::size_t bytes);

/// v.assign(n, value) with the new buffer prefaulted.
template <class T>
void assign_prefaulted(std::vector<T>& v, std::size_t n, T value = T{}) {
  v.clear();
  v.reserve(n);
  prefault(v.data(), n * sizeof(T));
  v.assign(n, value);
}

/// A zero signal on `grid` with one channel per sensor of `sources`.
Signal empty_signal(const SourceTerms& sources, const SampleGrid& grid);

/// First sample at or after t_k and the sub-sample offset tau = t_n - t_k in [0, dt). An impact within 1e-9
/// of a sample of a grid point (<= 1e-14 s at 100 kHz, far below any physical timing) is put on that point,
/// so times written as n/fs land on sample n despite the rounding of (t - t0) fs (Eq. 2 jumps at onset).
struct GridPosition {
  SampleIndex n;
  double tau_s;
};

inline GridPosition grid_position(double t_s, const SampleGrid& grid) {
  constexpr double kSnap = 1e-9;  // samples
  const double p = (t_s - grid.start_s) * grid.sample_rate_hz;  // fractional sample position
  const double n = std::ceil(p - kSnap);
  return {static_cast<SampleIndex>(n), n > p ? (n - p) / grid.sample_rate_hz : 0.0};
}

/// grid_position with a precomputed sample period (a multiply instead of a divide; same to ~1 ulp).
inline GridPosition grid_position(double t_s, double start_s, double sample_rate_hz, double dt_s) {
  constexpr double kSnap = 1e-9;  // samples, as above
  const double p = (t_s - start_s) * sample_rate_hz;
  const double n = std::ceil(p - kSnap);
  return {static_cast<SampleIndex>(n), n > p ? (n - p) * dt_s : 0.0};
}

/// Modes as structure-of-arrays for the hot loops: s_i = -beta_i + i 2 pi f_i and c_i = A_i e^{i phi_i},
/// so that u_i(tau) = Im(c_i e^{s_i tau}) (Eq. 2).
struct ModeArrays {
  std::size_t m = 0;
  std::vector<double> s_re, s_im, c_re, c_im;
  explicit ModeArrays(std::span<const Mode> modes);
};

/// e^{s_i tau} for tau in [0, dt) for every mode, exact to ~1e-16: a table of e^{s_i j dt/L} (std::exp per
/// entry) times a degree-4 Taylor polynomial of e^{s_i r}, r = tau - j dt/L. L is chosen so |s_i| dt/L <= 2e-3,
/// hence the truncation error |x|^5/120 <= 2.7e-16. Cost per impact and mode: 5 complex multiplies, or
/// ~17 flops when all modes share one beta (then e^{-beta r} is one real factor and cos/sin are short series).
class SubSampleExp {
 public:
  SubSampleExp(const ModeArrays& modes, double sample_rate_hz);
  /// out_re[i] + i out_im[i] = c_i e^{s_i tau}.
  void phasors(double tau_s, double* out_re, double* out_im) const;

 private:
  const ModeArrays& modes_;
  bool uniform_beta_ = false;  // every mode has the same beta (Table 1): cheaper factorised form
  double s_re0_ = 0.0;         // -beta when uniform
  std::size_t table_size_ = 1;
  double step_s_ = 0.0, inv_step_ = 0.0;
  std::vector<double> table_re_, table_im_;  // [j * m + i] = c_i e^{s_i j step}
};

/// Everything the direct method's block kernel reads (see synthesis_direct.cpp and direct_kernel.hpp).
struct DirectProblem {
  std::size_t m = 0, sensors = 0, impacts = 0, samples = 0;
  SampleIndex table_length = 0;                 // L: entries per mode in the decay tables
  const double* table_re = nullptr;             // [i * L + j] = Re e^{s_i j dt}
  const double* table_im = nullptr;
  const SampleIndex* sample_of = nullptr;       // first sample of each impact (ascending)
  const SampleIndex* length_of = nullptr;       // window length of each impact in samples
  const double* tau_of = nullptr;               // sub-sample offset of each impact [s]
  const double* amplitude = nullptr;            // [impact * sensors + sensor]
  const SubSampleExp* subsample = nullptr;
  double* output = nullptr;                     // channel-major signal data
};

/// One group of W = 4 or 1 sensors the modal recursion runs together (its state: slots x W lanes).
struct ModalTile {
  std::size_t sensor0 = 0, width = 1;  // sensors [sensor0, sensor0 + width)
  std::size_t slots = 0;               // modes per sensor in the state (W = 1: padded to a multiple of 4)
  std::size_t lane0 = 0;               // first lane of the tile in the state vectors
};

/// Everything the modal method's kernels read (see synthesis_modal.cpp and modal_kernel.hpp).
struct ModalPlan {
  std::size_t slots = 0;     // modes padded to a multiple of 4 (padding: zero phasors, w = 1)
  std::size_t sensors = 0, samples = 0;
  double start_s = 0.0, sample_rate_hz = 0.0, dt_s = 0.0;
  bool uniform_beta = false;  // one beta for every mode: e^{-beta r} is one real factor per impact
  double neg_beta0 = 0.0;     // -beta when uniform
  // Sub-sample phasor table, entries j = 0..L at j h (h = dt / L): [j * slots + i] = c_i e^{s_i j h}.
  const double *table_re = nullptr, *table_im = nullptr;
  double step_s = 0.0, inv_step = 0.0, last_entry = 0.0;  // h, 1/h, L
  std::int64_t last_entry_index = 0;                      // L
  const double *omega = nullptr, *neg_beta = nullptr;     // per slot: Im s_i = 2 pi f_i, Re s_i = -beta_i
  const double *w_re = nullptr, *w_im = nullptr;          // per slot: e^{s_i dt}
  const double* t_s = nullptr;                            // impact times (sources)
  const double* amplitude = nullptr;                      // [impact * sensors + sensor]
  std::size_t tiles = 0;
  const ModalTile* tile = nullptr;
  double* output = nullptr;  // channel-major signal data
};

/// Everything the source preparation kernel reads per chunk of impacts (see sources.cpp, sources_kernel.hpp).
struct SourcePlan {
  AmplitudeLaw law = AmplitudeLaw::peak_force;
  double reference_force_N = 1.0, reference_energy_J = 1.0;  // of the impact Table 1 is calibrated for
  double body_mass_kg = 0.0, body_force_at_1mps_N = 0.0;     // of the impacting ball: F(v) = this v^{6/5}
  double alpha_per_m = 0.0, delta_threshold = 0.0;
  double radius_m = 0.0, period_m = 0.0, drum_angle0_rad = 0.0, omega_rad_per_s = 0.0;
  std::size_t sensors = 0;
  const Sensor* sensor = nullptr;
};

/// One chunk of <= kSourceChunk impacts as contiguous columns.
struct SourceChunk {
  std::size_t count = 0;
  const double *t_s, *theta_rad, *axial_m, *x_m, *y_m, *vn_mps, *energy_J, *peak_force_N;
};
constexpr std::size_t kSourceChunk = 256;

namespace baseline {
void direct_block(const DirectProblem& problem, SampleIndex b0, SampleIndex b1);
void modal_block(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, std::size_t k0, std::size_t k1, double* z_re, double* z_im);
void modal_ringdown(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, double* c_re, double* c_im);
std::size_t source_amplitudes(const SourcePlan& plan, const SourceChunk& chunk, double* amplitude);
}
namespace avx2 {
void direct_block(const DirectProblem& problem, SampleIndex b0, SampleIndex b1);
void modal_block(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, std::size_t k0, std::size_t k1, double* z_re, double* z_im);
void modal_ringdown(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, double* c_re, double* c_im);
std::size_t source_amplitudes(const SourcePlan& plan, const SourceChunk& chunk, double* amplitude);
bool available();  // compiled in, supported by this CPU, and MILLSOUND_NO_AVX2 unset
}

}  // namespace millsound::acoustics::detail
