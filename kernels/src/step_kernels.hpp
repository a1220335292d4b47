#pragma once
// The templated step sweep: pair pass (coloured slabs), particle pass (walls, gravity, velocity Verlet),
// instantiated once per kernel variant in variant_*.cpp. Only variants.cpp's table picks among them.
//
// Time integration (LAMMPS/LIGGGHTS velocity Verlet): kick v += dt/2 F/m, drift x += dt v, forces from
// (x_{n+1}, v_{n+1/2}), kick v += dt/2 F/m; the same for w with torque/I. Inside step(n) the closing kick of
// one step and the opening kick + drift of the next run in one pass.
#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <exception>
#include <thread>
#include <cmath>
#include <limits>
#include <numbers>

#include <tbb/blocked_range.h>
#include <tbb/global_control.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include "engine_state.hpp"

namespace millsound::kernels {

/// A kernel variant: the compile-time features of one instantiation.
template <bool Rolling, bool Tangential, bool Damping, bool Poly, bool Events, bool WithLifters>
struct Variant {
  static constexpr bool rolling_friction = Rolling;
  static constexpr bool tangential_history = Tangential;
  static constexpr bool damping = Damping;
  static constexpr bool polydisperse = Poly;
  static constexpr bool wall_events = Events;
  static constexpr bool lifters = WithLifters;
};

enum class PassMode { setup, finish, finish_and_start_next };

// The hot passes are compiled twice in a portable build: baseline x86-64 and x86-64-v3 (AVX2), picked once at
// load time by the CPU (GCC function multiversioning, an ifunc). Kernels build with -ffp-contract=off, so the
// AVX2 clone performs the very same IEEE operations lane by lane: results are bitwise identical on either
// path. Builds that already target AVX2 (MILLSOUND_NATIVE) or compilers without template clones (clang) get
// one copy.
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && !defined(__AVX2__)
#define MILLSOUND_HOT_CLONES __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define MILLSOUND_HOT_CLONES
#endif
// "these loop iterations do not alias": the kernel arrays are distinct, which the compiler cannot prove
#if defined(__clang__)
#define MILLSOUND_IVDEP _Pragma("clang loop vectorize(assume_safety)")
#else
#define MILLSOUND_IVDEP _Pragma("GCC ivdep")
#endif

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
};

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
  // (2b) the contact law over the batch: contiguous in, contiguous out (FLOPS ~ 90 + 4 sqrt + 2 div each)
  const ContactLaw law = s.pair_law;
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
    const ContactResult c =
        hertz_mindlin_contact<V::rolling_friction, V::tangential_history, V::damping>(law, g, h, dt);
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

template <class V>
void pair_pass(EngineState& s) {
  const int slabs = s.grid.n[s.grid.slab_axis];
  s.slab_results.assign(slabs, SlabResult{});
  if constexpr (V::tangential_history) sync_touching(s);  // no-op unless the list was just loaded
  for (int phase = 0; phase < s.grid.phases; ++phase) {
    const std::vector<int>& list = s.phase_slabs[phase];
    if (s.grid.phases == 1) {
      for (int slab : list) pair_slab<V>(s, slab, s.slab_results[slab]);
    } else {
      tbb::parallel_for(tbb::blocked_range<std::size_t>(0, list.size(), 1),
                        [&](const tbb::blocked_range<std::size_t>& r) {
                          for (std::size_t k = r.begin(); k < r.end(); ++k)
                            pair_slab<V>(s, list[k], s.slab_results[list[k]]);
                        },
                        tbb::simple_partitioner());
    }
  }
}

/// Wall geometry at particle i: overlap (may be <= 0), normal (wall -> particle), contact point, wall velocity.
struct WallTouch {
  double overlap = 0.0;
  Vec3 normal, point, wall_velocity, wall_omega;
};

/// Everything of one particle the particle pass reads and writes.
struct ParticleLocal {
  Vec3 x, v, w, f, t;
  double radius, mass, inv_mass, inv_inertia;
};

template <class V, PassMode Mode>
inline void wall_contact(EngineState& s, const ContactLaw& law, int slot, WallIndex wall, ParticleIndex i,
                         const WallTouch& wt, bool consider, ParticleLocal& q, BlockResult& br, bool on_cylinder) {
  const WallFlags bit = static_cast<WallFlags>(1u << slot);
  const bool was = (s.wall_flags[i] & bit) != 0;
  const bool touching = consider && wt.overlap > 0.0;
  if (!touching) {
    if (was) {
      s.wall_flags[i] &= static_cast<WallFlags>(~bit);
      if constexpr (V::tangential_history) {
        double* h = &s.slots[slot].history[3 * i];
        h[0] = h[1] = h[2] = 0.0;
      }
      if constexpr (V::wall_events && Mode != PassMode::setup) {
        WallSlot& ws = s.slots[slot];
        // interpolate the separation instant from the (negative) overlap and the separating normal speed
        const double normal_velocity = dot(q.v - wt.wall_velocity, wt.normal);  // > 0 separating
        double back = 0.0;
        if (consider && normal_velocity > 0.0) back = std::min(s.dt, -wt.overlap / normal_velocity);
        const double t_end = std::max(s.time - back, ws.t_onset[i]);
        const WallIndex which = ws.wall.empty() ? wall : ws.wall[i];
        br.ends.push_back({s.p.id[i], which, ws.t_onset[i], t_end - ws.t_onset[i], ws.peak_force[i]});
      }
    }
    return;
  }
  ContactGeometry g;
  g.normal = wt.normal;
  g.overlap_m = wt.overlap;
  g.radius_i_m = q.radius;
  g.radius_j_m = 0.0;
  g.effective_radius_m = q.radius;
  g.effective_mass_kg = q.mass;
  g.relative_velocity_m_s = q.v - wt.wall_velocity;
  g.lever_angular_m_s = q.w * q.radius;
  g.relative_angular_rad_s = q.w - wt.wall_omega;
  Vec3 h;
  double* hp = nullptr;
  if constexpr (V::tangential_history) {
    hp = &s.slots[slot].history[3 * i];
    h = {hp[0], hp[1], hp[2]};
  }
  const ContactResult c = hertz_mindlin_contact<V::rolling_friction, V::tangential_history, V::damping>(law, g, h, s.dt);
  if constexpr (V::tangential_history) {
    hp[0] = h.x;
    hp[1] = h.y;
    hp[2] = h.z;
  }
  q.f += c.force_i_n;
  q.t += c.torque_i_n_m;
  s.wall_flags[i] |= bit;
  ++br.wall_contacts;
  const double ratio = wt.overlap / q.radius;
  if (ratio > br.max_overlap_ratio) br.max_overlap_ratio = ratio;
  if (ratio > s.config.max_overlap_ratio && br.bad_particle == kInvalidIndex) {
    br.bad_particle = i;
    br.bad_quantity = "particle-wall overlap ratio delta/R";
    br.bad_value = ratio;
  }
  if (on_cylinder) {
    // torque on the shell about its axis = -(torque on the particle about the axis) (action = reaction)
    const Vec3 arm{q.x.x - s.config.cylinder->centre_x_m, q.x.y - s.config.cylinder->centre_y_m, 0.0};
    br.torque -= cross(arm, c.force_i_n).z + c.torque_i_n_m.z;
  }
  if constexpr (V::wall_events && Mode != PassMode::setup) {
    WallSlot& ws = s.slots[slot];
    if (!was) {
      const Vec3 rel = q.v - wt.wall_velocity;
      const double approach = -dot(rel, wt.normal);
      const double back = approach > 0.0 ? std::min(s.dt, wt.overlap / approach) : s.dt;
      ws.t_onset[i] = s.time - back;
      ws.peak_force[i] = static_cast<float>(c.normal_force_n);
      if (!ws.wall.empty()) ws.wall[i] = wall;
      const Vec3 tangential = rel + wt.normal * approach;
      br.onsets.push_back({s.p.id[i], wall, s.time - back, wt.point, approach, norm(tangential)});
    } else if (c.normal_force_n > ws.peak_force[i]) {
      ws.peak_force[i] = static_cast<float>(c.normal_force_n);
    }
  } else {
    (void)wall;
    (void)was;
  }
}

template <class V, PassMode Mode>
MILLSOUND_HOT_CLONES void particle_block(EngineState& s, std::size_t b, BlockResult& br) {
  ParticleArrays& p = s.p;
  br.kinetic_t = br.kinetic_r = br.torque = br.max_overlap_ratio = br.max_speed_sq = 0.0;
  br.wall_contacts = 0;
  br.bad_particle = kInvalidIndex;
  br.onsets.clear();
  br.ends.clear();
  const std::size_t begin = b * kParticleBlock, end = std::min(p.size(), begin + kParticleBlock);
  const double dt = s.dt, half_dt = 0.5 * s.dt;
  const Vec3 gravity = s.config.gravity_m_s2;
  const bool cylinder = s.slot_cylinder >= 0;
  const double rc = cylinder ? s.config.cylinder->radius_m : 0.0;
  const double cx = cylinder ? s.config.cylinder->centre_x_m : 0.0;
  const double cy = cylinder ? s.config.cylinder->centre_y_m : 0.0;
  const double escape = s.config.escape_margin_radii;
  const Vec3 omega_vec{0.0, 0.0, s.omega};
  const ContactLaw law = s.wall_law;
  const WallIndex plane_wall0 = static_cast<WallIndex>(cylinder ? 1 : 0);
  const WallIndex lifter_wall0 = static_cast<WallIndex>(plane_wall0 + s.planes.size());
  // (1) walls: only particles touching (or near) a wall do work; their wall forces go into p.f / p.t
  for (std::size_t ii = begin; ii < end; ++ii) {
    const ParticleIndex i = static_cast<ParticleIndex>(ii);
    const double radius_i = V::polydisperse ? p.radius[i] : s.mono_radius;
    bool near_cylinder = false, near_lifter = false;
    double px = 0.0, py = 0.0, r_sq = 0.0;
    if (cylinder || V::lifters) {
      px = p.x[i] - cx;
      py = p.y[i] - cy;
      r_sq = px * px + py * py;
    }
    if (cylinder) {
      // cheap radial test first: only particles within one radius of the shell go further (FLOPS: 5)
      const double inner = rc - radius_i;
      near_cylinder = r_sq > inner * inner || (s.wall_flags[i] & (1u << s.slot_cylinder));
    }
    if constexpr (V::lifters) {
      const double reach = s.lifters.inner_radius_m - radius_i;
      near_lifter = r_sq > reach * reach || (s.wall_flags[i] & (1u << s.slot_lifters));
    }
    if (!near_cylinder && !near_lifter && s.planes.empty()) continue;
    ParticleLocal q;
    q.x = {p.x[i], p.y[i], p.z[i]};
    q.v = {p.vx[i], p.vy[i], p.vz[i]};
    q.w = {p.wx[i], p.wy[i], p.wz[i]};
    q.f = {p.fx[i], p.fy[i], p.fz[i]};
    q.t = {p.tx[i], p.ty[i], p.tz[i]};
    q.radius = radius_i;
    q.mass = V::polydisperse ? p.mass[i] : s.mono_mass;
    q.inv_mass = V::polydisperse ? p.inv_mass[i] : s.mono_inv_mass;
    q.inv_inertia = V::polydisperse ? p.inv_inertia[i] : s.mono_inv_inertia;
    if (near_cylinder) {
      const bool near = r_sq > (rc - q.radius) * (rc - q.radius);
      WallTouch wt;
      const double r = std::sqrt(r_sq);
      if (r > rc + escape * q.radius && br.bad_particle == kInvalidIndex) {
        br.bad_particle = i;
        br.bad_quantity = "radial distance from the cylinder axis (escaped the shell), m";
        br.bad_value = r;
      }
      const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
      wt.overlap = r + q.radius - rc;
      wt.normal = {-px * inv_r, -py * inv_r, 0.0};
      const Vec3 arm{px * inv_r * rc, py * inv_r * rc, 0.0};
      wt.point = {cx + arm.x, cy + arm.y, q.x.z};
      wt.wall_velocity = cross(omega_vec, arm);  // Omega x r
      wt.wall_omega = omega_vec;
      wall_contact<V, Mode>(s, law, s.slot_cylinder, 0, i, wt, near, q, br, true);
    }
    for (std::size_t k = 0; k < s.planes.size(); ++k) {
      const PlaneWall& pl = s.planes[k];
      const double d = dot(q.x - pl.point_m, pl.normal);
      WallTouch wt;
      wt.overlap = q.radius - d;
      wt.normal = pl.normal;
      wt.point = q.x - pl.normal * d;
      wt.wall_velocity = pl.velocity_m_s;
      const int slot = s.slot_plane0 + static_cast<int>(k);
      if (wt.overlap > 0.0 || (s.wall_flags[i] & (1u << slot)))
        wall_contact<V, Mode>(s, law, slot, static_cast<WallIndex>(plane_wall0 + k), i, wt, true, q, br, false);
    }
    if constexpr (V::lifters) {
      if (near_lifter) {
        const LifterGeometry& lg = s.lifters;
        const double reach = lg.inner_radius_m - q.radius;
        const bool near = px * px + py * py > reach * reach;
        // nearest bar by angle in the drum frame (bars are further apart than a particle diameter + width)
        const double base = lg.phase_rad + s.cylinder_angle;
        const double rel = std::atan2(py, px) - base;
        const long k = std::lround(rel / lg.pitch_rad);
        const int bar = static_cast<int>(((k % lg.count) + lg.count) % lg.count);
        const double phi = base + static_cast<double>(k) * lg.pitch_rad;
        const Vec3 er{std::cos(phi), std::sin(phi), 0.0}, et{-er.y, er.x, 0.0};
        const double u = px * er.x + py * er.y, v = px * et.x + py * et.y;
        const double cu = std::clamp(u, lg.inner_radius_m, rc), cv = std::clamp(v, -lg.half_width_m, lg.half_width_m);
        const double du = u - cu, dv = v - cv;
        const double dist = std::sqrt(du * du + dv * dv);
        WallTouch wt;
        if (dist > 0.0) {
          wt.overlap = q.radius - dist;
          wt.normal = (er * du + et * dv) * (1.0 / dist);
        } else {
          // centre inside the bar: leave through the nearest free face (inner face or one of the sides)
          const double to_inner = u - lg.inner_radius_m, to_plus = lg.half_width_m - v, to_minus = v + lg.half_width_m;
          if (to_inner <= to_plus && to_inner <= to_minus) { wt.overlap = q.radius + to_inner; wt.normal = -er; }
          else if (to_plus <= to_minus) { wt.overlap = q.radius + to_plus; wt.normal = et; }
          else { wt.overlap = q.radius + to_minus; wt.normal = -et; }
        }
        const Vec3 arm = er * cu + et * cv;
        wt.point = {cx + arm.x, cy + arm.y, q.x.z};
        wt.wall_velocity = cross(omega_vec, arm);
        wt.wall_omega = omega_vec;
        if constexpr (V::wall_events) {
          // a particle never jumps bars while touching one; a different nearest bar ends the old contact
          if ((s.wall_flags[i] & (1u << s.slot_lifters)) &&
              s.slots[s.slot_lifters].wall[i] != static_cast<WallIndex>(lifter_wall0 + bar)) {
            WallTouch none = wt;
            none.overlap = 0.0;
            wall_contact<V, Mode>(s, law, s.slot_lifters, 0, i, none, false, q, br, true);
          }
        }
        wall_contact<V, Mode>(s, law, s.slot_lifters, static_cast<WallIndex>(lifter_wall0 + bar), i, wt, near, q,
                              br, true);
      }
    }
    p.fx[i] = q.f.x; p.fy[i] = q.f.y; p.fz[i] = q.f.z;
    p.tx[i] = q.t.x; p.ty[i] = q.t.y; p.tz[i] = q.t.z;
  }
  // (2) gravity and velocity Verlet over the block: no branches, vectorised; per-particle energies, the
  // finiteness test and displacements go to block arrays, summed in particle order in (3) (same order as a
  // plain loop: bitwise the same monitors)
  const std::size_t count = end - begin;
  double ke_t[kParticleBlock], ke_r[kParticleBlock], speed_sq[kParticleBlock], checked[kParticleBlock];
  std::uint8_t finite[kParticleBlock];
  constexpr double kLargest = std::numeric_limits<double>::max();
  double* __restrict x = p.x.data() + begin;
  double* __restrict y = p.y.data() + begin;
  double* __restrict z = p.z.data() + begin;
  double* __restrict vx = p.vx.data() + begin;
  double* __restrict vy = p.vy.data() + begin;
  double* __restrict vz = p.vz.data() + begin;
  double* __restrict wx = p.wx.data() + begin;
  double* __restrict wy = p.wy.data() + begin;
  double* __restrict wz = p.wz.data() + begin;
  double* __restrict fx = p.fx.data() + begin;
  double* __restrict fy = p.fy.data() + begin;
  double* __restrict fz = p.fz.data() + begin;
  double* __restrict tx = p.tx.data() + begin;
  double* __restrict ty = p.ty.data() + begin;
  double* __restrict tz = p.tz.data() + begin;
  const double* __restrict mass_arr = V::polydisperse ? p.mass.data() + begin : nullptr;
  const double* __restrict inv_mass_arr = V::polydisperse ? p.inv_mass.data() + begin : nullptr;
  const double* __restrict inv_inertia_arr = V::polydisperse ? p.inv_inertia.data() + begin : nullptr;
  // locals: s's fields could alias the arrays for all the compiler knows, and would be reloaded every store
  const double mono_mass = s.mono_mass, mono_inv_mass = s.mono_inv_mass, mono_inv_inertia = s.mono_inv_inertia;
MILLSOUND_IVDEP
  for (std::size_t q = 0; q < count; ++q) {
    const double mass = V::polydisperse ? mass_arr[q] : mono_mass;
    const double inv_mass = V::polydisperse ? inv_mass_arr[q] : mono_inv_mass;
    const double inv_inertia = V::polydisperse ? inv_inertia_arr[q] : mono_inv_inertia;
    // ---- gravity (Eq. 4 m_i g) ----
    const double f_x = fx[q] + gravity.x * mass, f_y = fy[q] + gravity.y * mass, f_z = fz[q] + gravity.z * mass;
    if constexpr (Mode == PassMode::setup) {
      const double check = f_x + f_y + f_z + tx[q] + ty[q] + tz[q];
      checked[q] = check;
      finite[q] = std::fabs(check) <= kLargest;  // false for NaN and Inf
      fx[q] = f_x; fy[q] = f_y; fz[q] = f_z;
    } else {
      // closing half kick: v_{n+1} = v_{n+1/2} + dt/2 F/m; w likewise with T/I
      const double a = half_dt * inv_mass, c = half_dt * inv_inertia;
      double v_x = vx[q] + f_x * a, v_y = vy[q] + f_y * a, v_z = vz[q] + f_z * a;
      double w_x = wx[q] + tx[q] * c, w_y = wy[q] + ty[q] * c, w_z = wz[q] + tz[q] * c;
      ke_t[q] = 0.5 * mass * (v_x * v_x + v_y * v_y + v_z * v_z);
      ke_r[q] = 0.5 / inv_inertia * (w_x * w_x + w_y * w_y + w_z * w_z);
      const double check = v_x + v_y + v_z + w_x + w_y + w_z + x[q] + y[q] + z[q];
      checked[q] = check;
      finite[q] = std::fabs(check) <= kLargest;
      if constexpr (Mode == PassMode::finish_and_start_next) {
        // opening half kick + drift of the next step with the same force
        v_x += f_x * a; v_y += f_y * a; v_z += f_z * a;
        w_x += tx[q] * c; w_y += ty[q] * c; w_z += tz[q] * c;
        x[q] += v_x * dt; y[q] += v_y * dt; z[q] += v_z * dt;
        speed_sq[q] = v_x * v_x + v_y * v_y + v_z * v_z;  // of this drift, for the displacement bound
        fx[q] = fy[q] = fz[q] = 0.0;
        tx[q] = ty[q] = tz[q] = 0.0;
      } else {
        fx[q] = f_x; fy[q] = f_y; fz[q] = f_z;
      }
      vx[q] = v_x; vy[q] = v_y; vz[q] = v_z;
      wx[q] = w_x; wy[q] = w_y; wz[q] = w_z;
    }
  }
  // (3) block sums in particle order, first non-finite particle
  double kinetic_t = 0.0, kinetic_r = 0.0, max_speed_sq = 0.0;
  for (std::size_t q = 0; q < count; ++q) {
    if constexpr (Mode != PassMode::setup) {
      kinetic_t += ke_t[q];
      kinetic_r += ke_r[q];
    }
    if constexpr (Mode == PassMode::finish_and_start_next) max_speed_sq = std::max(max_speed_sq, speed_sq[q]);
    if (!finite[q] && br.bad_particle == kInvalidIndex) {
      br.bad_particle = static_cast<ParticleIndex>(begin + q);
      br.bad_quantity = Mode == PassMode::setup ? "force/torque (NaN or Inf)"
                                                : "position/velocity/angular velocity (NaN or Inf)";
      br.bad_value = checked[q];
    }
  }
  br.kinetic_t = kinetic_t;
  br.kinetic_r = kinetic_r;
  br.max_speed_sq = max_speed_sq;
}

template <class V, PassMode Mode>
void particle_pass(EngineState& s) {
  const std::size_t blocks = (s.p.size() + kParticleBlock - 1) / kParticleBlock;
  if (s.blocks.size() < blocks) s.blocks.resize(blocks);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1),
                    [&](const tbb::blocked_range<std::size_t>& r) {
                      for (std::size_t b = r.begin(); b < r.end(); ++b) particle_block<V, Mode>(s, b, s.blocks[b]);
                    },
                    tbb::simple_partitioner());
}

/// Opening half kick + drift (first step of a step() call), zeroes the force arrays.
inline void kick_drift_pass(EngineState& s) {
  ParticleArrays& p = s.p;
  const std::size_t blocks = (p.size() + kParticleBlock - 1) / kParticleBlock;
  if (s.blocks.size() < blocks) s.blocks.resize(blocks);
  const double dt = s.dt, half_dt = 0.5 * s.dt;
  const bool poly = s.features.polydisperse;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, blocks, 1), [&](const tbb::blocked_range<std::size_t>& r) {
    for (std::size_t b = r.begin(); b < r.end(); ++b) {
      double fastest_sq = 0.0;
      for (std::size_t i = b * kParticleBlock; i < std::min(p.size(), (b + 1) * kParticleBlock); ++i) {
        const double a = half_dt * (poly ? p.inv_mass[i] : s.mono_inv_mass);
        const double c = half_dt * (poly ? p.inv_inertia[i] : s.mono_inv_inertia);
        p.vx[i] += p.fx[i] * a; p.vy[i] += p.fy[i] * a; p.vz[i] += p.fz[i] * a;
        p.wx[i] += p.tx[i] * c; p.wy[i] += p.ty[i] * c; p.wz[i] += p.tz[i] * c;
        p.x[i] += p.vx[i] * dt; p.y[i] += p.vy[i] * dt; p.z[i] += p.vz[i] * dt;
        fastest_sq = std::max(fastest_sq, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
        p.fx[i] = p.fy[i] = p.fz[i] = 0.0;
        p.tx[i] = p.ty[i] = p.tz[i] = 0.0;
      }
      s.blocks[b].max_speed_sq = fastest_sq;
    }
  }, tbb::simple_partitioner());
  double fastest_sq = 0.0;
  for (std::size_t b = 0; b < blocks; ++b) fastest_sq = std::max(fastest_sq, s.blocks[b].max_speed_sq);
  s.displacement_bound_m += std::sqrt(fastest_sq) * dt;
}

/// Sums pair and block results in fixed order into the monitors and fires the guards.
inline void finish_step(EngineState& s, bool drifted) {
  Monitors m;
  const std::size_t blocks = (s.p.size() + kParticleBlock - 1) / kParticleBlock;
  double fastest_sq = 0.0;
  for (std::size_t b = 0; b < blocks; ++b) {  // non-finite state first: it also spoils the overlaps
    const BlockResult& r = s.blocks[b];
    if (r.bad_particle != kInvalidIndex) throw_guard(s, r.bad_particle, r.bad_quantity, r.bad_value);
  }
  for (std::size_t slab = 0; slab < s.slab_results.size(); ++slab) {
    const SlabResult& r = s.slab_results[slab];
    m.pair_contacts += r.contacts;
    if (r.max_overlap_ratio > m.max_overlap_ratio) m.max_overlap_ratio = r.max_overlap_ratio;
    if (r.max_overlap_ratio > s.config.max_overlap_ratio)
      throw_guard(s, r.worst_i, "particle-particle overlap ratio delta/min(R_i,R_j)", r.max_overlap_ratio);
  }
  for (std::size_t b = 0; b < blocks; ++b) {
    const BlockResult& r = s.blocks[b];
    m.translational_kinetic_energy_j += r.kinetic_t;
    m.rotational_kinetic_energy_j += r.kinetic_r;
    m.cylinder_torque_n_m += r.torque;
    m.wall_contacts += r.wall_contacts;
    m.max_overlap_ratio = std::max(m.max_overlap_ratio, r.max_overlap_ratio);
    fastest_sq = std::max(fastest_sq, r.max_speed_sq);
    s.onsets.insert(s.onsets.end(), r.onsets.begin(), r.onsets.end());
    s.ends.insert(s.ends.end(), r.ends.begin(), r.ends.end());
  }
  m.drive_power_w = -m.cylinder_torque_n_m * s.omega;
  s.monitors = m;
  if (drifted) s.displacement_bound_m += std::sqrt(fastest_sq) * s.dt;  // the opening drift of the next step
}

