#pragma once
// Plain parameter structs of the acoustic-emission model (paper Eqs. 1-3, Table 1) and of its synthesis,
// spectrum and peak analysis. The drum scene parser fills these from TOML; every default is resolved here.
// Units are SI; each field says its unit and default. validate() names the offending field.
#include <cmath>
#include <filesystem>
#include <limits>
#include <numbers>
#include <string>
#include <string_view>
#include <vector>

namespace millsound::acoustics {

/// One vibration mode of Eq. 2: u_i(t) = u_max e^{-beta t} sin(2 pi f t + phi) for t >= t_impact, 0 before.
struct Mode {
  double f_hz = 0.0;          // frequency f_i [Hz]
  double amplitude_pa = 0.0;  // pressure amplitude eps*u_i,max [Pa] for the reference impact at distance 0
  double phase_rad = 0.0;     // phase phi_i [rad]
  double beta_per_s = 57.0;   // temporal attenuation beta [1/s] (paper 2.2: 57, signal gone after ~50 ms)
};

/// Table 1 of the paper (12.7 mm steel ball at 1.2 m/s on a steel plate), beta = 57 1/s for every mode.
std::vector<Mode> table1_modes();

/// How u_max scales with the actual impact relative to the reference impact Table 1 is calibrated for.
enum class AmplitudeLaw {
  peak_force,   // scale = F_peak / F_peak,ref (peak normal force; default). F_peak from the list, or Hertz(v_n)
  energy,       // scale = E / E_ref, E = 1/2 m v_n^2
  sqrt_energy,  // scale = sqrt(E / E_ref) (= v_n / v_ref for equal masses)
};

/// A sphere hitting a wall, for the analytic Hertz peak force and the impact energy.
struct ContactBody {
  double radius_m = 6.35e-3;           // ball radius R [m] (paper: d = 12.7 mm)
  double density_kg_m3 = 7.8e3;        // ball density [kg/m^3] (Table 2)
  double youngs_modulus_pa = 1.5e10;   // ball Young's modulus E [Pa] (Table 2, softened DEM value)
  double poisson_ratio = 0.27;         // ball Poisson ratio (Table 2)
  double wall_youngs_modulus_pa = 1.5e10;  // wall Young's modulus [Pa]
  double wall_poisson_ratio = 0.27;        // wall Poisson ratio
  double wall_radius_m = 0.0;  // radius of curvature of the concave wall [m]; 0 = flat (1/R* = 1/R - 1/R_wall)
};

/// The impact Table 1 was calibrated for. The default materials equal the default ContactBody, so with a
/// softened DEM modulus the peak_force ratio depends only on speed and size (moduli cancel); set real steel
/// (E = 2.0e11 Pa, nu = 0.3) here and in the body to compare with real-steel forces instead.
struct ReferenceImpact {
  ContactBody body{};        // default: 12.7 mm steel ball (radius 6.35e-3 m) on steel
  double speed_mps = 1.2;    // impact speed of the pendulum experiment (Takahagi et al., paper 2.2) [m/s]
  /// Peak normal force of this impact under the DEM's own contact law [N] (with its damping), so that the
  /// simulated reference impact gives scale 1, i.e. Table 1, under the peak_force law. The drum sets it from
  /// the scene's law (kernels::normal_impact); 0 = the elastic Hertz peak of `body` at speed_mps, right only
  /// for an undamped law (at e = 0.9 the damped peak is 0.943 x the elastic one).
  double peak_force_N = 0.0;
};

/// Where a sensor sits.
enum class SensorMount {
  shell,  // on the drum shell, rotating with it (wireless accelerometer): theta_rad is in the DRUM frame
  lab,    // fixed in the lab next to the shell: theta_rad is the lab-frame angle (about +z from +x)
  plate,  // on a flat plate (plate_impact scene): position (x_m, y_m) in the plate plane (lab x-y)
};

/// One sensor. Fields not used by its mount are ignored.
struct Sensor {
  std::string name = "sensor";    // column name in signal.csv / spectrum.csv and key in the summary
  SensorMount mount = SensorMount::shell;
  double theta_rad = 0.0;         // shell angle [rad] (drum frame for shell, lab frame for lab mounts)
  double axial_m = 0.0;           // axial position on the shell [m] (shell and lab mounts)
  double x_m = 0.0;               // plate-plane position [m] (plate mount)
  double y_m = 0.0;
};

enum class GeometryKind {
  shell,  // cylinder of radius radius_m about lab z; x = surface (geodesic) distance on the unrolled shell
  plate,  // flat plate in the lab x-y plane; x = in-plane distance hypot(dx, dy)
};

/// Surface on which the distance x of Eq. 1 is measured from the impact point to the sensor at impact time.
/// Shell: x = sqrt((R dtheta)^2 + daxial^2), the geodesic on the unrolled cylinder, with dtheta wrapped to
/// [-pi, pi] (the shorter way round) and, when length_m > 0 (axially periodic DEM), daxial taken to the
/// NEAREST periodic image (|daxial| <= L/2); farther images are neglected (each is >= L/2 farther, so with
/// the default alpha their delta is at least 2^(-L/0.1 m) smaller).
struct Geometry {
  GeometryKind kind = GeometryKind::shell;
  double radius_m = 0.3175;        // shell radius R [m] (Table 2: D = 635 mm)
  double length_m = 0.0;           // axial period length [m]; 0 = not periodic
  double drum_angle0_rad = 0.0;    // drum rotation angle at t = 0 [rad]: theta_lab = theta_drum + drum_angle(t)
  double omega_rad_per_s = 0.0;    // drum angular speed about +z [rad/s]: drum_angle(t) = angle0 + omega t
};

/// Drum angle [rad] at time t of a drum turning at constant omega that stood at angle_ref at time t_ref:
/// angle_ref + omega (t - t_ref), so theta_lab = theta_drum + drum_angle (Geometry: angle_ref = drum_angle0_rad
/// at t_ref = 0). The one formula of the mill's recorder, the CSV reader and the source preparation; T is
/// double or a SIMD vector of times.
template <class T>
inline T drum_angle(T t_s, double omega_rad_per_s, double angle_ref_rad, double t_ref_s = 0.0) {
  return angle_ref_rad + omega_rad_per_s * (t_s - t_ref_s);
}

/// Its inverse: the angle at t = 0 of a drum turning at omega that stands at angle_rad at time t_s.
inline double drum_angle0(double angle_rad, double omega_rad_per_s, double t_s) { return angle_rad - omega_rad_per_s * t_s; }

enum class SynthesisMethod {
  modal,     // exact complex one-pole recursion per mode and sensor (default)
  direct,    // paper's formulation: each impact adds its modes over a truncation window (reference)
  response,  // arbitrary impulse response (WAV/CSV) convolved with the impact train (FFTW overlap-add)
};

enum class SpectrumWindow { rect, hann };

/// Spectrum and peak options. Amplitude spectrum is single-sided in Pa: a sinusoid of amplitude A reads A.
struct SpectrumOptions {
  SpectrumWindow window = SpectrumWindow::rect;  // rectangular as the paper; hann optional
  int welch_segments = 1;        // 1 = one FFT over the whole signal; K > 1 = Welch, K segments, 50% overlap
  double peak_band_hz = 500.0;   // P_i = spectrum maximum within f_i +- peak_band_hz [Hz]
  int top_k = 6;                 // number of global top local maxima reported besides P_1..P_m
};

/// Most values (samples x sensors) one synthesis may hold: 1e8, i.e. 1000 s at 100 kHz at one sensor, 0.8 GB
/// as doubles in memory (the spectrum's FFT buffer doubles it) and about 2.5 GB of signal.csv. A longer window is
/// refused before any work (std::invalid_argument from signal_grid, SceneError from a scene's recording window).
inline constexpr double kMaxSignalValues = 1e8;

/// Everything the acoustics module needs besides the impact list.
struct AcousticsConfig {
  std::vector<Mode> modes = table1_modes();               // Eq. 2 modes (any number >= 1)
  double alpha_per_m = std::numbers::ln2 / 0.05;          // spatial attenuation alpha [1/m]: delta halves per 50 mm
  AmplitudeLaw amplitude_law = AmplitudeLaw::peak_force;  // u_max scaling law
  ReferenceImpact reference{};                            // impact Table 1 is calibrated for
  ContactBody body{};                                     // the impacting balls and the wall
  std::vector<Sensor> sensors{};                          // at least one for synthesis
  Geometry geometry{};
  double delta_threshold = 1e-3;   // impacts with delta(x) < this are skipped at that sensor (1e-3 ~ 0.5 m)
  double sample_rate_hz = 1e5;     // sampling rate [Hz] (paper: 1e5); must be an integer for WAV output
  SynthesisMethod method = SynthesisMethod::modal;
  double direct_window_s = 0.05;   // direct: truncation window [s] (paper: 50 ms); inf = unbounded
  std::filesystem::path response_path{};  // response: impulse response file (WAV or CSV, first channel) at
                                          // sample_rate_hz, the signal of the REFERENCE impact at distance 0
  SpectrumOptions spectrum{};
  bool counted_only = true;        // use only impacts with counted = 1
  double start_s = std::numeric_limits<double>::quiet_NaN();  // signal start [s]; NaN = first used impact
  double end_s = std::numeric_limits<double>::quiet_NaN();    // signal end [s]; NaN = last used impact + tail_s
  double tail_s = 0.05;            // ring-out kept after the last impact when end_s is NaN [s]

  /// Throws std::invalid_argument naming the field (e.g. "acoustics.modes[2].f_hz"), its value and the fix.
  void validate() const;
};

/// "modal" | "direct" | "response" -> enum; throws std::invalid_argument listing the accepted names.
SynthesisMethod parse_synthesis_method(std::string_view name);
AmplitudeLaw parse_amplitude_law(std::string_view name);      // "peak_force" | "energy" | "sqrt_energy"
SensorMount parse_sensor_mount(std::string_view name);        // "shell" | "lab" | "plate"
GeometryKind parse_geometry_kind(std::string_view name);      // "shell" | "plate"
SpectrumWindow parse_spectrum_window(std::string_view name);  // "rect" | "hann"
const char* to_string(SynthesisMethod method);
const char* to_string(AmplitudeLaw law);
const char* to_string(SensorMount mount);
const char* to_string(GeometryKind kind);
const char* to_string(SpectrumWindow window);

}  // namespace millsound::acoustics
