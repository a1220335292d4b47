// The `modal` method's inner loops (private to acoustics/src). Included by synthesis_modal.cpp (baseline ISA)
// and synthesis_modal_avx2.cpp (compiled with -mavx2 -mfma, chosen at run time when the CPU has both), each
// inside its own namespace MILLSOUND_SIMD_ISA so the two compilations never mix. Written with GCC/Clang
// vector types (2 doubles on the baseline, 4 with AVX) so the loops vectorise regardless of the cost model.
//
// Work per block of samples, for each batch of <= kModalBatch impacts (in time order):
//   1. grid position n_k and sub-sample offset tau_k of every impact (branch-free, vectorised over impacts);
//   2. the sensor-independent phasors g_ki = c_i e^{s_i tau_k} (no transcendental call: a table
//      c_i e^{s_i j h} at the nearest of L+1 points j h, h = dt/L, times short cos/sin series of
//      theta = omega_i r, |r| <= h/2, |theta| <= 0.03; vectorised over the modes, padded to 4 slots);
//   3. per tile of sensors (4 at a time, vectorised over sensors; or 1, vectorised over modes) the recursion
//      z[n] = w z[n-1] + sum_k a_ks g_ki with the tile's state in registers, each impact injected at its
//      sample.
// A uniform beta (Table 1) factors e^{-beta r} out of every mode: it multiplies the amplitude instead.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>
#include <vector>

#include "simd.hpp"
#include "synthesis_detail.hpp"


namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA {

constexpr std::size_t kModalBatch = 128;
constexpr std::size_t kPrefetchRows = 8;  // amplitude rows fetched ahead of the injection  // impacts per phasor batch: 2 x 128 x 8 slots x 8 B = 16 KB (L1)

struct ModalBatch {
  std::size_t count = 0;
  alignas(32) SampleIndex sample[kModalBatch];  // n_k
  alignas(32) double decay[kModalBatch];        // e^{-beta r_k} (uniform beta), else 1
  std::vector<double> g_re, g_im;               // [q * slots + i] = c_i e^{s_i tau_k} (/ e^{-beta r_k} if uniform)
  explicit ModalBatch(std::size_t slots) : g_re(kModalBatch * slots), g_im(kModalBatch * slots) {}
};

// Steps 1 and 2 for impacts [k, k + count). PS > 0: slot count fixed at compile time (4 or 8), 0: runtime.
template <int PS, bool Uniform>
void modal_phasors_fixed(const ModalPlan& p, std::size_t k, std::size_t count, ModalBatch& batch) {
  constexpr double kSnap = 1e-9;     // samples, as grid_position()
  constexpr double kShift = kRoundShift;
  const std::size_t P = PS > 0 ? static_cast<std::size_t>(PS) : p.slots;
  batch.count = count;
  alignas(32) double t[kModalBatch];
  alignas(32) double tau_r[kModalBatch];        // r = tau - j h, |r| <= h / 2
  alignas(32) std::int64_t entry[kModalBatch];  // j
  std::memcpy(t, p.t_s + k, count * sizeof(double));
  for (std::size_t q = count; q % kVec != 0; ++q) t[q] = t[count - 1];  // pad the last vector
  const VecI shift_bits = as_int(splat(kShift));
  for (std::size_t q = 0; q < count; q += kVec) {  // grid_position() without the libm ceil call (same result)
    const VecD pos = (vload(t + q) - p.start_s) * p.sample_rate_hz;
    const VecD shifted = pos - kSnap;
    const VecD nearest_shifted = shifted + kShift;
    const VecD nearest = nearest_shifted - kShift;
    const VecI up = nearest < shifted;  // -1 where nearest -> ceil needs +1
    const VecD n = up ? nearest + 1.0 : nearest;
    const VecI n_int = as_int(nearest_shifted) - shift_bits - up;
    std::memcpy(batch.sample + q, &n_int, sizeof n_int);
    const VecD tau = n > pos ? (n - pos) * p.dt_s : VecD{};
    const VecD j_shifted = tau * p.inv_step + kShift;
    VecD j = j_shifted - kShift;
    VecI j_int = as_int(j_shifted) - shift_bits;
    const VecI over = j > splat(p.last_entry);  // tau < dt, so only rounding can reach past L
    j = over ? splat(p.last_entry) : j;
    j_int = over ? p.last_entry_index - VecI{} : j_int;
    std::memcpy(entry + q, &j_int, sizeof j_int);
    const VecD r = tau - j * p.step_s;
    vstore(tau_r + q, r);
    if constexpr (Uniform) {  // e^{-beta r}: |beta r| <= beta h / 2 <= 1e-3, degree 4, error < 1e-17
      const VecD y = p.neg_beta0 * r;
      vstore(batch.decay + q, 1.0 + y * (1.0 + y * 0.5 * (1.0 + y * (1.0 / 3.0) * (1.0 + y * 0.25))));
    } else {
      vstore(batch.decay + q, splat(1.0));
    }
  }
  for (std::size_t q = 0; q < count; ++q) {
    const VecD r = splat(tau_r[q]);
    const double* tr = p.table_re + static_cast<std::size_t>(entry[q]) * P;
    const double* ti = p.table_im + static_cast<std::size_t>(entry[q]) * P;
    double* gr = batch.g_re.data() + q * P;
    double* gi = batch.g_im.data() + q * P;
    for (std::size_t i = 0; i < P; i += kVec) {  // FLOPS: 19 per slot (uniform beta)
      // cos/sin series of |theta| <= 0.03: errors theta^8/8! < 2e-17, theta^9/9! < 1e-19
      const VecD theta = vload(p.omega + i) * r, theta2 = theta * theta;
      VecD c = 1.0 - theta2 * (0.5 - theta2 * (1.0 / 24.0 - theta2 * (1.0 / 720.0)));
      VecD s = theta * (1.0 - theta2 * (1.0 / 6.0 - theta2 * (1.0 / 120.0 - theta2 * (1.0 / 5040.0))));
      if constexpr (!Uniform) {  // per-mode e^{-beta_i r}, |beta_i r| <= 1e-3
        const VecD y = vload(p.neg_beta + i) * r;
        const VecD d = 1.0 + y * (1.0 + y * 0.5 * (1.0 + y * (1.0 / 3.0) * (1.0 + y * 0.25)));
        c *= d;
        s *= d;
      }
      const VecD a = vload(tr + i), b = vload(ti + i);
      vstore(gr + i, a * c - b * s);
      vstore(gi + i, a * s + b * c);
    }
  }
}

inline void modal_phasors(const ModalPlan& p, std::size_t k, std::size_t count, ModalBatch& batch) {
  if (p.uniform_beta) {
    if (p.slots == 4) return modal_phasors_fixed<4, true>(p, k, count, batch);
    if (p.slots == 8) return modal_phasors_fixed<8, true>(p, k, count, batch);
    return modal_phasors_fixed<0, true>(p, k, count, batch);
  }
  if (p.slots == 4) return modal_phasors_fixed<4, false>(p, k, count, batch);
  if (p.slots == 8) return modal_phasors_fixed<8, false>(p, k, count, batch);
  return modal_phasors_fixed<0, false>(p, k, count, batch);
}

// ---- one-sensor tiles: state = P slots, vectorised over modes (PC = 4 or 8 at compile time) ----
template <int PC>
struct Single {
  static constexpr std::size_t kV = static_cast<std::size_t>(PC) / kVec;
  VecD zr[kV], zi[kV], wr[kV], wi[kV];
  Single(const ModalPlan& p, const double* state_re, const double* state_im) {
    for (std::size_t v = 0; v < kV; ++v) {
      zr[v] = vload(state_re + v * kVec);
      zi[v] = vload(state_im + v * kVec);
      wr[v] = vload(p.w_re + v * kVec);
      wi[v] = vload(p.w_im + v * kVec);
    }
  }
  void store(double* state_re, double* state_im) const {
    for (std::size_t v = 0; v < kV; ++v) {
      vstore(state_re + v * kVec, zr[v]);
      vstore(state_im + v * kVec, zi[v]);
    }
  }
  double output() const {  // sum_i Im z_i
    VecD y = zi[0];
    for (std::size_t v = 1; v < kV; ++v) y += zi[v];
    return hsum(y);
  }
  void step() {  // z <- w z   FLOPS: 6 per slot
    for (std::size_t v = 0; v < kV; ++v) {
      const VecD r = zr[v], im = zi[v];
      zr[v] = wr[v] * r - wi[v] * im;
      zi[v] = wr[v] * im + wi[v] * r;
    }
  }
  void inject(const double* a, double decay, const double* gr, const double* gi) {  // FLOPS: 4 per slot
    const VecD av = splat(a[0] * decay);
    for (std::size_t v = 0; v < kV; ++v) {
      zr[v] += av * vload(gr + v * kVec);
      zi[v] += av * vload(gi + v * kVec);
    }
  }
};

// ---- four-sensor tiles: state = M modes x 4 sensors, vectorised over sensors (PC = M = 1..8) ----
template <int PC>
struct Quad {
  static constexpr std::size_t kU = 4 / kVec;  // vectors per mode
  static constexpr std::size_t kM = static_cast<std::size_t>(PC);
  VecD zr[kM * kU], zi[kM * kU];
  const double *w_re, *w_im;
  Quad(const ModalPlan& p, const double* state_re, const double* state_im) : w_re(p.w_re), w_im(p.w_im) {
    for (std::size_t v = 0; v < kM * kU; ++v) {
      zr[v] = vload(state_re + v * kVec);
      zi[v] = vload(state_im + v * kVec);
    }
  }
  void store(double* state_re, double* state_im) const {
    for (std::size_t v = 0; v < kM * kU; ++v) {
      vstore(state_re + v * kVec, zr[v]);
      vstore(state_im + v * kVec, zi[v]);
    }
  }
  void output(double* y) const {  // y[s] = sum_i Im z_is, s < 4
    for (std::size_t u = 0; u < kU; ++u) {
      VecD sum = zi[u];
      for (std::size_t i = 1; i < kM; ++i) sum += zi[i * kU + u];
      vstore(y + u * kVec, sum);
    }
  }
  void step() {  // FLOPS: 6 per lane
    for (std::size_t i = 0; i < kM; ++i) {
      const VecD wr = splat(w_re[i]), wi = splat(w_im[i]);
      for (std::size_t u = 0; u < kU; ++u) {
        const std::size_t v = i * kU + u;
        const VecD r = zr[v], im = zi[v];
        zr[v] = wr * r - wi * im;
        zi[v] = wr * im + wi * r;
      }
    }
  }
  void inject(const double* a, double decay, const double* gr, const double* gi) {  // FLOPS: 4 per lane
    VecD av[kU];
    for (std::size_t u = 0; u < kU; ++u) av[u] = vload(a + u * kVec) * decay;
    for (std::size_t i = 0; i < kM; ++i) {
      const VecD g_re = splat(gr[i]), g_im = splat(gi[i]);
      for (std::size_t u = 0; u < kU; ++u) {
        zr[i * kU + u] += av[u] * g_re;
        zi[i * kU + u] += av[u] * g_im;
      }
    }
  }
};

// ---- runtime shape (more than 8 modes): plain loops over the state in memory ----
template <int W>
struct Generic {
  double *zr, *zi;
  const double *w_re, *w_im;
  std::size_t slots;
  Generic(const ModalPlan& p, double* state_re, double* state_im, std::size_t tile_slots)
      : zr(state_re), zi(state_im), w_re(p.w_re), w_im(p.w_im), slots(tile_slots) {}
  void output(double* y) const {
    for (int s = 0; s < W; ++s) y[s] = zi[s];
    for (std::size_t i = 1; i < slots; ++i)
      for (int s = 0; s < W; ++s) y[s] += zi[i * W + static_cast<std::size_t>(s)];
  }
  void step() {
    for (std::size_t i = 0; i < slots; ++i)
      for (int s = 0; s < W; ++s) {
        const std::size_t l = i * W + static_cast<std::size_t>(s);
        const double r = zr[l], im = zi[l];
        zr[l] = w_re[i] * r - w_im[i] * im;
        zi[l] = w_re[i] * im + w_im[i] * r;
      }
  }
  void inject(const double* a, double decay, const double* gr, const double* gi) {
    for (std::size_t i = 0; i < slots; ++i)
      for (int s = 0; s < W; ++s) {
        zr[i * W + static_cast<std::size_t>(s)] += a[s] * decay * gr[i];
        zi[i * W + static_cast<std::size_t>(s)] += a[s] * decay * gi[i];
      }
  }
};

// Writes (or adds) the W outputs of a tile at sample n.
template <int W, bool Accumulate>
inline void write_output(const ModalPlan& p, const ModalTile& tile, SampleIndex n, const double* y) {
  double* out = p.output + tile.sensor0 * p.samples + static_cast<std::size_t>(n);
  for (int s = 0; s < W; ++s) {
    if constexpr (Accumulate) {
      out[static_cast<std::size_t>(s) * p.samples] += y[s];
    } else {
      out[static_cast<std::size_t>(s) * p.samples] = y[s];
    }
  }
}

// The three phases of a tile, for any of the state types above (W sensors).
template <int W, class State>
struct TileRun {
  // Step 3 over one batch: advances from n_cur to each impact's sample, writing the outputs it passes, and
  // injects it; ends with the state at the last impact's sample (its output not yet written).
  static void batch(const ModalPlan& p, const ModalTile& tile, State& st, const ModalBatch& batch, std::size_t k, SampleIndex n_cur) {
    const std::size_t stride = p.slots;
    const double* amplitude = p.amplitude + k * p.sensors + tile.sensor0;
    double y[W];
    for (std::size_t q = 0; q < batch.count; ++q) {
      const SampleIndex nq = batch.sample[q];
      for (; n_cur < nq; ++n_cur) {
        output(st, y);
        write_output<W, false>(p, tile, n_cur, y);
        st.step();
      }
      const double* a = amplitude + q * p.sensors;  // 0 where delta < threshold: injecting it is cheaper than a branch
      if (q + kPrefetchRows < batch.count) __builtin_prefetch(a + kPrefetchRows * p.sensors);  // rows stream from L3/DRAM
      const double* gr = batch.g_re.data() + q * stride;
      const double* gi = batch.g_im.data() + q * stride;
      st.inject(a, batch.decay[q], gr, gi);
    }
  }
  // Advances from n_cur to n_last writing samples [n_cur, n_last]; the state ends at n_last.
  static void finish(const ModalPlan& p, const ModalTile& tile, State& st, SampleIndex n_cur, SampleIndex n_last) {
    double y[W];
    for (; n_cur < n_last; ++n_cur) {
      output(st, y);
      write_output<W, false>(p, tile, n_cur, y);
      st.step();
    }
    output(st, y);
    write_output<W, false>(p, tile, n_last, y);
  }
  // Pass 2: y[n] += sum_i Im(w_i^{n - n0 + 1} C_i) over [n0, n1), C = the carried state (updated).
  static void ringdown(const ModalPlan& p, const ModalTile& tile, State& st, SampleIndex n0, SampleIndex n1) {
    double y[W];
    for (SampleIndex n = n0; n < n1; ++n) {
      st.step();
      output(st, y);
      write_output<W, true>(p, tile, n, y);
    }
  }
  static void output(const State& st, double* y) {
    if constexpr (requires { st.output(y); }) {
      st.output(y);
    } else {
      y[0] = st.output();
    }
  }
};

// Runs f(state, TileRun) with the tile's state type; the state is loaded from and stored back to the lanes.
template <class F>
void with_tile(const ModalPlan& p, const ModalTile& tile, double* state_re, double* state_im, F&& f) {
  auto run = [&]<int W, class State>(State&& st) {
    f(st, TileRun<W, std::remove_cvref_t<State>>{});
    if constexpr (requires { st.store(state_re, state_im); }) st.store(state_re, state_im);
  };
  if (tile.width == 1) {
    switch (tile.slots) {
      case 4: return run.template operator()<1>(Single<4>(p, state_re, state_im));
      case 8: return run.template operator()<1>(Single<8>(p, state_re, state_im));
      default: return run.template operator()<1>(Generic<1>(p, state_re, state_im, tile.slots));
    }
  }
  switch (tile.slots) {
    case 1: return run.template operator()<4>(Quad<1>(p, state_re, state_im));
    case 2: return run.template operator()<4>(Quad<2>(p, state_re, state_im));
    case 3: return run.template operator()<4>(Quad<3>(p, state_re, state_im));
    case 4: return run.template operator()<4>(Quad<4>(p, state_re, state_im));
    case 5: return run.template operator()<4>(Quad<5>(p, state_re, state_im));
    case 6: return run.template operator()<4>(Quad<6>(p, state_re, state_im));
    case 7: return run.template operator()<4>(Quad<7>(p, state_re, state_im));
    case 8: return run.template operator()<4>(Quad<8>(p, state_re, state_im));
    default: return run.template operator()<4>(Generic<4>(p, state_re, state_im, tile.slots));
  }
}

/// Pass 1 over samples [n0, n1) with impacts [k0, k1) (all in those samples) from state z (all lanes,
/// updated to the state at n1 - 1); writes the block's local signal.
void modal_block(const ModalPlan& p, SampleIndex n0, SampleIndex n1, std::size_t k0, std::size_t k1, double* z_re,
                 double* z_im) {
  ModalBatch batch(p.slots);
  SampleIndex n_cur = n0;
  for (std::size_t k = k0; k < k1; k += kModalBatch) {
    const std::size_t count = std::min(kModalBatch, k1 - k);
    modal_phasors(p, k, count, batch);
    for (std::size_t t = 0; t < p.tiles; ++t) {
      const ModalTile& tile = p.tile[t];
      with_tile(p, tile, z_re + tile.lane0, z_im + tile.lane0, [&](auto& st, auto run) { run.batch(p, tile, st, batch, k, n_cur); });
    }
    n_cur = batch.sample[count - 1];
  }
  for (std::size_t t = 0; t < p.tiles; ++t) {
    const ModalTile& tile = p.tile[t];
    with_tile(p, tile, z_re + tile.lane0, z_im + tile.lane0, [&](auto& st, auto run) { run.finish(p, tile, st, n_cur, n1 - 1); });
  }
}

/// Pass 2: adds the ring-down of the carried state c (all lanes, updated) over samples [n0, n1).
void modal_ringdown(const ModalPlan& p, SampleIndex n0, SampleIndex n1, double* c_re, double* c_im) {
  for (std::size_t t = 0; t < p.tiles; ++t) {
    const ModalTile& tile = p.tile[t];
    with_tile(p, tile, c_re + tile.lane0, c_im + tile.lane0, [&](auto& st, auto run) { run.ringdown(p, tile, st, n0, n1); });
  }
}

}  // namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA
