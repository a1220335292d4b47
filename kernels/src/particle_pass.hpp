#pragma once
// The particle pass: per block of kParticleBlock particles, the wall contacts (geometry from
// wall_geometry.hpp, force from the variant's contact law) and then the integrator (integrator.hpp); the
// step's fixed-order sums and guards (finish_step), and the forces of a state without stepping (setup_forces).
#include <algorithm>
#include <cmath>
#include <vector>

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include "engine_state.hpp"
#include "integrator.hpp"
#include "pair_sweep.hpp"
#include "variant.hpp"
#include "wall_geometry.hpp"

namespace millsound::kernels {

/// Everything of one particle the particle pass reads and writes.
struct ParticleLocal {
  Vec3 x, v, w, f, t;
  double radius, mass, inv_mass, inv_inertia;
};

/// One wall slot's contact with particle i: the variant's contact law when touching (force and torque into q,
/// spring, contact flag, shell torque, guard), else the contact's end (spring reset, end event).
template <class V, PassMode Mode>
inline void wall_contact(EngineState& s, const typename V::Law::Params& law, int slot, WallIndex wall, ParticleIndex i,
                         const WallTouch& wt, bool consider, ParticleLocal& q, ParticleResult& br, bool on_cylinder) {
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
  const ContactResult c = evaluate_contact<V>(law, g, h, s.dt);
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

/// The wall law of particle i: the engine's one wall law, or (per-particle materials) that of i's material.
template <class V>
MILLSOUND_HOT_INLINE const typename V::Law::Params& wall_law_of(const EngineState& s, ParticleIndex i,
                                                                const typename V::Law::Params& law) {
  if constexpr (V::materials) {
    return s.wall_laws[s.p.material[i]];
  } else {
    (void)s, (void)i;
    return law;
  }
}

/// The particle pass of slab `slab`, in blocks of kParticleBlock particles: (1) wall contacts of the particles
/// near a wall (wall_geometry.hpp, then the contact law), (2) gravity and velocity Verlet (integrator.hpp).
template <class V, PassMode Mode>
MILLSOUND_HOT_CLONES void particle_slab(EngineState& s, int slab, ParticleResult& br) {
  ParticleArrays& p = s.p;
  br.kinetic_t = br.kinetic_r = br.torque = br.max_overlap_ratio = br.max_speed_sq = 0.0;
  br.wall_contacts = 0;
  br.bad_particle = kInvalidIndex;
  br.onsets.clear();
  br.ends.clear();
  const std::size_t slab_begin = s.grid.slab_start[slab], slab_end = s.grid.slab_start[slab + 1];
  const bool cylinder = s.slot_cylinder >= 0;
  ShellFrame shell;
  if (cylinder) shell = {s.config.cylinder->radius_m, s.config.cylinder->centre_x_m, s.config.cylinder->centre_y_m, {}};
  shell.omega_rad_s = {0.0, 0.0, s.omega};
  const double rc = shell.radius_m, cx = shell.centre_x_m, cy = shell.centre_y_m;
  const double escape = s.config.escape_margin_radii;
  const typename V::Law::Params one_law = s.wall_law;
  const WallIndex plane_wall0 = static_cast<WallIndex>(cylinder ? 1 : 0);
  const WallIndex lifter_wall0 = static_cast<WallIndex>(plane_wall0 + s.planes.size());
  // (1) walls: only particles touching (or near) a wall do work; their wall forces go into p.f / p.t
  for (std::size_t ii = slab_begin; ii < slab_end; ++ii) {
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
    const typename V::Law::Params& law = wall_law_of<V>(s, i, one_law);
    if (near_cylinder) {
      const bool near = r_sq > (rc - q.radius) * (rc - q.radius);
      const double r = std::sqrt(r_sq);
      if (r > rc + escape * q.radius && br.bad_particle == kInvalidIndex) {
        br.bad_particle = i;
        br.bad_quantity = "radial distance from the cylinder axis (escaped the shell), m";
        br.bad_value = r;
      }
      const WallTouch wt = cylinder_touch(shell, px, py, r, q.x.z, q.radius);
      wall_contact<V, Mode>(s, law, s.slot_cylinder, 0, i, wt, near, q, br, true);
    }
    for (std::size_t k = 0; k < s.planes.size(); ++k) {
      const WallTouch wt = plane_touch(s.planes[k], q.x, q.radius);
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
        const NearestBar nb = nearest_lifter_bar(lg, s.cylinder_angle, px, py);
        const int bar = nb.bar;
        const WallTouch wt = lifter_touch(shell, lg, nb, px, py, q.x.z, q.radius);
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
  // (2) gravity and velocity Verlet, kParticleBlock at a time
  for (std::size_t begin = slab_begin; begin < slab_end; begin += kParticleBlock)
    gravity_and_velocity_verlet<V, Mode>(s, begin, std::min(slab_end, begin + kParticleBlock), br);
}

/// The particle pass of every slab (setup_forces; stepping runs it inside the team's items).
template <class V, PassMode Mode>
void particle_pass(EngineState& s) {
  const int slabs = s.grid.n[s.grid.slab_axis];
  s.particle_results.resize(static_cast<std::size_t>(slabs));
  tbb::parallel_for(tbb::blocked_range<int>(0, slabs, 1),
                    [&](const tbb::blocked_range<int>& r) {
                      for (int c = r.begin(); c < r.end(); ++c) particle_slab<V, Mode>(s, c, s.particle_results[c]);
                    },
                    tbb::simple_partitioner());
}

/// Appends the step's wall-contact onsets and ends of every slab, in slab order.
inline void append_wall_events(EngineState& s) {
  const std::size_t slabs = static_cast<std::size_t>(s.grid.n[s.grid.slab_axis]);
  for (std::size_t b = 0; b < slabs; ++b) {
    const ParticleResult& r = s.particle_results[b];
    s.onsets.insert(s.onsets.end(), r.onsets.begin(), r.onsets.end());
    s.ends.insert(s.ends.end(), r.ends.begin(), r.ends.end());
  }
}

/// Sums pair and particle results in slab order into the monitors and fires the guards.
inline void finish_step(EngineState& s, bool drifted) {
  Monitors m;
  const std::size_t slabs = static_cast<std::size_t>(s.grid.n[s.grid.slab_axis]);
  double fastest_sq = 0.0;
  for (std::size_t b = 0; b < slabs; ++b) {  // non-finite state first: it also spoils the overlaps
    const ParticleResult& r = s.particle_results[b];
    if (r.bad_particle != kInvalidIndex) throw_guard(s, r.bad_particle, r.bad_quantity, r.bad_value);
  }
  for (std::size_t slab = 0; slab < slabs; ++slab) {
    const SlabResult& r = s.slab_results[slab];
    m.pair_contacts += r.contacts;
    if (r.max_overlap_ratio > m.max_overlap_ratio) m.max_overlap_ratio = r.max_overlap_ratio;
    if (r.max_overlap_ratio > s.config.max_overlap_ratio)
      throw_guard(s, r.worst_i, "particle-particle overlap ratio delta/min(R_i,R_j)", r.max_overlap_ratio);
  }
  for (std::size_t b = 0; b < slabs; ++b) {
    const ParticleResult& r = s.particle_results[b];
    m.translational_kinetic_energy_j += r.kinetic_t;
    m.rotational_kinetic_energy_j += r.kinetic_r;
    m.cylinder_torque_n_m += r.torque;
    m.wall_contacts += r.wall_contacts;
    m.max_overlap_ratio = std::max(m.max_overlap_ratio, r.max_overlap_ratio);
    fastest_sq = std::max(fastest_sq, r.max_speed_sq);
  }
  append_wall_events(s);
  m.drive_power_w = -m.cylinder_torque_n_m * s.omega;
  s.monitors = m;
  if (drifted) add_drift_to_bound(s, fastest_sq);  // the opening drift of the next step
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

}  // namespace millsound::kernels
