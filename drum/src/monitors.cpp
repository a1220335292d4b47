// Monitor samples: the shell-contact measure, monitors.csv and the window means of summary.json.
#include "millsound/drum/monitors.hpp"

#include <cmath>
#include <cstdio>

namespace millsound::drum {

std::array<double, MonitorSample::kColumns> MonitorSample::to_array() const {
  return {t_s, kinetic_energy_J, torque_N_m, power_W, impacts, onsets, omega_rad_s, ke_translational_J, ke_rotational_J,
          shell_contacts, shell_slip_speed_m_s};
}

MonitorSample MonitorSample::from_array(const std::vector<double>& r) {
  auto at = [&](std::size_t k) { return k < r.size() ? r[k] : 0.0; };
  MonitorSample m;
  m.t_s = at(0), m.kinetic_energy_J = at(1), m.torque_N_m = at(2), m.power_W = at(3), m.impacts = at(4), m.onsets = at(5);
  m.omega_rad_s = at(6), m.ke_translational_J = at(7), m.ke_rotational_J = at(8), m.shell_contacts = at(9);
  m.shell_slip_speed_m_s = at(10);
  return m;
}

std::string monitors_csv(const std::vector<MonitorSample>& samples) {
  std::string s = "t_s,kinetic_energy_J,torque_N_m,power_W,impacts,onsets,omega_rad_s,ke_translational_J,ke_rotational_J,"
                  "shell_contacts,shell_slip_speed_mps\n";
  char buf[512];
  for (const MonitorSample& m : samples) {
    std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.0f,%.0f,%.17g,%.17g,%.17g,%.0f,%.17g\n", m.t_s, m.kinetic_energy_J,
                  m.torque_N_m, m.power_W, m.impacts, m.onsets, m.omega_rad_s, m.ke_translational_J, m.ke_rotational_J,
                  m.shell_contacts, m.shell_slip_speed_m_s);
    s += buf;
  }
  return s;
}

WindowMeans window_means(const std::vector<MonitorSample>& samples, double rotation_start_s, double from_s, double to_s,
                         std::size_t particles) {
  constexpr double kEdge = 1e-9;  // s: a sample on the window's end belongs to it despite rounding of t
  double power = 0.0, torque = 0.0, ke_t = 0.0, ke_r = 0.0, contacts = 0.0, slip = 0.0;
  std::size_t n = 0;
  for (const MonitorSample& m : samples) {
    const double t = m.t_s - rotation_start_s;
    if (!(t > from_s + kEdge && t <= to_s + kEdge)) continue;
    power += m.power_W, torque += m.torque_N_m, ke_t += m.ke_translational_J, ke_r += m.ke_rotational_J;
    contacts += m.shell_contacts, slip += m.shell_slip_speed_m_s;
    ++n;
  }
  WindowMeans w;
  w.from_rotation_s = from_s;
  w.to_rotation_s = to_s;
  w.samples = n;
  if (n == 0) return w;
  const double k = 1.0 / static_cast<double>(n), per_ball = particles ? 1.0 / static_cast<double>(particles) : 0.0;
  w.power_W = power * k;
  w.torque_N_m = torque * k;
  w.ke_translational_per_ball_J = ke_t * k * per_ball;
  w.ke_rotational_per_ball_J = ke_r * k * per_ball;
  w.shell_contacts = contacts * k;
  w.shell_slip_speed_mps = slip * k;
  return w;
}

}  // namespace millsound::drum
