#pragma once
// Bed files (bed.hpp measures a bed; this is its I/O): the state of the balls a drum run starts from (scene key drum.initial_state) or hands over to another
// run or code. Read from a LAMMPS/LIGGGHTS data file (atom_style sphere/granular) or text dump, a millsound VTK
// snapshot (final.vtp, snapshots/step_*.vtp) or a millsound bed (.msbed: the whole engine state, so a run
// started from it continues bitwise); checked against the scene; written as a LAMMPS data file that LAMMPS'
// and LIGGGHTS' read_data read (positions, velocities and angular velocities at %.17g, exact through a round
// trip) or as a millsound bed. I/O at the edge: the driver sees only Bed and the engine it makes (the engine side,
// engine_from_bed and bed_from_engine, is private to the mill: drum/src/bed_engine.hpp).
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "millsound/drum/scene.hpp"
#include "millsound/values/vec3.hpp"

namespace millsound::drum {

enum class BedFormat { lammps_data, lammps_dump, vtp, native };

/// "LAMMPS data file", "LAMMPS dump", "millsound VTK snapshot", "millsound bed".
const char* bed_format_name(BedFormat format);

/// One ball of a bed, SI units.
struct BedBall {
  std::uint64_t id = 0;           ///< atom-ID as LAMMPS counts (>= 1); millsound's engine id k is k + 1
  values::Vec3 position_m;
  values::Vec3 velocity_m_s;     ///< zero when the file has none
  values::Vec3 angular_velocity_rad_s;
  double radius_m = 0.0;          ///< 0 = the file gives none (the scene's diameter applies)
  double density_kg_m3 = 0.0;     ///< 0 = the file gives none
  std::size_t line = 0;           ///< line of the file the ball was read from (messages; 0 for native beds)
};

/// What a native bed was written under: a millsound bed continues only in an engine of the same layout.
struct NativeBedInfo {
  std::uint64_t particles = 0, step = 0;
  double dt_s = 0.0, skin_m = 0.0, particle_radius_m = 0.0;
  double drum_diameter_m = 0.0, drum_length_m = 0.0;
  int lifter_count = 0;
  double lifter_height_m = 0.0, lifter_width_m = 0.0;
  bool polydisperse = false;
  std::string variant;
};

/// A bed as read from (or about to be written to) a file; balls in ascending id order.
struct Bed {
  std::string source;             ///< file the bed came from (messages)
  BedFormat format = BedFormat::lammps_data;
  std::vector<BedBall> balls;
  bool has_velocities = false;
  bool has_angular_velocities = false;
  std::optional<double> z_lo_m, z_hi_m;  ///< the file's box along the drum axis, when it states one
  double time_s = 0.0;            ///< native: the engine clock when written (the run continues it); else 0
  std::string engine_state;       ///< native: the Engine::save bytes; empty otherwise
  std::optional<NativeBedInfo> native;  ///< native: what it was written under
};

/// Reads a bed, the format told by its content (a data file, a dump starting "ITEM: TIMESTEP", a VTK
/// file, a millsound bed). Throws SceneError "file:line: what is wrong; how to fix it" for an unreadable
/// file, unparseable line, missing column or section, or a file that is no bed at all.
Bed read_bed(const std::filesystem::path& file);

/// What a check of a bed against its scene found besides errors.
struct BedFit {
  double max_overlap_ratio = 0.0;  ///< largest ball–ball or ball–shell overlap δ / min(R_i, R_j)
};

/// Checks that the bed fits the scene: a drum scene; at least one ball, exactly drum.particle_count when that
/// is pinned; each radius (and density) the scene's, within printing precision 1e-5; every ball inside the
/// shell and clear of lifter bars, and no ball–ball or ball–wall overlap above the engine's guard (δ/R >
/// EngineConfig::max_overlap_ratio); the file's axial box, if any, one periodic length drum.length_m; finite
/// values. Throws SceneError naming the file, the line (ball id) and the fix; returns what it measured.
BedFit check_bed(const Bed& bed, const Scene& scene);

/// Writes the bed as a LAMMPS data file (atom_style sphere; LIGGGHTS' granular reads the same columns):
/// header with the drum's box (x, y: the engine's domain, non-periodic; z: [0, drum.length_m), periodic),
/// Atoms "id 1 diameter density x y z 0 0 0" and Velocities "id vx vy vz wx wy wz", ids 1-based, every value
/// at %.17g (reads back to the same doubles). Atomic: nothing is left behind if writing fails.
void write_lammps_data(const std::filesystem::path& file, const Bed& bed, const Scene& scene, const std::string& title);

/// Writes a native bed (.msbed): a header line, a JSON line (format, particles, time_s, dt_s, engine bytes,
/// checksum) and the engine state. The bed must come from bed_from_engine(engine, true).
void write_native_bed(const std::filesystem::path& file, const Bed& bed, const Scene& scene);

/// What convert_bed read and wrote.
struct BedConversion {
  BedFormat format = BedFormat::lammps_data;   ///< of the file read
  std::size_t balls = 0;                       ///< written, ids 1..N in id order
  bool has_velocities = false, has_angular_velocities = false;  ///< the file gave them (else 0)
  BedFit fit;                                  ///< the check against the scene
};

/// `millsound bed`: reads any bed read_bed reads, checks it against the scene and puts it into the scene's engine
/// exactly as a run starting from it would (so what a run refuses is refused here), and writes the engine's balls
/// as a LAMMPS data file titled `title` (write_lammps_data). Throws SceneError as read_bed and check_bed do.
BedConversion convert_bed(const std::filesystem::path& from, const Scene& scene, const std::filesystem::path& to, const std::string& title);

}  // namespace millsound::drum
