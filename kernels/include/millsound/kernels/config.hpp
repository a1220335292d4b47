#pragma once
// Plain configuration structs of the DEM engine (SI units throughout; every default is stated).
#include <array>
#include <optional>
#include <vector>

#include "millsound/kernels/material.hpp"
#include "millsound/kernels/types.hpp"

namespace millsound::kernels {

/// Simulation box: [lo, hi) per axis; periodic axes wrap, on the others a particle outside is an error.
struct DomainBox {
  Vec3 lo{-1.0, -1.0, -1.0};
  Vec3 hi{1.0, 1.0, 1.0};
  std::array<bool, 3> periodic{false, false, false};
};

/// Rectangular lifter bars fixed to the cylinder shell, rotating with it (full axial length).
struct Lifters {
  int count = 0;             // 0 = no lifters (the scene pays nothing for them)
  double height_m = 0.0;     // radial height above the shell
  double width_m = 0.0;      // tangential width
  double phase_rad = 0.0;    // drum-frame angle of lifter 0 (lifter k sits at phase + 2 pi k / count)
};

/// Inner surface of a cylinder, axis parallel to z through (centre_x, centre_y), rotating about +z.
struct CylinderWall {
  double radius_m = 0.3175;
  double centre_x_m = 0.0;
  double centre_y_m = 0.0;
  double angular_velocity_rad_s = 0.0;  // Omega about +z (counter-clockwise seen from +z); settable later
  Lifters lifters;
};

/// Flat infinite plane; particles live on the side the normal points to. Optional rigid translation velocity.
struct PlaneWall {
  Vec3 point_m{0.0, 0.0, 0.0};
  Vec3 normal{0.0, 1.0, 0.0};  // need not be unit; normalised at construction
  Vec3 velocity_m_s{0.0, 0.0, 0.0};
};

/// The compile-time features of a kernel variant (see variants.hpp for the single table).
struct Features {
  bool rolling_friction = true;    // Eq. 5 rolling torque
  bool tangential_history = true;  // Mindlin spring + Coulomb limit (off: frictionless, no history stored)
  bool damping = true;             // normal + tangential viscous damping
  bool polydisperse = false;       // per-particle radius/mass/inertia arrays (off: scalars)
  bool wall_events = false;        // record wall-contact onsets/ends
  bool lifters = false;            // lifter-bar contacts
  bool materials = false;          // per-particle material index (several particle materials; needs polydisperse)
  constexpr bool operator==(const Features&) const = default;
};

/// Contact properties of a pair of two different particle materials a != b: LIGGGHTS' per-type-pair matrices
/// (fix property/global coefficientRestitution / coefficientFriction / coefficientRollingFriction
/// peratomtypepair, LIGGGHTS 3.x manual, gran model hertz): each pair of types has its own restitution and
/// friction, given, not mixed from the two materials. E*, G* (laws.hpp) come from the two materials.
struct PairContact {
  int material_a = 0;
  int material_b = 1;
  double restitution = 0.9;                           // e of the pair, as Material::restitution
  double friction = 0.3;                              // mu of the pair
  double rolling_friction = 0.0;                      // mu_r of the pair
  std::optional<double> normal_damping_coefficient;   // raw gamma_n of the pair, as Material's
};

/// Everything the engine needs; validated at Engine construction (messages name the field and the fix).
struct EngineConfig {
  Material particle_material;  // particle material 0 (the only one of a drum scene)
  Material wall_material;
  /// More particle materials: material k >= 1 is extra_particle_materials[k - 1] (ParticleInit::material picks
  /// a ball's). Non-empty selects the per-particle-material kernel variant (needs polydisperse = true: each
  /// ball's mass from its material's density); empty (every drum scene) costs nothing.
  std::vector<Material> extra_particle_materials;
  /// The restitution, friction and rolling friction of each pair of two different particle materials (one
  /// entry per pair, either order). A pair of one material uses that material's own, as particle_material's.
  std::vector<PairContact> pair_contacts;
  double particle_radius_m = 6.35e-3;  // the radius of a mono-sized scene; in a polydisperse one the default
                                       // radius for ParticleInit::radius_m == 0
  bool polydisperse = false;           // per-particle radii allowed (compile-time variant)
  Vec3 gravity_m_s2{0.0, -9.81, 0.0};
  /// Time step. If 0, dt = dt_rayleigh_fraction x rayleigh_time(smallest particle).
  double dt_s = 0.0;
  double dt_rayleigh_fraction = 0.2;
  /// Refusal limits: dt must be <= max_dt_rayleigh_fraction x Rayleigh time, and when max_impact_speed_m_s
  /// > 0, a Hertz contact at that speed must span >= min_steps_per_contact steps.
  double max_dt_rayleigh_fraction = 0.25;
  double max_impact_speed_m_s = 0.0;
  double min_steps_per_contact = 10.0;
  double skin_m = 2e-3;  // Verlet skin: list cutoff = r_i + r_j + skin, rebuilt when a particle moved > skin/2
  DomainBox domain;
  std::optional<CylinderWall> cylinder;
  std::vector<PlaneWall> planes;
  bool record_wall_events = false;
  /// Guard: overlap delta / min(R_i, R_j) above this throws NumericalError. 0.05 is ~3x the wall overlap of a
  /// 3 m/s steel-on-steel Hertz impact at Table 2 properties (delta/R = 0.017), so only blow-ups trip it.
  double max_overlap_ratio = 0.05;
  /// Guard: a particle whose centre is further than escape_margin_radii x R outside the cylinder has escaped.
  double escape_margin_radii = 1.0;
  /// Force a variant that includes at least the features the scene needs (benchmarks/tests); empty = minimal.
  std::optional<Features> force_features;
};

/// The neighbour list's cutoff, 2 r_max + skin [m]: the cell edge and the farthest pair the list holds.
constexpr double list_cutoff_m(double max_radius_m, double skin_m) { return 2.0 * max_radius_m + skin_m; }
/// The shortest periodic box side the neighbour search accepts: minimum image needs L >= 2 x the list cutoff
/// (neighbour.cpp, setup_grid).
constexpr double min_periodic_length_m(double max_radius_m, double skin_m) { return 2.0 * list_cutoff_m(max_radius_m, skin_m); }

/// One particle to insert. radius_m == 0 means config.particle_radius_m.
struct ParticleInit {
  Vec3 position_m;
  Vec3 velocity_m_s;
  Vec3 angular_velocity_rad_s;
  double radius_m = 0.0;
  int material = 0;  // particle material (0 = particle_material; k >= 1: extra_particle_materials[k - 1])
};

}  // namespace millsound::kernels
