// Defaults (Table 1), validation and name <-> enum tables of the acoustics configuration.
#include "millsound/acoustics/config.hpp"

#include <climits>
#include <cmath>
#include <set>
#include <sstream>
#include <stdexcept>

namespace millsound::acoustics {
namespace {

[[noreturn]] void fail(const std::string& field, double value, const std::string& fix) {
  std::ostringstream message;
  message.precision(17);
  message << "acoustics." << field << " = " << value << ": " << fix;
  throw std::invalid_argument(message.str());
}

void require_positive(const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) fail(field, value, "must be a finite number > 0");
}

void require_finite(const std::string& field, double value) {
  if (!std::isfinite(value)) fail(field, value, "must be a finite number");
}

void validate_body(const std::string& field, const ContactBody& body) {
  require_positive(field + ".radius_m", body.radius_m);
  require_positive(field + ".density_kg_m3", body.density_kg_m3);
  require_positive(field + ".youngs_modulus_pa", body.youngs_modulus_pa);
  require_positive(field + ".wall_youngs_modulus_pa", body.wall_youngs_modulus_pa);
  if (!(body.poisson_ratio > -1.0 && body.poisson_ratio < 0.5))
    fail(field + ".poisson_ratio", body.poisson_ratio, "must lie in (-1, 0.5)");
  if (!(body.wall_poisson_ratio > -1.0 && body.wall_poisson_ratio < 0.5))
    fail(field + ".wall_poisson_ratio", body.wall_poisson_ratio, "must lie in (-1, 0.5)");
  if (!(std::isfinite(body.wall_radius_m) && (body.wall_radius_m == 0.0 || body.wall_radius_m > body.radius_m)))
    fail(field + ".wall_radius_m", body.wall_radius_m, "must be 0 (flat wall) or larger than the ball radius");
}

template <class Enum>
struct Name {
  const char* text;
  Enum value;
};

template <class Enum, std::size_t N>
Enum parse_enum(std::string_view name, const Name<Enum> (&table)[N], const char* what) {
  for (const auto& row : table)
    if (name == row.text) return row.value;
  std::string accepted;
  for (const auto& row : table) accepted += (accepted.empty() ? "" : " | ") + std::string(row.text);
  throw std::invalid_argument(std::string("unknown ") + what + " '" + std::string(name) + "': use " + accepted);
}

template <class Enum, std::size_t N>
const char* enum_name(Enum value, const Name<Enum> (&table)[N]) {
  for (const auto& row : table)
    if (row.value == value) return row.text;
  return "?";
}

constexpr Name<SynthesisMethod> kMethods[] = {
    {"modal", SynthesisMethod::modal}, {"direct", SynthesisMethod::direct}, {"response", SynthesisMethod::response}};
constexpr Name<AmplitudeLaw> kLaws[] = {{"peak_force", AmplitudeLaw::peak_force},
                                        {"energy", AmplitudeLaw::energy},
                                        {"sqrt_energy", AmplitudeLaw::sqrt_energy}};
constexpr Name<SensorMount> kMounts[] = {
    {"shell", SensorMount::shell}, {"lab", SensorMount::lab}, {"plate", SensorMount::plate}};
constexpr Name<GeometryKind> kKinds[] = {{"shell", GeometryKind::shell}, {"plate", GeometryKind::plate}};
constexpr Name<SpectrumWindow> kWindows[] = {{"rect", SpectrumWindow::rect}, {"hann", SpectrumWindow::hann}};

}  // namespace

std::vector<Mode> table1_modes() {
  // Table 1: eps*u_max [Pa], f [kHz -> Hz], phi [rad]; beta = 57 1/s (section 2.2) for all modes.
  return {{5810.0, 4.05, 2.24, 57.0},  {7180.0, 3.38, 1.79, 57.0},  {11600.0, 7.17, 3.13, 57.0},
          {13500.0, 5.68, -2.48, 57.0}, {15900.0, 2.63, 1.71, 57.0}, {21300.0, 5.61, -1.62, 57.0}};
}

