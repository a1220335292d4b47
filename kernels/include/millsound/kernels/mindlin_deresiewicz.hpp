#pragma once
// The Mindlin-Deresiewicz tangential law (microslip: the tangential stiffness decays with |Q| / (mu F_n), with
// load-history dependence), for one planar contact whose tangential load acts along one fixed tangent. It is the
// second tangential law of the single-contact reference integrator (drum/src/single_contact_reference.cpp); the
// drum's kernels keep the no-slip spring of contact.hpp, which this header does not touch.
//
// Mindlin & Deresiewicz (1953, J. Appl. Mech. 20:327) at constant F_n, in the incremental form of Thornton
// (1991, J. Phys. D 24:1942) and Thornton & Yin (1991, Powder Technol. 65:153) without their mu dF_n terms
// (the simplified form, as Di Renzo & Di Maio 2004, Chem. Eng. Sci. 59:525, compare it):
//   dQ = 8 G* a theta d(delta_t),  a = sqrt(R* delta)
//   loading   (from Q = 0, or after gross slip):  theta^3 = 1 - |Q| / (mu F_n)
//   unloading (the increment reversed at Q*):    theta^3 = 1 - (Q* - Q) s / (2 mu F_n)
//   reloading (reversed again at Q**):           theta^3 = 1 - (Q - Q**) s / (2 mu F_n), back to loading past Q*
// (s = the sign of the branch's own direction), and |Q| <= mu F_n (gross slip). A shrinking contact (a < a_old)
// scales Q, Q* and Q** by a / a_old, the rule for a decreasing normal force of Thornton, Cummins & Cleary
// (2011, Powder Technol. 210:189). No tangential damping: Thornton's law dissipates by microslip only.
//
// Q is Mindlin's tangential load: the force the contact exerts on body 1 along the tangent is -Q, against the
// tangential displacement delta_t of body 1's contact point relative to body 2's.
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace millsound::kernels {

/// The history of one Mindlin-Deresiewicz contact (N, m).
struct MindlinDeresiewiczState {
  enum class Path { loading, unloading, reloading };
  double load_n = 0.0;               // Q
  double turning_load_n = 0.0;       // Q*, where the unloading began
  double second_turning_load_n = 0.0;  // Q**, where the reloading began
  double direction = 0.0;            // sign of the last increment of delta_t (0 before the first)
  double contact_radius_m = 0.0;     // a of the last step
  Path path = Path::loading;
};

/// theta of the current branch, in [0, 1].
inline double mindlin_deresiewicz_theta(const MindlinDeresiewiczState& s, double mu_normal_force_n) {
  if (!(mu_normal_force_n > 0.0)) return 0.0;
  double used = 0.0;  // the fraction of the slip capacity the branch has used
  switch (s.path) {
    case MindlinDeresiewiczState::Path::loading:
      used = std::abs(s.load_n) / mu_normal_force_n;
      break;
    case MindlinDeresiewiczState::Path::unloading:  // moving against Q*'s direction
      used = std::abs(s.turning_load_n - s.load_n) / (2.0 * mu_normal_force_n);
      break;
    case MindlinDeresiewiczState::Path::reloading:
      used = std::abs(s.load_n - s.second_turning_load_n) / (2.0 * mu_normal_force_n);
      break;
  }
  return std::cbrt(std::clamp(1.0 - used, 0.0, 1.0));
}

/// One increment d(delta_t) (m) of the tangential displacement at contact radius a (m) and normal force F_n (N,
/// <= 0: no contact, Q = 0) for G* (Pa) and mu; returns the new Q (N). Throws std::invalid_argument for G* <= 0 or
/// mu < 0 (the names and the fix in the message).
inline double mindlin_deresiewicz_step(MindlinDeresiewiczState& s, double effective_shear_modulus_pa, double friction_mu,
                                       double contact_radius_m, double normal_force_n, double displacement_increment_m) {
  if (!(effective_shear_modulus_pa > 0.0) || !(friction_mu >= 0.0))
    throw std::invalid_argument("mindlin_deresiewicz_step: G* = " + std::to_string(effective_shear_modulus_pa) + " Pa, mu = " +
                                std::to_string(friction_mu) + ": G* must be > 0 and mu >= 0");
  if (!(normal_force_n > 0.0) || !(contact_radius_m > 0.0)) {  // out of contact: no tangential load, no history
    s = MindlinDeresiewiczState{};
    return 0.0;
  }
  if (s.contact_radius_m > 0.0 && contact_radius_m < s.contact_radius_m) {  // shrinking contact (Thornton et al. 2011)
    const double shrink = contact_radius_m / s.contact_radius_m;
    s.load_n *= shrink;
    s.turning_load_n *= shrink;
    s.second_turning_load_n *= shrink;
  }
  s.contact_radius_m = contact_radius_m;
  const double mu_fn = friction_mu * normal_force_n;
  const double d = displacement_increment_m;
  if (d != 0.0) {
    const double dir = d > 0.0 ? 1.0 : -1.0;
    if (s.direction != 0.0 && dir != s.direction) {  // a reversal starts a new branch at the current load
      if (s.path == MindlinDeresiewiczState::Path::unloading) {
        s.path = MindlinDeresiewiczState::Path::reloading;
        s.second_turning_load_n = s.load_n;
      } else {  // from loading or reloading
        s.path = MindlinDeresiewiczState::Path::unloading;
        s.turning_load_n = s.load_n;
      }
    }
    s.direction = dir;
    // Masing's memory: a reloading branch that passes Q* continues on the loading curve
    if (s.path == MindlinDeresiewiczState::Path::reloading && (s.load_n - s.turning_load_n) * dir >= 0.0)
      s.path = MindlinDeresiewiczState::Path::loading;
    // an unloading branch that reaches -Q*'s side beyond the loading curve of the other direction: loading there
    if (s.path == MindlinDeresiewiczState::Path::unloading && s.load_n * dir > 0.0 &&
        std::abs(s.load_n) >= std::abs(s.turning_load_n))
      s.path = MindlinDeresiewiczState::Path::loading;
    const double theta = mindlin_deresiewicz_theta(s, mu_fn);
    s.load_n += 8.0 * effective_shear_modulus_pa * contact_radius_m * theta * d;  // dQ = 8 G* a theta d(delta_t)
  }
  if (std::abs(s.load_n) >= mu_fn) {  // gross slip: Q = mu F_n along the slip, the history is that of a fresh loading
    s.load_n = std::copysign(mu_fn, s.load_n);
    s.path = MindlinDeresiewiczState::Path::loading;
    s.turning_load_n = s.second_turning_load_n = 0.0;
  }
  return s.load_n;
}

/// Mindlin & Deresiewicz's closed form at constant F_n, monotonic loading from Q = 0 (Johnson 1985, sec. 7.2):
/// Q = mu F_n [1 - (1 - delta_t / delta_s)^{3/2}] for 0 <= delta_t <= delta_s = 3 mu F_n / (16 G* a), mu F_n beyond.
inline double mindlin_deresiewicz_loading(double effective_shear_modulus_pa, double friction_mu, double contact_radius_m,
                                          double normal_force_n, double displacement_m) {
  const double mu_fn = friction_mu * normal_force_n;
  const double slip = 3.0 * mu_fn / (16.0 * effective_shear_modulus_pa * contact_radius_m);
  const double x = std::clamp(std::abs(displacement_m) / slip, 0.0, 1.0);
  return std::copysign(mu_fn * (1.0 - std::pow(1.0 - x, 1.5)), displacement_m);
}

/// The unloading branch from (delta*, Q*) at constant F_n (Mindlin & Deresiewicz 1953; Johnson 1985, sec. 7.3):
/// Q = Q* - 2 mu F_n [1 - (1 - (delta* - delta_t) / (2 delta_s))^{3/2}], for delta_t from delta* down to -delta*.
inline double mindlin_deresiewicz_unloading(double effective_shear_modulus_pa, double friction_mu, double contact_radius_m,
                                            double normal_force_n, double turning_displacement_m, double turning_load_n,
                                            double displacement_m) {
  const double mu_fn = friction_mu * normal_force_n;
  const double slip = 3.0 * mu_fn / (16.0 * effective_shear_modulus_pa * contact_radius_m);
  const double x = std::clamp((turning_displacement_m - displacement_m) / (2.0 * slip), 0.0, 1.0);
  return turning_load_n - 2.0 * mu_fn * (1.0 - std::pow(1.0 - x, 1.5));
}

}  // namespace millsound::kernels
