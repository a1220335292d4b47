#pragma once
// The run's monitor samples (monitors.csv, one row every output.monitors_every steps) and their means over a
// window of rotation time — the numbers bench/anchors/physics.sh sets beside LIGGGHTS' and LAMMPS', which
// sample the same quantities with the same definitions.
#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "millsound/drum/summary.hpp"

namespace millsound::drum {

/// One monitor sample, SI units.
struct MonitorSample {
  double t_s = 0.0;                   ///< engine clock
  double kinetic_energy_J = 0.0;      ///< translational + rotational, all balls
  double torque_N_m = 0.0;            ///< torque of the balls on the shell about +z
  double power_W = 0.0;               ///< −T Ω
  double impacts = 0.0, onsets = 0.0; ///< counted impacts and onsets recorded so far
  double omega_rad_s = 0.0;           ///< shell angular velocity
  double ke_translational_J = 0.0;    ///< Σ ½ m v²
  double ke_rotational_J = 0.0;       ///< Σ ½ I ω²
  double shell_contacts = 0.0;        ///< balls touching the shell (overlap > 0; bed.hpp shell_contacts)
  double shell_slip_speed_m_s = 0.0;  ///< mean over those of |v − Ω ẑ × R r̂| (0 when none touches)

  static constexpr std::size_t kColumns = 11;
  std::array<double, kColumns> to_array() const;
  /// From a checkpoint row; rows of 7 (written before the translational/rotational and shell columns) get 0 there.
  static MonitorSample from_array(const std::vector<double>& row);
};

/// monitors.csv: header and one %.17g row per sample.
std::string monitors_csv(const std::vector<MonitorSample>& samples);

/// Means over the samples whose rotation time t − rotation_start_s lies in (from_s, to_s] (summary.json
/// `window`): power, torque, translational and rotational KE per ball, shell contacts and slip speed.
WindowMeans window_means(const std::vector<MonitorSample>& samples, double rotation_start_s, double from_s, double to_s,
                            std::size_t particles);

}  // namespace millsound::drum