template <class V>
void setup_forces(EngineState& s) {
  // forces of the current state; springs, contact flags and event state are left as they were
  const std::vector<double> pair_history = s.nl.history;
  sync_touching(s);
  const std::vector<std::uint8_t> pair_touching = s.nl.touching;
  const std::vector<WallFlags> flags = s.wall_flags;
  std::vector<std::vector<double>> wall_history;
  for (const WallSlot& w : s.slots) wall_history.push_back(w.history);
  std::fill(s.p.fx.begin(), s.p.fx.end(), 0.0);
  std::fill(s.p.fy.begin(), s.p.fy.end(), 0.0);
  std::fill(s.p.fz.begin(), s.p.fz.end(), 0.0);
  std::fill(s.p.tx.begin(), s.p.tx.end(), 0.0);
  std::fill(s.p.ty.begin(), s.p.ty.end(), 0.0);
  std::fill(s.p.tz.begin(), s.p.tz.end(), 0.0);
  pair_pass<V>(s);
  particle_pass<V, PassMode::setup>(s);
  s.nl.history = pair_history;
  s.nl.touching = pair_touching;
  s.wall_flags = flags;
  for (std::size_t k = 0; k < s.slots.size(); ++k) s.slots[k].history = wall_history[k];
  finish_step(s, false);
}

/// One stretch of steps run by a team of threads inside a single TBB region (a persistent team). A step is a
/// fixed sequence of phases: the pair pass's colour phases (one item per slab, or one item for all slabs when
/// the grid is not coloured) and the particle pass (one item per particle block). Each phase's items are cut
/// into one contiguous chunk per thread, the cuts at the same place in the drum for every phase (equal pair
/// work on each side), so a thread keeps working on the particles whose cache lines it already holds: with
/// items handed out first-come (tried first) the particle pass ran 2x slower per particle on two threads than
/// on one, every block's lines sitting in the other core's cache. A thread runs its own chunk from the front,
/// then takes what is left of the others' from the back. The thread that completes a phase's last item runs
/// the serial part (after the particle phase: the step's sums and guards, the next step's start, the rebuild
/// test) and opens the next phase. Claims are CAS on (phase tag, front, back), so a stale claim can never
/// take an item of another phase, and waiting is a spin on the open phase, never on a particular thread: the
/// stretch completes with any number of participating threads (TBB guarantees none). Which thread runs an
/// item never changes a result: items of a phase write disjoint particles (colouring) and their sums are
/// added in fixed order afterwards. One region per stretch (a stretch ends at a rebuild, at the last step or
/// on an error) replaces four per step: at ~100 us per step the region entries cost as much as the work.
struct StepTeam {
  static constexpr std::uint32_t kStop = 0xFFFFFFFFu;
  static constexpr int kMaxThreads = 64;
  static constexpr std::uint32_t kMaxPhases = 0xFFF0u;  // phase tags (16 bits) stay unique within a stretch
  struct alignas(64) Range {
    std::atomic<std::uint64_t> v{0};  // tag (16 bits) | front (24) | back (24): items front .. back-1 left
  };
  std::atomic<std::uint32_t> open{0};  // the open phase (kStop: the stretch is over)
  alignas(64) std::atomic<std::uint32_t> done{0};  // items of the open phase completed
  std::atomic<bool> failed{false};
  std::exception_ptr error;  // written once, by the thread that set `failed`
  Range range[kMaxThreads];
  int threads = 1;
  int colour_phases = 1;  // phases per step before the particle phase
  std::uint32_t blocks = 0;  // particle blocks (items of the particle phase; an empty pass has one no-op item)
  std::uint32_t items[4] = {1, 1, 1, 1};  // items per phase within a step
  std::array<std::uint32_t, kMaxThreads + 1> cut[4];  // chunk of thread r in local phase l: cut[l][r] .. cut[l][r+1]
  // written only by the serial part (published by the release store to `open`)
  StepCount k = 0, n = 0;
  bool begun_next = false;  // the stretch stopped with step k begun (rebuild due)
  std::chrono::steady_clock::time_point phase_start;

