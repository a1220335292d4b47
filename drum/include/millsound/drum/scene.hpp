#pragma once
// A millsound scene: plain structs in SI units with every default resolved, parsed from TOML.
// The schema (every key, its unit, default, allowed range and meaning) lives in one table in scene.cpp;
// drum/SCENE_KEYS.md is generated from it (`millsound keys`), and a test checks the two agree.
#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/config.hpp"
#include "millsound/values/material.hpp"

namespace millsound::drum {

/// Bad scene input: the message names the key, the file:line:column (or the --set override) and the fix.
class SceneError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a scene simulates: the rotating drum (paper section 3), one ball hitting a plate (section 2.2) or two
/// balls colliding ([collision]).
enum class SceneKind { drum, plate_impact, sphere_collision };
/// How the run decides the steady state (time.steady): "auto" (KE and power settle) or "fixed" (time.steady_s).
enum class SteadyMode { automatic, fixed };
/// Whether a size distribution's fractions count particles or mass.
enum class SizeBasis { number, mass };
/// How the bed is made (drum.fill): "compact" (lattice surplus, damped packing, cut to FL) or "pour" (random
/// insertion, settling).
enum class FillMethod { compact, pour };
/// Which beds a run writes (output.beds): "none", "data" (LAMMPS data files), "native" (.msbed) or "both".
enum class BedOutput { none, data, native, both };
/// The scene-file names of these (the acoustics enums of the scene have theirs in acoustics/config.hpp).
const char* to_string(SceneKind kind);
const char* to_string(SteadyMode mode);
const char* to_string(SizeBasis basis);
const char* to_string(FillMethod method);
const char* to_string(BedOutput beds);

/// Contact material of the balls or of the wall (Hertz–Mindlin, paper Table 2): the engine's one Material
/// (millsound::values, kernels::Material too).
/// A scene's normal_damping_coefficient of 0 leaves it unset (damping from restitution); the wall's density is
/// the balls' (it enters only the wall's Rayleigh time).
using Material = values::Material;

/// Optional polydisperse size distribution; empty = mono-sized at ParticleSpec::diameter_m (the paper).
struct SizeDistribution {
  std::vector<double> diameters_m;
  std::vector<double> fractions;  ///< normalised to sum 1 after parsing
  SizeBasis basis = SizeBasis::number;
};

struct ParticleSpec {
  double diameter_m = 0.0127;
  Material material;                 ///< with the balls' density (particles.density_kg_m3)
  SizeDistribution size_distribution;
};

/// Lifter bars on the shell; count 0 = smooth shell (and no lifter cost).
struct Lifters {
  int count = 0;
  double height_m = 0.0;
  double width_m = 0.0;
};

struct DrumSpec {
  double diameter_m = 0.635;
  double length_m = 0.0;     ///< periodic axial length; resolved to 4 particle diameters when not given
  double fill_level = 0.5;   ///< fraction of the cross-section occupied by the bed, voids included
  double rpm = 45.0;
  double ramp_s = 0.1;       ///< linear spin-up time from rest to rpm
  int particle_count = 0;    ///< > 0: exactly this many balls (same scene as a peer code's); 0: from fill_level
  FillMethod fill = FillMethod::compact;
  std::string initial_state;     ///< bed file to start from instead of a fill (resolved path; "" = fill)
  Lifters lifters;
};

struct TimeSpec {
  double dt_s = 0.0;                  ///< resolved: given, or dt_rayleigh_fraction × Rayleigh time
  double dt_rayleigh_fraction = 0.2;
  double skin_m = 0.0;                ///< Verlet skin; resolved to 2 mm × d / 12.7 mm (the anchor's 2 mm)
  double settle_s = 0.3;
  SteadyMode steady = SteadyMode::automatic;  ///< auto (KE and power within tolerance) or fixed (steady_s)
  double steady_s = 4.0;              ///< fixed: rotation time before recording (paper: 4 s)
  double steady_tolerance = 0.05;     ///< auto: relative change of window means of KE and power
  double steady_window_s = 0.25;      ///< auto: length of the averaging windows compared
  double record_s = 0.2;              ///< recording window (paper: 0.2 s)
  double max_s = 20.0;                ///< auto: give up (error) if no steady state by this rotation time
};

struct ImpactSpec {
  bool enabled = true;
  double min_normal_velocity_mps = 0.1;  ///< an onset counts as an impact from this v_n on (see SCENE_KEYS.md)
};

/// One vibration mode of the AE model (paper Eq. 2, Table 1).
struct ModeSpec {
  double f_hz = 0.0;
  double amplitude_pa = 0.0;   ///< ε·u_max at the reference impact
  double phase_rad = 0.0;
  double beta_per_s = 0.0;     ///< temporal attenuation; resolved to acoustics.beta_per_s when not given
};

/// An AE sensor: on the drum shell (angle, axial position) or, in plate_impact, at a distance from the impact.
struct SensorSpec {
  std::string name;
  double theta_rad = 0.0;      ///< shell angle about +z from +x (drum frame for shell mounts; the bottom is −π/2)
  double axial_m = 0.0;
  acoustics::SensorMount mount = acoustics::SensorMount::shell;  ///< shell (turns with the drum), lab (fixed), plate
  double distance_m = 0.0;     ///< plate_impact: in-plane distance from the impact point
};

struct AcousticsSpec {
  bool enabled = true;                 ///< synthesise when the scene has sensors
  acoustics::SynthesisMethod method = acoustics::SynthesisMethod::modal;
  double sample_rate_hz = 1e5;
  double beta_per_s = 57.0;
  double halving_distance_m = 0.05;    ///< δ(x) = exp(−αx), α = ln2 / halving_distance_m
  acoustics::AmplitudeLaw amplitude_law = acoustics::AmplitudeLaw::peak_force;
  double window_s = 0.05;              ///< direct: truncation window (paper: 50 ms)
  double min_attenuation = 1e-3;       ///< skip impacts whose δ(x) is below this
  std::string response_file;           ///< response: impulse response (WAV or CSV)
  bool counted_only = true;            ///< synthesise only counted impacts
  acoustics::SpectrumWindow spectrum_window = acoustics::SpectrumWindow::rect;
  int welch_segments = 1;
  double peak_band_hz = 500.0;
  int top_k = 6;
  std::vector<ModeSpec> modes;         ///< resolved to Table 1 when not given
  std::vector<SensorSpec> sensors;
};

struct OutputSpec {
  std::int64_t vtk_every = 0;        ///< steps between VTK snapshots; 0 = none
  std::int64_t monitors_every = 200; ///< steps between monitors.csv rows
  bool snapshots = true;             ///< final cross-section snapshot (final.vtp)
  BedOutput beds = BedOutput::none;  ///< settled and final beds (bed_io.hpp)
  std::vector<double> means_window_s;  ///< [from, to] s of rotation for the summary's `window` means; empty = the recording window
};

/// The single-impact calibration scene of paper section 2.2.
/// The plate lies in the lab x–z plane (normal +y); the ball comes in along +x, tilted from the normal.
struct PlateSpec {
  double impact_speed_mps = 1.2;     ///< speed of the ball at first contact (normal part: × cos incident angle)
  double incident_angle_deg = 0.0;   ///< from the plate normal, in the x–y plane
  std::vector<double> spin_rad_s = {0.0, 0.0, 0.0};  ///< angular velocity at first contact (+z spin = back-spin)
  double gap_m = 1e-4;               ///< initial gap between ball and plate
  double after_s = 1e-3;             ///< simulated time after the contact ends
};

/// Two balls colliding (scene kind sphere_collision): sphere 2 below sphere 1, the contact normal +y from 2 to 1,
/// touching at the origin; velocities and spins are those at first contact. Sphere 2's elastic constants and
/// density may differ from the particles' (collision_material_2); the pair's restitution and friction are the
/// particles'.
struct CollisionSpec {
  double diameter_2_m = 0.0;         ///< sphere 2; resolved to particles.diameter_m when not given
  double youngs_modulus_2_pa = 0.0;  ///< sphere 2; resolved to particles.youngs_modulus_pa when not given
  double poisson_ratio_2 = 0.0;      ///< sphere 2; resolved to particles.poisson_ratio when not given
  double density_2_kg_m3 = 0.0;      ///< sphere 2; resolved to particles.density_kg_m3 when not given
  std::vector<double> velocity_1_mps = {0.0, -1.0, 0.0};
  std::vector<double> velocity_2_mps = {0.0, 0.0, 0.0};
  std::vector<double> spin_1_rad_s = {0.0, 0.0, 0.0};
  std::vector<double> spin_2_rad_s = {0.0, 0.0, 0.0};
  double gap_m = 1e-4;               ///< initial surface gap
  double after_s = 0.0;              ///< simulated time after the contact ends
};

struct Scene {
  SceneKind kind = SceneKind::drum;
  std::uint64_t seed = 1;
  std::string name;                  ///< resolved to the file stem when not given
  std::vector<double> gravity_m_s2 = {0.0, -9.81, 0.0};  ///< gravity vector (a drum scene's points along −y)
  ParticleSpec particles;
  Material wall;                     ///< resolved to the particle material where not given
  DrumSpec drum;
  TimeSpec time;
  ImpactSpec impacts;
  AcousticsSpec acoustics;
  OutputSpec output;
  PlateSpec plate;
  CollisionSpec collision;
  std::string source;                ///< file the scene came from ("" for built-in/defaults)
};

/// One `--set section.key=value` override; the value is parsed as TOML (bare words as strings).
struct Override {
  Override(std::string k, std::string v, std::string where = {}) : key(std::move(k)), value(std::move(v)), given_as(std::move(where)) {}
  std::string key;
  std::string value;
  std::string given_as;  ///< where messages say it came from; empty = "command line '--set key=value'"
};

/// Parses "section.key=value" into an Override; throws SceneError naming the text when there is no '='.
Override parse_override(const std::string& text);

/// Parses a scene file, applies overrides, validates every key and resolves every default.
Scene load_scene(const std::filesystem::path& file, const std::vector<Override>& overrides = {});

/// Parses scene TOML text (`origin` names it in messages), applies overrides, validates and resolves.
Scene parse_scene(const std::string& toml_text, const std::string& origin,
                  const std::vector<Override>& overrides = {});

/// Every resolved key with its value, nested by section (the summary.json "scene" object).
nlohmann::json scene_to_json(const Scene& scene);

/// The scene of a scene_to_json object (e.g. a run's summary.json "scene"), parsed and validated like a file;
/// `origin` names it in messages. Throws SceneError.
Scene scene_from_json(const nlohmann::json& scene, const std::string& origin);

/// The scene of a run's record (summary.json "scene"): read like scene_from_json (keys, types, ranges, resolved
/// defaults; a key absent in an older record takes its default) but without what a run's start checks on this
/// machine (check_feasible, the engine's refusal, the response file), which the run passed when it was made.
/// scene_to_json of it gives the record back. Throws SceneError.
Scene scene_record_from_json(const nlohmann::json& scene, const std::string& origin);

/// The resolved scene as TOML text that parse_scene reads back to the same Scene.
std::string scene_to_toml(const Scene& scene);

/// Markdown table of every scene key (name, unit, default, allowed values, meaning): drum/SCENE_KEYS.md.
std::string scene_keys_markdown();

/// Sphere 2's material of a sphere_collision: the particles' with collision.youngs_modulus_2_pa, poisson_ratio_2
/// and density_2_kg_m3 (its restitution, friction and rolling friction, the pair's, stay the particles').
Material collision_material_2(const Scene& scene);

/// The largest and the smallest ball diameter of a scene (the size distribution's, else particles.diameter_m;
/// a sphere_collision's second ball, collision.diameter_2_m, counts too).
double max_diameter(const Scene& scene);
double min_diameter(const Scene& scene);

/// Rayleigh time of the scene's smallest ball against the balls and the wall (kernels::contact_rayleigh_time
/// of its engine configuration): the scene's default dt is time.dt_rayleigh_fraction times it.
double rayleigh_time(const Scene& scene);

/// Mass of one ball of particles.diameter_m and the balls' density [kg] (kernels::sphere_mass).
double ball_mass(const Scene& scene);

/// Angular speed for rpm: Ω = 2π N / 60.
double omega_from_rpm(double rpm);

/// Froude number Ω² R / g of the drum.
double froude_number(double omega_rad_s, double drum_radius_m, double gravity_m_s2 = 9.81);

/// Number fractions of a size distribution (a mass basis converted at equal density), summing to 1.
std::vector<double> number_fractions(const SizeDistribution& distribution);

/// Nominal particle count N = FL·π(D/2)²·L·φ/(πd³/6) at solid fraction φ = 0.6 (the LIGGGHTS anchor's: 3150
/// balls at FL 0.35, 4500 at FL 0.5 for the paper drum). A run fills the count at the bed's measured packing
/// instead (SCENE_KEYS.md "Filling level"); for a size distribution the mean ball volume replaces πd³/6.
std::int64_t fill_particle_count(const Scene& scene);

/// Count at solid fraction φ (the formula above with φ in place of 0.6).
std::int64_t fill_particle_count(const Scene& scene, double solid_fraction);

/// Solid fraction of the nominal count (LIGGGHTS anchor: 0.6).
inline constexpr double kBedSolidFraction = 0.6;

/// Solid fraction of the surplus the filling inserts before it measures the packed bed and removes the balls
/// above the requested FL: above every packing the fill reaches (measured 0.60–0.64 with μ = 0.3).
inline constexpr double kInsertSolidFraction = 0.68;

/// Fewest balls a drum scene may have: below it there is no bed (no interior to measure the filling level in, no
/// cascade, an E80 of a handful of impacts), so parse_scene refuses the scene before anything runs.
inline constexpr std::int64_t kMinDrumParticles = 10;

/// What one ball takes at most (the engine's measured 283–298 B/ball, summary.json bytes_per_particle, plus the
/// fill's lattice and compaction engine): parse_scene refuses a fill whose balls need more than 80 % of this
/// machine's physical memory.
inline constexpr double kMaxBytesPerBall = 1000.0;

/// Memory a drum run of the scene takes at most: the balls its fill inserts (the pinned or nominal count, or the
/// surplus at kInsertSolidFraction) × kMaxBytesPerBall. 0 for the single-contact scenes.
double run_memory_bytes(const Scene& scene);

/// The memory limit a run (or a sweep's concurrent conditions) must stay below: 80 % of physical memory, or the
/// environment variable MILLSOUND_MEMORY_BYTES when set to a number (for tests of the refusal).
double memory_limit_bytes();

}  // namespace millsound::drum
