#pragma once
// The contact material (paper Table 2): one struct for the engine (kernels::Material), the drum scene
// (drum::Material) and every adapter, with its allowed ranges (Engine refuses values outside them; the scene
// schema states the same). A plain value type of millsound::values, which depends on nothing.
#include <optional>

namespace millsound::values {

/// Allowed restitution: kMinRestitution < e <= kMaxRestitution (ln e enters the damping law; e = 1 is undamped).
inline constexpr double kMinRestitution = 0.0;
inline constexpr double kMaxRestitution = 1.0;
/// Allowed Poisson ratio: kMinPoissonRatio <= nu < kMaxPoissonRatio (0.5: incompressible, G* and E* diverge).
inline constexpr double kMinPoissonRatio = 0.0;
inline constexpr double kMaxPoissonRatio = 0.5;

/// Elastic, dissipative and frictional properties of a material (paper Table 2 defaults: steel).
struct Material {
  double youngs_modulus_pa = 1.5e10;  // E
  double poisson_ratio = 0.27;        // nu in [kMinPoissonRatio, kMaxPoissonRatio)
  double density_kg_m3 = 7800.0;      // rho
  double restitution = 0.9;           // e in (kMinRestitution, kMaxRestitution]; sets the Tsuji/LIGGGHTS damping
  double friction = 0.3;              // sliding friction mu (Coulomb limit mu |F_n|)
  double rolling_friction = 1e-6;     // mu_r of Eq. 5
  /// Raw viscous normal damping gamma_n in N s/m (F_n = k_n delta + gamma_n v_n). When set it replaces the
  /// restitution-based damping; tangential damping is then gamma_t = gamma_n sqrt(S_t/S_n) = gamma_n
  /// sqrt(4 G*/E*), the LIGGGHTS ratio. Paper Table 2's "normal damping coefficient 1e-6" is read this way
  /// (1e-6 N s/m: practically elastic, e ~ 1). Unset (a scene's 0): damping from restitution.
  std::optional<double> normal_damping_coefficient;
};

}  // namespace millsound::values
