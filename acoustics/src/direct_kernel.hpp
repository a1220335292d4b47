// The `direct` method's inner loops (private to acoustics/src). Included by synthesis_direct.cpp (baseline
// ISA) and synthesis_direct_avx2.cpp (compiled with -mavx2 -mfma, chosen at run time when the CPU has them),
// each inside its own namespace MILLSOUND_DIRECT_ISA so the two compilations never mix (ODR).
#include <algorithm>
#include <cstddef>
#include <vector>

#include "synthesis_detail.hpp"

#ifndef MILLSOUND_DIRECT_ISA
#error "define MILLSOUND_DIRECT_ISA before including direct_kernel.hpp"
#endif

namespace millsound::acoustics::detail::MILLSOUND_DIRECT_ISA {

// out[j] (+)= sum_i pr_i Im T_i[j] + pi_i Re T_i[j] for j < count, with T_i = table + i L.
// MEM: 2 M table loads + 1 (or 2) output accesses per sample; FLOPS: 4 M per sample (2 M FMA).
template <int M, bool Accumulate>
inline void mix_fixed(double* __restrict out, const double* __restrict tr, const double* __restrict ti, std::size_t L,
                      std::size_t count, const double* pr, const double* pi) {
  double cr[M], ci[M];
  for (int i = 0; i < M; ++i) {
    cr[i] = pr[i];
    ci[i] = pi[i];
  }
  for (std::size_t j = 0; j < count; ++j) {
    double acc = 0.0;
    for (int i = 0; i < M; ++i) acc += cr[i] * ti[i * L + j] + ci[i] * tr[i * L + j];
    if constexpr (Accumulate) {
      out[j] += acc;
    } else {
      out[j] = acc;
    }
  }
}

template <bool Accumulate>
inline void mix(std::size_t m, double* __restrict out, const double* tr, const double* ti, std::size_t L, std::size_t count,
                const double* pr, const double* pi) {
  switch (m) {  // compile-time mode counts for the common tables (Table 1 has 6)
    case 1: return mix_fixed<1, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 2: return mix_fixed<2, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 3: return mix_fixed<3, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 4: return mix_fixed<4, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 5: return mix_fixed<5, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 6: return mix_fixed<6, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 7: return mix_fixed<7, Accumulate>(out, tr, ti, L, count, pr, pi);
    case 8: return mix_fixed<8, Accumulate>(out, tr, ti, L, count, pr, pi);
    default: break;
  }
  if constexpr (!Accumulate) std::fill(out, out + count, 0.0);
  for (std::size_t i = 0; i < m; ++i) {
    const double a = pr[i], b = pi[i];
    const double* __restrict r = tr + i * L;
    const double* __restrict q = ti + i * L;
    for (std::size_t j = 0; j < count; ++j) out[j] += a * q[j] + b * r[j];
  }
}

/// Adds every impact overlapping output block [b0, b1) to the signal (see synthesis_direct.cpp).
void direct_block(const DirectProblem& p, SampleIndex b0, SampleIndex b1) {
  constexpr SampleIndex kChunk = 256;  // table samples per chunk: 2 m x 256 x 8 B = 24 KB for 6 modes (L1)
  constexpr std::size_t kBatch = 16;   // impacts sharing one table chunk
  const std::size_t m = p.m, S = p.sensors;
  const SampleIndex L = p.table_length;
  const std::size_t k_lo = static_cast<std::size_t>(std::upper_bound(p.sample_of, p.sample_of + p.impacts, b0 - L) - p.sample_of);
  const std::size_t k_hi = static_cast<std::size_t>(std::lower_bound(p.sample_of, p.sample_of + p.impacts, b1) - p.sample_of);
  std::vector<double> g_re(kBatch * m), g_im(kBatch * m), scaled_re(m), scaled_im(m), mixed(static_cast<std::size_t>(kChunk));
  for (std::size_t kb = k_lo; kb < k_hi; kb += kBatch) {
    const std::size_t ke = std::min(k_hi, kb + kBatch);
    SampleIndex j_min = L, j_max = 0;  // table range this batch touches inside the block
    for (std::size_t k = kb; k < ke; ++k) {
      p.subsample->phasors(p.tau_of[k], &g_re[(k - kb) * m], &g_im[(k - kb) * m]);
      const SampleIndex lo = std::max<SampleIndex>(0, b0 - p.sample_of[k]);
      const SampleIndex hi = std::min(p.length_of[k], b1 - p.sample_of[k]);
      if (lo < hi) {
        j_min = std::min(j_min, lo);
        j_max = std::max(j_max, hi);
      }
    }
    for (SampleIndex c0 = (j_min / kChunk) * kChunk; c0 < j_max; c0 += kChunk) {
      const SampleIndex c1 = c0 + kChunk;
      for (std::size_t k = kb; k < ke; ++k) {
        const SampleIndex nk = p.sample_of[k];
        const SampleIndex lo = std::max({SampleIndex{0}, b0 - nk, c0});
        const SampleIndex hi = std::min({p.length_of[k], b1 - nk, c1});
        if (lo >= hi) continue;
        const std::size_t count = static_cast<std::size_t>(hi - lo);
        const double* tr = p.table_re + lo;
        const double* ti = p.table_im + lo;
        const double* gr = &g_re[(k - kb) * m];
        const double* gi = &g_im[(k - kb) * m];
        if (S == 1) {  // fold the amplitude into the phasors: one pass over the output
          const double a = p.amplitude[k];
          if (a == 0.0) continue;
          for (std::size_t i = 0; i < m; ++i) {
            scaled_re[i] = a * gr[i];
            scaled_im[i] = a * gi[i];
          }
          mix<true>(m, p.output + (nk + lo), tr, ti, static_cast<std::size_t>(L), count, scaled_re.data(), scaled_im.data());
        } else {  // mix the modes once, then one axpy per sensor   FLOPS: 2 per sensor and sample
          mix<false>(m, mixed.data(), tr, ti, static_cast<std::size_t>(L), count, gr, gi);
          for (std::size_t s = 0; s < S; ++s) {
            const double a = p.amplitude[k * S + s];
            if (a == 0.0) continue;
            double* __restrict y = p.output + s * p.samples + (nk + lo);
            const double* __restrict g = mixed.data();
            for (std::size_t j = 0; j < count; ++j) y[j] += a * g[j];
          }
        }
      }
    }
  }
}

}  // namespace millsound::acoustics::detail::MILLSOUND_DIRECT_ISA
