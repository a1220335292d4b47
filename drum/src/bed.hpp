#pragma once
// Measurements of a bed of balls in the drum, taken on the engine's particles (private to drum/src): the filling
// level and solid fraction (the fill's and the summary's), the bed's rotation, free surface and flight (the flow
// regime's measures), the balls on the shell (monitors.csv), and the VTK snapshot of the particles.
#include <cstddef>
#include <filesystem>

#include "millsound/drum/scene.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/kernels/engine.hpp"

namespace millsound::drum {

/// Area of the circular segment of a circle of radius R below the horizontal line y = h (centre at 0):
/// R² acos(h/R) − h √(R² − h²).
double segment_area_below(double radius_m, double height_m);

/// Filling level of a settled bed: in bins of width d along x the bed reaches from the shell up to the highest
/// ball top (y + r) in the bin; FL = the area under this surface profile, inside the circle, / πR² (voids
/// included; an uneven or heaped surface is measured as it is).
double measure_fill_level(const kernels::ParticleView& particles, double drum_radius_m);

/// The achieved filling level of a settled bed by volume balance (the definition behind the fill count).
struct FillMeasure {
  double fill_level = 0.0;           // Σ V_i / (φ_bulk π R² L): the cross-section a bed of the bulk solid fraction fills
  double bulk_solid_fraction = 0.0;  // φ_bulk: ball volume / volume in the bed's interior (0 if too small to measure)
  double envelope_fill_level = 0.0;  // measure_fill_level: the area under the ball-top profile (upper bound)
};

/// φ_bulk counts the balls whose centres lie in the bed's interior — more than 2 d_max inside the shell and
/// more than 2 d_max below the ball-top profile — so the wall layer's and the rough surface's extra voids do
/// not count; FL = Σ V_i / (φ_bulk π R² L). An interior smaller than 10 d_max² (a very low fill) falls back
/// to the envelope.
FillMeasure measure_fill(const kernels::ParticleView& particles, double drum_radius_m, double length_m);

/// Mean angular velocity of the bed about the drum axis, Σ m (x v_y − y v_x) / Σ m (x² + y²) [rad/s].
double bed_angular_velocity(const kernels::ParticleView& particles);

/// Mean angular velocity about the axis of the balls within 1.5 diameters of the shell [rad/s]: equal to Ω
/// when the outer layer co-rotates with the shell, below it when the bed slips on a smooth wall.
double shell_layer_angular_velocity(const kernels::ParticleView& particles, double drum_radius_m);

/// Dynamic angle of repose [rad]: slope angle of a straight line fitted (least squares) to the free surface,
/// the highest ball top in bins of width 2 d_max along x, over the bins whose surface point lies more than
/// 3 d_max inside the shell. Positive when the surface rises towards +x, the side a counter-clockwise shell
/// lifts the bed on. 0 with fewer than 3 such bins.
double free_surface_angle(const kernels::ParticleView& particles, double drum_radius_m);

/// Fraction of the balls turning with the shell at more than half its angular speed, (x v_y − y v_x)/r² >
/// Ω/2: the passive region carried up by the shell (the rest flows down in the active layer, or slips).
double corotating_fraction(const kernels::ParticleView& particles, double omega_rad_s);

/// Fraction of the balls in free flight above the bed, the cataracting curtain: balls with at most
/// kAirborneMaxNeighbours other ball centres within kAirborneNeighbourRadius d_max (summary.hpp; minimum image
/// along the periodic axis of length length_m) and more than d_max / 2 off the shell. A ball in the dense bed or
/// in the cascading layer has 6-12 such neighbours even while its contacts rattle open and shut; a ball thrown off
/// the shoulder has 0-2. Cell grid of 1.5 d_max cells, O(N); fixed-order count (deterministic).
double airborne_fraction(const kernels::ParticleView& particles, double drum_radius_m, double length_m);

/// Axial layering of a bed, 0 (balls spread evenly along the axis) … 1 (all in planes): the largest axial
/// structure factor max_k |(1/N) Σ_i exp(2πi k z_i / L)| over k = 1 … max(1, round(L / d_max)), L the periodic
/// length. A bed of balls in K equally spaced axial planes — the old peer decks' lattice with layer spacing d,
/// a 2D system in disguise — has 1 at k = K; N balls at random positions along the axis ~ √(π/4N) (0.05 at N = 300).
double axial_layering(const kernels::ParticleView& particles, double length_m);

/// Share of the kinetic energy of translation that is axial, √(Σ v_z² / Σ |v|²): exactly 0 for balls kept in
/// axial planes (no contact has an axial component), of order 0.1–0.3 in a flowing 3D bed. 0 at rest.
double axial_velocity_fraction(const kernels::ParticleView& particles);

/// The balls touching the cylinder shell and their speed relative to it (a monitor sample's, monitors.hpp).
struct ShellContacts {
  std::size_t count = 0;             ///< centre further than R − r_i from the axis (overlap r + r_i − R > 0, as the wall kernel)
  double mean_slip_speed_m_s = 0.0;  ///< mean |v_i − Ω ẑ × R r̂_i|: ball centre against the shell surface at the contact
};
ShellContacts shell_contacts(const kernels::ParticleView& particles, double drum_radius_m, double omega_rad_s);

/// Writes the particles as a VTK PolyData file (.vtp, ASCII, %.9g): id, radius, velocity, angular velocity,
/// speed (ParaView). bed_io.hpp read_bed reads it back (to 9 digits: a run from it is close to, not bitwise, the original).
void write_vtp(const std::filesystem::path& file, const kernels::ParticleView& particles, double time_s);

}  // namespace millsound::drum
