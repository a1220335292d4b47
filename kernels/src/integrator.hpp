#pragma once
// The integrator: gravity (paper Eq. 4, m_i g) and velocity Verlet, as LAMMPS/LIGGGHTS order it: kick
// v += dt/2 F/m, drift x += dt v, forces from (x_{n+1}, v_{n+1/2}), kick v += dt/2 F/m; the same for w with
// torque/I. Inside step(n) the closing kick of one step and the opening kick + drift of the next run in one
// pass (PassMode::finish_and_start_next), after the wall forces of the particle pass.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

#include "engine_state.hpp"
#include "variant.hpp"

namespace millsound::kernels {

/// Gravity and velocity Verlet on particles begin..end (at most kParticleBlock) whose contact and wall
/// forces are complete: the closing half kick (and, finishing the step and starting the next, its opening
/// kick and drift, and zeroed forces); in setup mode only gravity is added. The kinetic energies and the
/// largest drift speed are added to br's running sums in particle order; the first non-finite particle too.
template <class V, PassMode Mode>
MILLSOUND_HOT_INLINE void gravity_and_velocity_verlet(EngineState& s, std::size_t begin, std::size_t end,
                                                      ParticleResult& br) {
  ParticleArrays& p = s.p;
  const double dt = s.dt, half_dt = 0.5 * s.dt;
  const Vec3 gravity = s.config.gravity_m_s2;
  // (1) gravity and velocity Verlet over the block: no branches, vectorised; per-particle energies, the
  // finiteness test and displacements go to block arrays, summed in particle order in (2) (same order as a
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
  // (2) running sums in particle order, first non-finite particle
  double kinetic_t = br.kinetic_t, kinetic_r = br.kinetic_r, max_speed_sq = br.max_speed_sq;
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

/// Opening half kick + drift of particles first .. last-1 (the first step of a step() call: the team runs it
/// slab by slab, StepTeam::prologue), zeroes their forces; returns the largest squared speed of the drift (for
/// the displacement bound). Later steps do this inside the particle pass (PassMode::finish_and_start_next).
inline double kick_drift_range(EngineState& s, std::size_t first, std::size_t last) {
  ParticleArrays& p = s.p;
  const double dt = s.dt, half_dt = 0.5 * s.dt;
  const bool poly = s.features.polydisperse;
  double fastest_sq = 0.0;
  for (std::size_t i = first; i < last; ++i) {
    const double a = half_dt * (poly ? p.inv_mass[i] : s.mono_inv_mass);
    const double c = half_dt * (poly ? p.inv_inertia[i] : s.mono_inv_inertia);
    p.vx[i] += p.fx[i] * a; p.vy[i] += p.fy[i] * a; p.vz[i] += p.fz[i] * a;
    p.wx[i] += p.tx[i] * c; p.wy[i] += p.ty[i] * c; p.wz[i] += p.tz[i] * c;
    p.x[i] += p.vx[i] * dt; p.y[i] += p.vy[i] * dt; p.z[i] += p.vz[i] * dt;
    fastest_sq = std::max(fastest_sq, p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i] + p.vz[i] * p.vz[i]);
    p.fx[i] = p.fy[i] = p.fz[i] = 0.0;
    p.tx[i] = p.ty[i] = p.tz[i] = 0.0;
  }
  return fastest_sq;
}

}  // namespace millsound::kernels