  int local(std::uint32_t phase) const { return static_cast<int>(phase % static_cast<std::uint32_t>(colour_phases + 1)); }
  static std::uint64_t pack(std::uint32_t phase, std::uint32_t front, std::uint32_t back) {
    return (std::uint64_t{phase & 0xFFFFu} << 48) | (std::uint64_t{front} << 24) | back;
  }
  void open_phase(std::uint32_t phase) {  // serial part only
    if (phase != kStop) {
      const int l = local(phase);
      for (int r = 0; r < threads; ++r) range[r].v.store(pack(phase, cut[l][r], cut[l][r + 1]), std::memory_order_relaxed);
    }
    done.store(0, std::memory_order_relaxed);
    open.store(phase, std::memory_order_release);
  }
  bool claim(int r, std::uint32_t phase, bool from_back, std::uint32_t& item) {
    std::uint64_t cur = range[r].v.load(std::memory_order_acquire);
    for (;;) {
      const std::uint32_t front = static_cast<std::uint32_t>(cur >> 24) & 0xFFFFFFu, back = static_cast<std::uint32_t>(cur) & 0xFFFFFFu;
      if ((cur >> 48) != (phase & 0xFFFFu) || front >= back) return false;
      const std::uint64_t next = from_back ? cur - 1 : cur + (std::uint64_t{1} << 24);
      if (range[r].v.compare_exchange_weak(cur, next, std::memory_order_acq_rel, std::memory_order_acquire)) {
        item = from_back ? back - 1 : front;
        return true;
      }
    }
  }
  void fail() {
    if (!failed.exchange(true)) error = std::current_exception();
  }
};

inline void spin_wait(int& spins) {
  if (++spins < 2048) {
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  } else {
    std::this_thread::yield();  // the thread we wait for may have been descheduled (a loaded machine)
  }
}

/// Item `item` of phase `phase` of the stretch (items past a phase's real count are no-ops).
template <class V>
void run_team_item(EngineState& s, StepTeam& t, std::uint32_t phase, std::uint32_t item) {
  const int l = t.local(phase);
  if (l < t.colour_phases) {
    if (s.grid.phases == 1) {
      for (int slab : s.phase_slabs[0]) pair_slab<V>(s, slab, s.slab_results[slab]);
    } else if (item < s.phase_slabs[l].size()) {
      const int slab = s.phase_slabs[l][item];
      pair_slab<V>(s, slab, s.slab_results[slab]);
    }
  } else if (item < t.blocks) {
    if (t.k + 1 < t.n) particle_block<V, PassMode::finish_and_start_next>(s, item, s.blocks[item]);
    else particle_block<V, PassMode::finish>(s, item, s.blocks[item]);
  }
}

/// Serial part after the last item of `phase`; returns the phase to open (StepTeam::kStop ends the stretch).
inline std::uint32_t after_team_phase(EngineState& s, StepTeam& t, std::uint32_t phase) {
  using Clock = std::chrono::steady_clock;
  const int l = t.local(phase);
  if (t.failed) return StepTeam::kStop;
  if (l < t.colour_phases - 1) return phase + 1;
  const Clock::time_point now = Clock::now();
  if (l == t.colour_phases - 1) {
    s.times.pairs_s += std::chrono::duration<double>(now - t.phase_start).count();
    t.phase_start = now;
    return phase + 1;
  }
  s.times.particles_s += std::chrono::duration<double>(now - t.phase_start).count();
  try {
    s.started = t.k + 1 < t.n;
    finish_step(s, s.started);
  } catch (...) {
    t.fail();
    return StepTeam::kStop;
  }
  ++s.times.steps;
  s.times.pair_contacts += s.monitors.pair_contacts;
  s.times.wall_contacts += s.monitors.wall_contacts;
  if (++t.k == t.n) return StepTeam::kStop;
  // the next step begins (its opening kick and drift ran in the particle phase)
  s.started = false;
  ++s.step;
  s.time = static_cast<double>(s.step) * s.dt;
  s.cylinder_angle += s.omega * s.dt;
  if (s.displacement_bound_m > 0.5 * s.config.skin_m || phase + 1 + 4 > StepTeam::kMaxPhases) {
    t.begun_next = true;  // rebuild outside the stretch (or a new stretch before the phase tags repeat)
    return StepTeam::kStop;
  }
  t.phase_start = Clock::now();
  return phase + 1;
}

/// What every thread of the team runs.
template <class V>
void team_worker(EngineState& s, StepTeam& t) {
  const int index = tbb::this_task_arena::current_thread_index();
  const int slot = index >= 0 ? index % t.threads : 0;  // stable per thread: the same chunk every step
  std::uint32_t phase = 0;
  for (;;) {
    std::uint32_t open = t.open.load(std::memory_order_acquire);
    int spins = 0;
    while (open < phase) {
      spin_wait(spins);
      open = t.open.load(std::memory_order_acquire);
    }
    if (open == StepTeam::kStop) return;
    phase = open;
    const std::uint32_t total = t.items[t.local(phase)];
    for (int q = 0; q < t.threads; ++q) {
      const int r = (slot + q) % t.threads;
      std::uint32_t item;
      while (t.claim(r, phase, q != 0, item)) {
        try {
          run_team_item<V>(s, t, phase, item);
        } catch (...) {
          t.fail();
        }
        if (t.done.fetch_add(1, std::memory_order_acq_rel) + 1 == total) t.open_phase(after_team_phase(s, t, phase));
      }
    }
    ++phase;
  }
}

