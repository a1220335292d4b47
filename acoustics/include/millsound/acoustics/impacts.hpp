#pragma once
// The impact list: the seam between any DEM (millsound's drum module, or another code's CSV export) and the
// acoustic-emission model. One row per particle-wall contact onset; column arrays; SI units throughout.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <vector>

namespace millsound::acoustics {

using ParticleId = std::uint32_t;  // < 4e9 particles per node
using ImpactIndex = std::size_t;   // impact lists from long runs can exceed 4e9 rows

/// One particle-wall contact onset (a row of ImpactList).
struct Impact {
  double t_s = 0.0;           // onset time [s]
  ParticleId particle = 0;    // particle id
  double x_m = 0.0;           // impact point, lab frame [m] (drum axis = lab z through the origin)
  double y_m = 0.0;
  double z_m = 0.0;
  double theta_rad = 0.0;     // shell angle of the impact point in the DRUM frame [rad] (about +z, from +x)
  double axial_m = 0.0;       // axial position of the impact point [m] (= z_m for the drum)
  double vn_mps = 0.0;        // normal relative speed at onset [m/s], > 0
  double vt_mps = 0.0;        // tangential relative speed at onset [m/s]
  double energy_J = 0.0;      // impact energy E = 1/2 m v_n^2 [J] (paper section 3.1); 0 = unknown
  double peak_force_N = 0.0;  // peak normal force over the contact [N]; 0 = unknown (Hertz estimate used)
  double duration_s = 0.0;    // contact duration [s]; 0 = unknown
  std::uint8_t counted = 1;   // 1 if v_n >= the scene's impact threshold (only these make sound by default)
};

/// Column-wise list of impacts (structure of arrays), one row per contact onset, in any time order.
struct ImpactList {
  std::vector<double> t_s, x_m, y_m, z_m, theta_rad, axial_m, vn_mps, vt_mps, energy_J, peak_force_N,
      duration_s;
  std::vector<ParticleId> particle;
  std::vector<std::uint8_t> counted;  // uint8 (not vector<bool>) so it is a plain contiguous array

  std::size_t size() const { return t_s.size(); }
  bool empty() const { return t_s.empty(); }
  void reserve(std::size_t n);
  void clear();
  void push_back(const Impact& impact);
  /// Row i as a struct (bounds not checked).
  Impact row(std::size_t i) const;
};

/// What the CSV reader needs from the scene to complete a list that lacks some columns.
struct ImpactCsvOptions {
  double particle_mass_kg = 0.0;      // converts energy_J <-> vn_mps when one of them is missing; 0 = unknown
  double impact_threshold_mps = 0.0;  // sets `counted` = (vn >= threshold) when the file has no counted column
  double drum_angle0_rad = 0.0;       // drum angle at t = 0: theta_drum = atan2(y, x) - drum_angle(t)
  double omega_rad_per_s = 0.0;       // drum angular speed about +z (used only when theta_rad is absent)
};

/// Reads any CSV with a header row. Required: `t_s`; the impact point (`theta_rad` and `axial_m`, or `x_m`,
/// `y_m`, `z_m`); `vn_mps` (or `energy_J` plus options.particle_mass_kg). Optional: `particle`, `vt_mps`,
/// `energy_J`, `peak_force_N`, `duration_s`, `counted` and the other point form; any other column is ignored.
/// Missing point forms are derived (drum axis = lab z through the origin; theta from atan2(y, x) minus the
/// drum angle at t; x, y = R_point cos/sin of the lab angle are NOT invented: they stay 0 when absent).
/// Throws std::runtime_error naming file, line, column and the fix on a missing column, empty file,
/// non-numeric or non-finite cell, short/long row, or v_n <= 0; never returns a partial list.
ImpactList read_impacts_csv(const std::filesystem::path& path, const ImpactCsvOptions& options = {});

/// The drum angle at t = 0 (drum_angle0, config.hpp) of a drum turning at omega, from an impact list's own two
/// point forms: lab angle atan2(y, x) − drum-frame θ − Ω t, circular mean over the rows that carry a lab
/// position (x_m, y_m not both 0). Lab-mounted sensors need it to place a re-read list relative to the drum.
/// Throws std::invalid_argument naming the fix when no row has a lab position, or naming the first row
/// (file line, time) whose angles do not follow one constant speed (the list was recorded at another speed).
double drum_angle0_from_impacts(const ImpactList& impacts, double omega_rad_per_s);

/// Writes every column with a header row, full double precision (%.17g), atomically (temp file + rename).
void write_impacts_csv(const std::filesystem::path& path, const ImpactList& impacts);

}  // namespace millsound::acoustics
