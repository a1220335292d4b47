#pragma once
// The pair sweep: particle-particle contacts of one slab (pair_slab), in batches whose contact law is the
// variant's evaluator (V::Law, contact.hpp), and the plain pair pass of setup_forces, colour by colour.
// Layout and the colouring that makes the scatter deterministic: engine_state.hpp.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine_state.hpp"
#include "variant.hpp"

namespace millsound::kernels {

/// A batch of touching pairs, structure of arrays, small enough for L1 (on the stack of pair_slab). The pair
/// pass runs in three loops per batch: (1) distance test of list entries, appending the touching ones;
/// (2) gather of both particles' velocities and the springs into the batch, then the contact law over the
/// batch (contiguous arrays, no stores to particles: the compiler vectorises it); (3) scatter of forces and
/// torques to i and j in batch order (fixed order: deterministic for any thread count).
struct PairBatch {
  static constexpr int kSize = 128;   // contacts per batch (~15 KB of doubles)
  static constexpr int kChunk = 64;   // list entries tested per distance chunk (flush before it could overflow)
  ParticleIndex i[kSize], j[kSize];
  PairIndex k[kSize];
  double dx[kSize], dy[kSize], dz[kSize], rsq[kSize];
  double vx[kSize], vy[kSize], vz[kSize];  // v_i - v_j
  double lx[kSize], ly[kSize], lz[kSize];  // R_i w_i + R_j w_j
  double ax[kSize], ay[kSize], az[kSize];  // w_i - w_j
  double hx[kSize], hy[kSize], hz[kSize];  // tangential spring in, updated spring out
  double ri[kSize], rj[kSize], reff[kSize], meff[kSize];
  double fx[kSize], fy[kSize], fz[kSize];
  double tix[kSize], tiy[kSize], tiz[kSize], tjx[kSize], tjy[kSize], tjz[kSize];
  double ratio[kSize];
  std::uint32_t law[kSize];  // per-particle materials only: the pair's law, EngineState::pair_laws[law]
};

/// The contact law of batch entry m: the engine's one pair law, or (per-particle materials) that of its pair of
/// materials.
template <class V>
MILLSOUND_HOT_INLINE const typename V::Law::Params& batch_pair_law(const EngineState& s, const PairBatch& b, int m,
                                                                   const typename V::Law::Params& law) {
  if constexpr (V::materials) {
    return s.pair_laws[b.law[m]];
  } else {
    (void)s, (void)b, (void)m;
    return law;
  }
}

/// Loops (2) and (3) of the pair pass on the `count` contacts of batch b.
template <class V>
MILLSOUND_HOT_CLONES void flush_pair_batch(EngineState& s, PairBatch& b, int count, std::size_t& contacts, double& max_ratio,
                             ParticleIndex& worst) {
  ParticleArrays& p = s.p;
  const double* __restrict pvx = p.vx.data();
  const double* __restrict pvy = p.vy.data();
  const double* __restrict pvz = p.vz.data();
  const double* __restrict pwx = p.wx.data();
  const double* __restrict pwy = p.wy.data();
  const double* __restrict pwz = p.wz.data();
  const double* __restrict radius = p.radius.data();
  const double* __restrict mass = p.mass.data();
  double* __restrict history = s.nl.history.data();
  const double mono_r = s.mono_radius;
  const double mono_reff = effective_radius(s.mono_radius, s.mono_radius);
  const double mono_meff = effective_mass(s.mono_mass, s.mono_mass);
  // (2a) gather (MEM: 12 doubles of i and j, 3 of the spring)
  for (int m = 0; m < count; ++m) {
    const ParticleIndex i = b.i[m], j = b.j[m];
    const double ri = V::polydisperse ? radius[i] : mono_r, rj = V::polydisperse ? radius[j] : mono_r;
    b.ri[m] = ri;
    b.rj[m] = rj;
    if constexpr (V::polydisperse) {
      b.reff[m] = effective_radius(ri, rj);
      b.meff[m] = effective_mass(mass[i], mass[j]);
    }
    if constexpr (V::materials)
      b.law[m] = static_cast<std::uint32_t>(p.material[i]) * static_cast<std::uint32_t>(s.material_count) + p.material[j];
    b.vx[m] = pvx[i] - pvx[j];
    b.vy[m] = pvy[i] - pvy[j];
    b.vz[m] = pvz[i] - pvz[j];
    if constexpr (V::tangential_history) {
      b.lx[m] = pwx[i] * ri + pwx[j] * rj;
      b.ly[m] = pwy[i] * ri + pwy[j] * rj;
      b.lz[m] = pwz[i] * ri + pwz[j] * rj;
      const double* h = history + 3 * b.k[m];
      b.hx[m] = h[0];
      b.hy[m] = h[1];
      b.hz[m] = h[2];
    }
    if constexpr (V::rolling_friction) {
      b.ax[m] = pwx[i] - pwx[j];
      b.ay[m] = pwy[i] - pwy[j];
      b.az[m] = pwz[i] - pwz[j];
    }
  }
  // (2b) the contact law over the batch: contiguous in, contiguous out (Hertz-Mindlin: FLOPS ~ 90 + 4 sqrt +
  // 2 div each)
  const typename V::Law::Params law = s.pair_law;
  const double dt = s.dt;
  const double mono_inv_r = 1.0 / s.mono_radius;
MILLSOUND_IVDEP
  for (int m = 0; m < count; ++m) {
    const double dist = std::sqrt(b.rsq[m]);
    const double inv_dist = 1.0 / dist;
    ContactGeometry g;
    g.normal = {b.dx[m] * inv_dist, b.dy[m] * inv_dist, b.dz[m] * inv_dist};
    g.overlap_m = b.ri[m] + b.rj[m] - dist;
    g.radius_i_m = b.ri[m];
    g.radius_j_m = b.rj[m];
    g.effective_radius_m = V::polydisperse ? b.reff[m] : mono_reff;
    g.effective_mass_kg = V::polydisperse ? b.meff[m] : mono_meff;
    g.relative_velocity_m_s = {b.vx[m], b.vy[m], b.vz[m]};
    if constexpr (V::tangential_history) g.lever_angular_m_s = {b.lx[m], b.ly[m], b.lz[m]};
    if constexpr (V::rolling_friction) g.relative_angular_rad_s = {b.ax[m], b.ay[m], b.az[m]};
    Vec3 h;
    if constexpr (V::tangential_history) h = {b.hx[m], b.hy[m], b.hz[m]};
    const ContactResult c = evaluate_contact<V>(batch_pair_law<V>(s, b, m, law), g, h, dt);
    if constexpr (V::tangential_history) {
      b.hx[m] = h.x;
      b.hy[m] = h.y;
      b.hz[m] = h.z;
    }
    b.fx[m] = c.force_i_n.x;
    b.fy[m] = c.force_i_n.y;
    b.fz[m] = c.force_i_n.z;
    if constexpr (V::tangential_history || V::rolling_friction) {
      b.tix[m] = c.torque_i_n_m.x;
      b.tiy[m] = c.torque_i_n_m.y;
      b.tiz[m] = c.torque_i_n_m.z;
      b.tjx[m] = c.torque_j_n_m.x;
      b.tjy[m] = c.torque_j_n_m.y;
      b.tjz[m] = c.torque_j_n_m.z;
    }
    b.ratio[m] = V::polydisperse ? g.overlap_m / std::min(b.ri[m], b.rj[m]) : g.overlap_m * mono_inv_r;
  }
  // (3) scatter in batch order (MEM: 6 doubles of i and of j read and written, the spring written)
  double* __restrict fx = p.fx.data();
  double* __restrict fy = p.fy.data();
  double* __restrict fz = p.fz.data();
  double* __restrict tx = p.tx.data();
  double* __restrict ty = p.ty.data();
  double* __restrict tz = p.tz.data();
  for (int m = 0; m < count; ++m) {
    const ParticleIndex i = b.i[m], j = b.j[m];
    fx[i] += b.fx[m];
    fy[i] += b.fy[m];
    fz[i] += b.fz[m];
    fx[j] -= b.fx[m];
    fy[j] -= b.fy[m];
    fz[j] -= b.fz[m];
    if constexpr (V::tangential_history || V::rolling_friction) {
      tx[i] += b.tix[m];
      ty[i] += b.tiy[m];
      tz[i] += b.tiz[m];
      tx[j] += b.tjx[m];
      ty[j] += b.tjy[m];
      tz[j] += b.tjz[m];
    }
    if constexpr (V::tangential_history) {
      double* h = history + 3 * b.k[m];
      h[0] = b.hx[m];
      h[1] = b.hy[m];
      h[2] = b.hz[m];
    }
    if (b.ratio[m] > max_ratio) {
      max_ratio = b.ratio[m];
      worst = i;
    }
  }
  contacts += static_cast<std::size_t>(count);
}

template <class V>
MILLSOUND_HOT_CLONES void pair_slab(EngineState& s, int slab, SlabResult& out) {
  ParticleArrays& p = s.p;
  const ParticleIndex begin = s.grid.slab_start[slab], end = s.grid.slab_start[slab + 1];
  const double* __restrict x = p.x.data();
  const double* __restrict y = p.y.data();
  const double* __restrict z = p.z.data();
  const double* __restrict radius = p.radius.data();
  const PairIndex* __restrict row_start = s.nl.row_start.data();
  const ParticleIndex* __restrict partner = s.nl.partner.data();
  double* __restrict history = s.nl.history.data();
  std::uint8_t* __restrict was_touching = s.nl.touching.data();
  const double lx = s.box_length[0], ly = s.box_length[1], lz = s.box_length[2];
  const double hx = s.half_box[0], hy = s.half_box[1], hz = s.half_box[2];
  const double mono_r = s.mono_radius;
  std::size_t contacts = 0;
  double max_ratio = 0.0;
  ParticleIndex worst = kInvalidIndex;
  PairBatch b;
  int count = 0;
  // The slab's list entries row_start[begin] .. row_start[end] are walked flat, kChunk at a time, so the
  // distance test is one loop over many entries (vectorisable, no per-row loop exits to mispredict):
  // (1a) owner row of each entry of the chunk: row starts marked, then a running max fills them in;
  // (1b) distance test of every entry into chunk arrays; (1c) compaction of the touching ones into the batch
  // and the contact-ended spring resets.
  constexpr int kChunk = PairBatch::kChunk;
  ParticleIndex owner[kChunk];
  double cdx[kChunk], cdy[kChunk], cdz[kChunk], crsq[kChunk];
  std::uint8_t ctouch[kChunk];
  int hit[kChunk];
  ParticleIndex row = begin;
  const PairIndex entries_end = row_start[end];
  for (PairIndex k0 = row_start[begin]; k0 < entries_end; k0 += kChunk) {
    if (count > PairBatch::kSize - kChunk) {
      flush_pair_batch<V>(s, b, count, contacts, max_ratio, worst);
      count = 0;
    }
    const int n = static_cast<int>(std::min<PairIndex>(kChunk, entries_end - k0));
    const PairIndex k1 = k0 + static_cast<PairIndex>(n);
    // (1a) `row` owns entry k0 (row_start[row] <= k0 < row_start[row + 1])
    while (row_start[row + 1] <= k0) ++row;
    for (int q = 0; q < n; ++q) owner[q] = row;
    ParticleIndex r = row + 1;
    for (; row_start[r] < k1; ++r) owner[row_start[r] - k0] = r;  // later (non-empty) rows overwrite empty ones
    for (int q = 1; q < n; ++q) owner[q] = std::max(owner[q], owner[q - 1]);
    row = r - 1;
    // (1b) MEM: 3 doubles of i and of j per entry; FLOPS ~ 12
    for (int q = 0; q < n; ++q) {
      const ParticleIndex i = owner[q], j = partner[k0 + q];
      const double dx = min_image(x[i] - x[j], lx, hx);
      const double dy = min_image(y[i] - y[j], ly, hy);
      const double dz = min_image(z[i] - z[j], lz, hz);
      const double r_sq = dx * dx + dy * dy + dz * dz;
      const double contact_distance = V::polydisperse ? radius[i] + radius[j] : 2.0 * mono_r;
      cdx[q] = dx;
      cdy[q] = dy;
      cdz[q] = dz;
      crsq[q] = r_sq;
      ctouch[q] = r_sq < contact_distance * contact_distance;
    }
    // (1c) branch-free compaction (the touching pattern is random and would mispredict as a branch)
    int hits = 0;
    for (int q = 0; q < n; ++q) {
      hit[hits] = q;
      hits += ctouch[q];
    }
    for (int m = 0; m < hits; ++m) {
      const int q = hit[m];
      b.i[count + m] = owner[q];
      b.j[count + m] = partner[k0 + q];
      b.k[count + m] = k0 + static_cast<PairIndex>(q);
      b.dx[count + m] = cdx[q];
      b.dy[count + m] = cdy[q];
      b.dz[count + m] = cdz[q];
      b.rsq[count + m] = crsq[q];
    }
    count += hits;
    if constexpr (V::tangential_history) {
      // contacts that ended reset their spring; ends are rare, so test the chunk at once (vectorised)
      std::uint8_t* chunk_was = was_touching + k0;
      std::uint8_t any_ended = 0;
      for (int q = 0; q < n; ++q) any_ended |= chunk_was[q] & static_cast<std::uint8_t>(ctouch[q] ^ 1u);
      if (any_ended) {
        for (int q = 0; q < n; ++q)
          if (chunk_was[q] & !ctouch[q]) {
            double* h = history + 3 * (k0 + static_cast<PairIndex>(q));
            h[0] = h[1] = h[2] = 0.0;
          }
      }
      std::copy(ctouch, ctouch + n, chunk_was);
    }
  }
  if (count > 0) flush_pair_batch<V>(s, b, count, contacts, max_ratio, worst);
  out.contacts = contacts;
  out.max_overlap_ratio = max_ratio;
  out.worst_i = worst;
}

/// The pair pass of every slab, colour after colour (setup_forces; stepping runs the items in the team).
template <class V>
void pair_pass(EngineState& s) {
  const int slabs = s.grid.n[s.grid.slab_axis];
  s.slab_results.assign(slabs, SlabResult{});
  if constexpr (V::tangential_history) sync_touching(s);  // no-op unless the list was just loaded
  for (int colour = 0; colour < s.schedule.colours; ++colour) {
    const std::vector<int>& list = s.schedule.by_colour[colour];
    tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 1),
                      [&](const tbb::blocked_range<std::size_t>& r) {
                        for (std::size_t k = r.begin(); k < r.end(); ++k)
                          pair_slab<V>(s, list[k], s.slab_results[list[k]]);
                      },
                      tbb::simple_partitioner());
  }
}

}  // namespace millsound::kernels
