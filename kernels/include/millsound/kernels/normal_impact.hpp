#pragma once
// One normal (head-on) impact of a pair under the kernels' own normal contact law, integrated finely: the
// reference a simulated contact is measured against where the law has no closed form (viscous damping), and
// the reference impact the AE amplitude law is normalised to. The force is hertz_mindlin_contact's (contact.hpp),
// so this and the engine evaluate the very same expression; only the integration differs (classical RK4 at
// kNormalImpactSteps steps per Hertz duration here, velocity Verlet at the scene's dt in the engine).
#include "millsound/kernels/contact.hpp"

namespace millsound::kernels {

/// Result of normal_impact(); SI units.
struct NormalImpact {
  double peak_force_n = 0.0;      // max over the contact of F_n = elastic + damping (paper Eq. 4 normal term)
  double max_overlap_m = 0.0;     // delta_max
  double duration_s = 0.0;        // time from first touch (delta = 0) to separation (delta = 0 again)
  double restitution = 0.0;       // rebound speed / impact speed, at separation
};

/// RK4 steps per elastic Hertz contact duration (relative error of the peak force < 1e-7 at e = 0.3..1, tested).
inline constexpr int kNormalImpactSteps = 20000;

/// Head-on impact at approach speed v (> 0) of a pair of effective radius R* and mass m* under `law` (normal
/// part only: Hertz + viscous damping as hertz_mindlin_contact, not clamped at separation). Throws
/// std::invalid_argument for non-positive R*, m* or v.
NormalImpact normal_impact(const ContactLaw& law, double effective_radius_m, double effective_mass_kg,
                           double impact_speed_m_s);

}  // namespace millsound::kernels