/// Cuts every phase of the stretch into one contiguous chunk per thread at the same slabs: cumulative work
/// (list entries + particles) of the slabs split evenly.
inline void cut_team_chunks(const EngineState& s, StepTeam& t, std::size_t blocks) {
  const int P = t.threads;
  const int slabs = s.grid.n[s.grid.slab_axis];
  const PairIndex* rs = s.nl.row_start.data();
  auto work = [&](int slab) {
    const ParticleIndex b = s.grid.slab_start[slab], e = s.grid.slab_start[slab + 1];
    return static_cast<double>(rs[e] - rs[b]) + static_cast<double>(e - b);
  };
  double total = 0.0;
  for (int c = 0; c < slabs; ++c) total += work(c);
  std::array<int, StepTeam::kMaxThreads + 1> slab_cut{};  // thread r: slabs slab_cut[r] .. slab_cut[r+1]-1
  slab_cut[0] = 0;
  double sum = 0.0;
  int c = 0;
  for (int r = 1; r < P; ++r) {
    const double target = total * r / P;
    while (c < slabs && sum + 0.5 * work(c) < target) sum += work(c++);
    slab_cut[r] = c;
  }
  slab_cut[P] = slabs;
  for (int l = 0; l <= t.colour_phases; ++l) {
    auto& cut = t.cut[l];
    cut[0] = 0;
    for (int r = 1; r <= P; ++r) {
      if (l == t.colour_phases) {  // particle blocks: the block holding the first particle of the cut slab
        const std::size_t first = s.grid.slab_start[slab_cut[r]];
        cut[r] = r == P ? t.items[l] : static_cast<std::uint32_t>(std::min<std::size_t>((first + kParticleBlock / 2) / kParticleBlock, blocks));
      } else if (s.grid.phases == 1) {  // one item: all slabs in order
        cut[r] = 1;
      } else {
        const std::vector<int>& list = s.phase_slabs[l];
        cut[r] = r == P ? t.items[l] : static_cast<std::uint32_t>(std::lower_bound(list.begin(), list.end(), slab_cut[r]) - list.begin());
      }
      cut[r] = std::max(cut[r], cut[r - 1]);
    }
    cut[P] = t.items[l];
  }
}

/// Steps k .. n-1 of a step(n) call, step k begun and the list fresh, until a rebuild is due, the last step or
/// an error. Returns the next step; `begun` says whether that step has already begun.
template <class V>
StepCount run_stretch(EngineState& s, StepCount k, StepCount n, bool& begun) {
  StepTeam t;
  t.k = k;
  t.n = n;
  t.colour_phases = s.grid.phases;
  const std::size_t blocks = (s.p.size() + kParticleBlock - 1) / kParticleBlock;
  if (s.blocks.size() < blocks) s.blocks.resize(blocks);
  s.slab_results.resize(static_cast<std::size_t>(s.grid.n[s.grid.slab_axis]));
  for (int l = 0; l < t.colour_phases; ++l)
    t.items[l] = s.grid.phases == 1 ? 1u : static_cast<std::uint32_t>(s.phase_slabs[l].size());
  t.blocks = static_cast<std::uint32_t>(blocks);
  t.items[t.colour_phases] = t.blocks;
  for (std::uint32_t& c : t.items)
    if (c == 0) c = 1;  // an empty phase is one no-op item
  int threads = tbb::this_task_arena::max_concurrency();
  threads = std::min<int>(threads, static_cast<int>(tbb::global_control::active_value(tbb::global_control::max_allowed_parallelism)));
  t.threads = std::clamp(threads, 1, StepTeam::kMaxThreads);
  cut_team_chunks(s, t, blocks);
  t.phase_start = std::chrono::steady_clock::now();
  t.open_phase(0);
  if (t.threads == 1) {
    team_worker<V>(s, t);
  } else {
    tbb::parallel_for(tbb::blocked_range<int>(0, t.threads, 1),
                      [&](const tbb::blocked_range<int>&) { team_worker<V>(s, t); }, tbb::simple_partitioner());
  }
  if (t.failed) std::rethrow_exception(t.error);
  begun = t.begun_next;
  return t.k;
}

template <class V>
void run_steps(EngineState& s, StepCount n) {
  s.onsets.clear();
  s.ends.clear();
  if (s.needs_setup) {
    rebuild_neighbours(s);
    setup_forces<V>(s);
    s.needs_setup = false;
    s.started = false;
  }
  const double half_skin = 0.5 * s.config.skin_m;
  using Clock = std::chrono::steady_clock;
  auto seconds = [](Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); };
  StepCount k = 0;
  bool begun = false;
  while (k < n) {
    Clock::time_point t0 = Clock::now();
    if (!begun) {
      if (!s.started) {
        kick_drift_pass(s);
        const Clock::time_point t1 = Clock::now();
        s.times.kick_drift_s += seconds(t0, t1);
        t0 = t1;
      }
      s.started = false;
      ++s.step;
      s.time = static_cast<double>(s.step) * s.dt;
      s.cylinder_angle += s.omega * s.dt;
    }
    if (s.displacement_bound_m > half_skin) {
      rebuild_neighbours(s);
      s.times.rebuild_s += seconds(t0, Clock::now());
      ++s.times.rebuilds;
    }
    if constexpr (V::tangential_history) sync_touching(s);  // no-op unless the list was just loaded
    k = run_stretch<V>(s, k, n, begun);
  }
}

}  // namespace millsound::kernels
