#pragma once
// Wall geometry of the particle pass: where a particle touches the cylinder shell, a plane or a lifter bar,
// as overlap, normal, contact point and wall velocity. Pure geometry; the contact law is the pass's.
#include <algorithm>
#include <cmath>

#include "millsound/kernels/config.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

/// Wall geometry at a particle: overlap (may be <= 0), normal (wall -> particle), contact point, wall velocity.
struct WallTouch {
  double overlap = 0.0;
  Vec3 normal, point, wall_velocity, wall_omega;
};

/// The frame the shell and its lifter bars turn in: axis parallel to z through (centre_x, centre_y),
/// inner radius R_c, angular velocity Omega z.
struct ShellFrame {
  double radius_m = 0.0, centre_x_m = 0.0, centre_y_m = 0.0;
  Vec3 omega_rad_s;
};

/// Lifter bars resolved from config.hpp's Lifters (the drum frame turns with the shell).
struct LifterGeometry {
  int count = 0;
  double inner_radius_m = 0.0;  // R_c - height
  double half_width_m = 0.0;
  double phase_rad = 0.0;
  double pitch_rad = 0.0;  // 2 pi / count
};

/// Inner surface of the shell at a particle of radius `radius_m` whose centre is (px, py) off the axis,
/// r = |(px, py)| > 0, at height z: overlap r + R - R_c, normal towards the axis, contact point on the shell,
/// wall velocity Omega x r there.
[[gnu::always_inline]] inline WallTouch cylinder_touch(const ShellFrame& f, double px, double py, double r, double z, double radius_m) {
  WallTouch wt;
  const double inv_r = r > 0.0 ? 1.0 / r : 0.0;
  wt.overlap = r + radius_m - f.radius_m;
  wt.normal = {-px * inv_r, -py * inv_r, 0.0};
  const Vec3 arm{px * inv_r * f.radius_m, py * inv_r * f.radius_m, 0.0};
  wt.point = {f.centre_x_m + arm.x, f.centre_y_m + arm.y, z};
  wt.wall_velocity = cross(f.omega_rad_s, arm);  // Omega x r
  wt.wall_omega = f.omega_rad_s;
  return wt;
}

/// Plane (unit normal) at a particle centred at x: overlap R - d, d the signed distance of x from the plane.
inline WallTouch plane_touch(const PlaneWall& pl, const Vec3& x, double radius_m) {
  WallTouch wt;
  const double d = dot(x - pl.point_m, pl.normal);
  wt.overlap = radius_m - d;
  wt.normal = pl.normal;
  wt.point = x - pl.normal * d;
  wt.wall_velocity = pl.velocity_m_s;
  return wt;
}

/// The bar nearest by angle to a particle centred at (px, py) off the axis, the shell turned by
/// `cylinder_angle_rad`: its number 0..count-1 and the lab-frame angle of its centre line.
struct NearestBar {
  int bar = 0;
  double angle_rad = 0.0;
};
inline NearestBar nearest_lifter_bar(const LifterGeometry& lg, double cylinder_angle_rad, double px, double py) {
  const double base = lg.phase_rad + cylinder_angle_rad;
  const double rel = std::atan2(py, px) - base;
  const long k = std::lround(rel / lg.pitch_rad);
  return {static_cast<int>(((k % lg.count) + lg.count) % lg.count), base + static_cast<double>(k) * lg.pitch_rad};
}

/// The bar `nb` (a rectangle of the bars' height and width on the shell) at a particle of radius `radius_m`
/// centred at (px, py) off the axis, height z: sphere-box contact by clamping the centre to the bar's
/// cross-section; a centre inside the bar leaves through the nearest free face.
[[gnu::always_inline]] inline WallTouch lifter_touch(const ShellFrame& f, const LifterGeometry& lg, const NearestBar& nb, double px,
                              double py, double z, double radius_m) {
  WallTouch wt;
  const double phi = nb.angle_rad;
  const Vec3 er{std::cos(phi), std::sin(phi), 0.0}, et{-er.y, er.x, 0.0};
  const double u = px * er.x + py * er.y, v = px * et.x + py * et.y;
  const double cu = std::clamp(u, lg.inner_radius_m, f.radius_m), cv = std::clamp(v, -lg.half_width_m, lg.half_width_m);
  const double du = u - cu, dv = v - cv;
  const double dist = std::sqrt(du * du + dv * dv);
  if (dist > 0.0) {
    wt.overlap = radius_m - dist;
    wt.normal = (er * du + et * dv) * (1.0 / dist);
  } else {
    // centre inside the bar: leave through the nearest free face (inner face or one of the sides)
    const double to_inner = u - lg.inner_radius_m, to_plus = lg.half_width_m - v, to_minus = v + lg.half_width_m;
    if (to_inner <= to_plus && to_inner <= to_minus) { wt.overlap = radius_m + to_inner; wt.normal = -er; }
    else if (to_plus <= to_minus) { wt.overlap = radius_m + to_plus; wt.normal = et; }
    else { wt.overlap = radius_m + to_minus; wt.normal = -et; }
  }
  const Vec3 arm = er * cu + et * cv;
  wt.point = {f.centre_x_m + arm.x, f.centre_y_m + arm.y, z};
  wt.wall_velocity = cross(f.omega_rad_s, arm);
  wt.wall_omega = f.omega_rad_s;
  return wt;
}

}  // namespace millsound::kernels