void AcousticsConfig::validate() const {
  require_positive("sample_rate_hz", sample_rate_hz);
  if (sample_rate_hz != std::floor(sample_rate_hz) || sample_rate_hz > INT_MAX)
    fail("sample_rate_hz", sample_rate_hz, "must be a whole number of Hz (WAV output stores an integer rate)");
  if (modes.empty()) throw std::invalid_argument("acoustics.modes is empty: give at least one mode {f_hz, amplitude_pa, phase_rad, beta_per_s}");
  for (std::size_t i = 0; i < modes.size(); ++i) {
    const std::string field = "modes[" + std::to_string(i) + "]";
    require_positive(field + ".f_hz", modes[i].f_hz);
    if (modes[i].f_hz >= 0.5 * sample_rate_hz)
      fail(field + ".f_hz", modes[i].f_hz,
           "is at or above the Nyquist frequency sample_rate_hz/2 = " + std::to_string(0.5 * sample_rate_hz) +
               " Hz; raise sample_rate_hz or drop the mode");
    require_finite(field + ".amplitude_pa", modes[i].amplitude_pa);
    require_finite(field + ".phase_rad", modes[i].phase_rad);
    if (!(std::isfinite(modes[i].beta_per_s) && modes[i].beta_per_s >= 0.0))
      fail(field + ".beta_per_s", modes[i].beta_per_s, "must be a finite number >= 0");
  }
  if (!(std::isfinite(alpha_per_m) && alpha_per_m >= 0.0)) fail("alpha_per_m", alpha_per_m, "must be a finite number >= 0");
  validate_body("body", body);
  validate_body("reference.body", reference.body);
  require_positive("reference.speed_mps", reference.speed_mps);
  if (!(std::isfinite(reference.peak_force_N) && reference.peak_force_N >= 0.0))
    fail("reference.peak_force_N", reference.peak_force_N, "must be a finite number >= 0 (0 = elastic Hertz of reference.body)");
  if (geometry.kind == GeometryKind::shell) require_positive("geometry.radius_m", geometry.radius_m);
  if (!(std::isfinite(geometry.length_m) && geometry.length_m >= 0.0))
    fail("geometry.length_m", geometry.length_m, "must be >= 0 (0 = not periodic)");
  require_finite("geometry.drum_angle0_rad", geometry.drum_angle0_rad);
  require_finite("geometry.omega_rad_per_s", geometry.omega_rad_per_s);
  std::set<std::string> names;
  for (std::size_t s = 0; s < sensors.size(); ++s) {
    const Sensor& sensor = sensors[s];
    const std::string field = "sensors[" + std::to_string(s) + "]";
    if (sensor.name.empty() || sensor.name.find_first_of(",\"\n\r") != std::string::npos)
      throw std::invalid_argument("acoustics." + field + ".name '" + sensor.name +
                                  "': give a non-empty name without commas, quotes or newlines (it is a CSV column)");
    if (sensor.name == "t_s" || sensor.name == "f_hz" || !names.insert(sensor.name).second)
      throw std::invalid_argument("acoustics." + field + ".name '" + sensor.name +
                                  "' is used twice or clashes with t_s/f_hz: give each sensor a unique name");
    const bool plate_geometry = geometry.kind == GeometryKind::plate;
    if (plate_geometry != (sensor.mount == SensorMount::plate))
      throw std::invalid_argument("acoustics." + field + ".mount = " + to_string(sensor.mount) + " does not fit geometry " +
                                  to_string(geometry.kind) + ": plate geometry needs plate mounts, shell geometry shell or lab");
    require_finite(field + ".theta_rad", sensor.theta_rad);
    require_finite(field + ".axial_m", sensor.axial_m);
    require_finite(field + ".x_m", sensor.x_m);
    require_finite(field + ".y_m", sensor.y_m);
  }
  if (!(delta_threshold >= 0.0 && delta_threshold < 1.0))
    fail("delta_threshold", delta_threshold, "must lie in [0, 1) (0 keeps every impact)");
  if (!(direct_window_s > 0.0)) fail("direct_window_s", direct_window_s, "must be > 0 (inf = unbounded)");
  if (method == SynthesisMethod::response && response_path.empty())
    throw std::invalid_argument("acoustics.response_path is empty but method = response: give the impulse response file (WAV or CSV)");
  if (spectrum.welch_segments < 1) fail("spectrum.welch_segments", spectrum.welch_segments, "must be >= 1 (1 = no averaging)");
  require_positive("spectrum.peak_band_hz", spectrum.peak_band_hz);
  if (spectrum.top_k < 0) fail("spectrum.top_k", spectrum.top_k, "must be >= 0");
  if (!std::isnan(start_s)) require_finite("start_s", start_s);
  if (!std::isnan(end_s)) require_finite("end_s", end_s);
  if (std::isfinite(start_s) && std::isfinite(end_s) && !(end_s > start_s))
    fail("end_s", end_s, "must be later than start_s = " + std::to_string(start_s));
  if (!(std::isfinite(tail_s) && tail_s >= 0.0)) fail("tail_s", tail_s, "must be a finite number >= 0");
}

SynthesisMethod parse_synthesis_method(std::string_view name) { return parse_enum(name, kMethods, "synthesis method"); }
AmplitudeLaw parse_amplitude_law(std::string_view name) { return parse_enum(name, kLaws, "amplitude law"); }
SensorMount parse_sensor_mount(std::string_view name) { return parse_enum(name, kMounts, "sensor mount"); }
GeometryKind parse_geometry_kind(std::string_view name) { return parse_enum(name, kKinds, "geometry kind"); }
SpectrumWindow parse_spectrum_window(std::string_view name) { return parse_enum(name, kWindows, "spectrum window"); }
const char* to_string(SynthesisMethod method) { return enum_name(method, kMethods); }
const char* to_string(AmplitudeLaw law) { return enum_name(law, kLaws); }
const char* to_string(SensorMount mount) { return enum_name(mount, kMounts); }
const char* to_string(GeometryKind kind) { return enum_name(kind, kKinds); }
const char* to_string(SpectrumWindow window) { return enum_name(window, kWindows); }

}  // namespace millsound::acoustics
