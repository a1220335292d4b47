// Does a bed fit its scene, the production engine that starts from it (drum.initial_state), and `millsound bed`'s
// conversion through that engine.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "adapters.hpp"
#include "bed_engine.hpp"
#include "millsound/acoustics/number_text.hpp"
#include "millsound/drum/bed_io.hpp"

namespace millsound::drum {
namespace {

constexpr double kSizeTolerance = 1e-5;  // relative: a radius or density printed with 6 significant digits (%g) still matches

std::string fmt(double v) { return acoustics::number_text(v, 9); }

std::string where(const Bed& bed, const BedBall& b) {
  return bed.source + (b.line ? ":" + std::to_string(b.line) : std::string()) + ": ball id " + std::to_string(b.id);
}

bool close(double a, double b) { return std::fabs(a - b) <= kSizeTolerance * std::fabs(b); }

/// The scene's radius for a ball: the mono-sized radius or the matching class of a size distribution.
double scene_radius(const Bed& bed, const BedBall& b, const Scene& s) {
  const auto& classes = s.particles.size_distribution.diameters_m;
  if (classes.empty()) {
    const double r = 0.5 * s.particles.diameter_m;
    if (b.radius_m > 0.0 && !close(b.radius_m, r))
      throw SceneError(where(bed, b) + ": radius " + fmt(b.radius_m) + " m differs from the scene's " + fmt(r) +
                       " m (particles.diameter_m = " + fmt(s.particles.diameter_m) + "); set particles.diameter_m = " +
                       fmt(2.0 * b.radius_m) + " or give the scene the bed's size distribution");
    return r;
  }
  if (!(b.radius_m > 0.0))
    throw SceneError(bed.source + ": the bed gives no radii but the scene has a size distribution; give the file a radius or diameter column");
  for (double d : classes)
    if (close(b.radius_m, 0.5 * d)) return 0.5 * d;
  std::string list;
  for (double d : classes) list += (list.empty() ? "" : ", ") + fmt(d);
  throw SceneError(where(bed, b) + ": diameter " + fmt(2.0 * b.radius_m) + " m is none of particles.size_distribution.diameters_m (" +
                   list + "); add it to the distribution or fix the bed");
}

[[noreturn]] void native_mismatch(const Bed& bed, const char* key, double bed_value, double scene_value) {
  throw SceneError(bed.source + ": the millsound bed was written under " + key + " = " + fmt(bed_value) + ", the scene has " +
                   fmt(scene_value) + "; a .msbed continues only the same time step, skin, ball size and drum geometry. Set " +
                   key + " = " + fmt(bed_value) + ", or start the other scene from the bed's positions: convert it with "
                   "`millsound bed SCENE --from " + bed.source + " --out bed.data` and use that file");
}

void check_native(const Bed& bed, const Scene& s) {
  const NativeBedInfo& n = *bed.native;
  const kernels::EngineConfig c = engine_config(s, false);
  if (n.dt_s != c.dt_s) native_mismatch(bed, "time.dt_s", n.dt_s, c.dt_s);
  if (n.skin_m != c.skin_m) native_mismatch(bed, "time.skin_m", n.skin_m, c.skin_m);
  if (n.particle_radius_m != c.particle_radius_m) native_mismatch(bed, "particles.diameter_m", 2.0 * n.particle_radius_m, 2.0 * c.particle_radius_m);
  if (n.polydisperse != c.polydisperse) native_mismatch(bed, "particles.size_distribution (polydisperse)", n.polydisperse, c.polydisperse);
  if (n.drum_diameter_m != 2.0 * c.cylinder->radius_m) native_mismatch(bed, "drum.diameter_m", n.drum_diameter_m, 2.0 * c.cylinder->radius_m);
  if (n.drum_length_m != s.drum.length_m) native_mismatch(bed, "drum.length_m", n.drum_length_m, s.drum.length_m);
  if (n.lifter_count != s.drum.lifters.count) native_mismatch(bed, "drum.lifters.count", n.lifter_count, s.drum.lifters.count);
  if (n.lifter_height_m != s.drum.lifters.height_m) native_mismatch(bed, "drum.lifters.height_m", n.lifter_height_m, s.drum.lifters.height_m);
  if (n.lifter_width_m != s.drum.lifters.width_m) native_mismatch(bed, "drum.lifters.width_m", n.lifter_width_m, s.drum.lifters.width_m);
}

/// The ball the engine's guard named (its id is the ball's position in the bed) and, for a pair overlap, the
/// ball it overlaps most (minimum image along the periodic axis).
std::string guard_message(const Bed& bed, const Scene& s, const kernels::NumericalError& e, double guard) {
  if (e.particle >= bed.balls.size()) return bed.source + ": " + e.what();
  const BedBall& a = bed.balls[e.particle];
  const double ra = scene_radius(bed, a, s), length = s.drum.length_m;
  if (e.quantity.find("particle-particle") != std::string::npos) {
    double worst = -1.0;
    std::size_t partner = e.particle;
    for (std::size_t j = 0; j < bed.balls.size(); ++j) {
      if (j == e.particle) continue;
      const kernels::Vec3 d = bed.balls[j].position_m - a.position_m;
      const double dz = d.z - length * std::round(d.z / length);
      const double rb = scene_radius(bed, bed.balls[j], s);
      const double ratio = (ra + rb - std::sqrt(d.x * d.x + d.y * d.y + dz * dz)) / std::min(ra, rb);
      if (ratio > worst) worst = ratio, partner = j;
    }
    const BedBall& b = bed.balls[partner];
    return where(bed, a) + " and ball id " + std::to_string(b.id) + (b.line ? " (line " + std::to_string(b.line) + ")" : std::string()) +
           " overlap by " + fmt(100.0 * worst) + " % of the smaller radius; the engine's guard stops a run above " + fmt(100.0 * guard) +
           " %. The bed does not fit the scene's balls (sizes, positions printed with too few digits?): relax it where it was made, or fix the positions";
  }
  if (e.quantity.find("wall") != std::string::npos)
    return where(bed, a) + " overlaps the shell or a lifter bar by " + fmt(100.0 * e.value) + " % of its radius; the engine's guard stops a run above " +
           fmt(100.0 * guard) + " %. Move the ball inside (the drum axis is z through the origin, the bars sit at drum angle 0 + 2πk/count)";
  return where(bed, a) + ": " + e.quantity + " = " + fmt(e.value) + " (" + e.what() + ")";
}

}  // namespace

BedFit check_bed(const Bed& bed, const Scene& s) {
  if (s.kind != SceneKind::drum)
    throw SceneError(bed.source + ": a bed starts a drum scene only (scene.kind = \"" + to_string(s.kind) + "\")");
  if (bed.balls.empty()) throw SceneError(bed.source + ": the bed has no balls");
  if (s.drum.particle_count > 0 && bed.balls.size() != static_cast<std::size_t>(s.drum.particle_count))
    throw SceneError(bed.source + ": the bed has " + std::to_string(bed.balls.size()) + " balls, the scene pins drum.particle_count = " +
                     std::to_string(s.drum.particle_count) + "; set drum.particle_count = " + std::to_string(bed.balls.size()) +
                     " (or 0: the bed sets the count)");
  if (bed.z_lo_m && bed.z_hi_m && std::fabs((*bed.z_hi_m - *bed.z_lo_m) - s.drum.length_m) > 1e-6 * s.drum.length_m)
    throw SceneError(bed.source + ": the file's box along the drum axis is " + fmt(*bed.z_hi_m - *bed.z_lo_m) +
                     " m long (zlo zhi), the scene's periodic length drum.length_m = " + fmt(s.drum.length_m) +
                     " m; set drum.length_m = " + fmt(*bed.z_hi_m - *bed.z_lo_m));
  const double shell = 0.5 * s.drum.diameter_m;
  const double guard = engine_config(s, false).max_overlap_ratio;
  BedFit fit;
  for (const BedBall& b : bed.balls) {
    const double r = scene_radius(bed, b, s);
    if (b.density_kg_m3 > 0.0 && !close(b.density_kg_m3, s.particles.material.density_kg_m3))
      throw SceneError(where(bed, b) + ": density " + fmt(b.density_kg_m3) + " kg/m³ differs from particles.density_kg_m3 = " +
                       fmt(s.particles.material.density_kg_m3) + "; set particles.density_kg_m3 = " + fmt(b.density_kg_m3));
    const double from_axis = std::hypot(b.position_m.x, b.position_m.y);
    if (from_axis >= shell)
      throw SceneError(where(bed, b) + ": its centre lies " + fmt(from_axis) + " m from the drum axis, outside the shell (R = " +
                       fmt(shell) + " m = drum.diameter_m/2); the drum axis is z through the origin — the bed belongs to another drum, or set drum.diameter_m");
    const double wall_ratio = (from_axis + r - shell) / r;
    if (wall_ratio > guard)
      throw SceneError(where(bed, b) + ": overlaps the shell by " + fmt(100.0 * wall_ratio) + " % of its radius (centre " + fmt(from_axis) +
                       " m from the axis, R = " + fmt(shell) + " m); the engine's guard stops a run above " + fmt(100.0 * guard) +
                       " %. The bed belongs to another drum, or set drum.diameter_m");
    fit.max_overlap_ratio = std::max(fit.max_overlap_ratio, wall_ratio);
  }
  return fit;
}

kernels::Engine engine_from_bed(const Bed& bed, const Scene& s) {
  const kernels::EngineConfig config = engine_config(s, false);
  if (bed.format == BedFormat::native) {
    check_native(bed, s);
    kernels::Engine engine(config);
    std::istringstream in(bed.engine_state);
    try {
      engine.load(in);
    } catch (const std::exception& e) {
      throw SceneError(bed.source + ": the millsound bed does not fit this scene's engine (" + e.what() +
                       "); a .msbed continues only the same contact-law features (friction, rolling, damping on or off); "
                       "convert it with `millsound bed SCENE --from " + bed.source + " --out bed.data` to start another scene from its positions");
    }
    engine.set_record_wall_events(false);  // a run starts without events, whatever phase the bed was written in
    return engine;
  }
  std::vector<kernels::ParticleInit> init(bed.balls.size());
  const double z_shift = bed.z_lo_m ? *bed.z_lo_m : 0.0;  // the scene's periodic box starts at z = 0
  for (std::size_t i = 0; i < init.size(); ++i) {
    const BedBall& b = bed.balls[i];
    init[i].position_m = {b.position_m.x, b.position_m.y, z_shift != 0.0 ? b.position_m.z - z_shift : b.position_m.z};
    init[i].velocity_m_s = b.velocity_m_s;
    init[i].angular_velocity_rad_s = b.angular_velocity_rad_s;
    init[i].radius_m = config.polydisperse ? scene_radius(bed, b, s) : 0.0;
  }
  try {
    return kernels::Engine(config, init);  // the constructor's force pass fires the overlap guards
  } catch (const kernels::NumericalError& e) {
    throw SceneError(guard_message(bed, s, e, config.max_overlap_ratio));
  }
}

InitialState load_initial_state(const Scene& s) { return start_from_bed(read_bed(s.drum.initial_state), s); }

InitialState start_from_bed(const Bed& bed, const Scene& s) {
  if (bed.format == BedFormat::native) {
    kernels::Engine engine = engine_from_bed(bed, s);
    Bed balls = bed_from_engine(engine, false);
    balls.source = bed.source;
    const BedFit fit = check_bed(balls, s);
    const std::size_t n = balls.balls.size();
    const double t = engine.time_s();
    return {std::move(engine), bed.format, n, true, true, t, fit};
  }
  BedFit fit = check_bed(bed, s);
  kernels::Engine engine = engine_from_bed(bed, s);
  fit.max_overlap_ratio = std::max(fit.max_overlap_ratio, engine.monitors().max_overlap_ratio);
  return {std::move(engine), bed.format, bed.balls.size(), bed.has_velocities, bed.has_angular_velocities, 0.0, fit};
}

BedConversion convert_bed(const std::filesystem::path& from, const Scene& scene, const std::filesystem::path& to, const std::string& title) {
  const Bed bed = read_bed(from);
  const InitialState start = start_from_bed(bed, scene);  // the checks and the engine a run starts from
  const Bed out = bed_from_engine(start.engine, false);   // ids 1..N in id order
  write_lammps_data(to, out, scene, title);
  return {bed.format, out.balls.size(), bed.has_velocities, bed.has_angular_velocities, start.fit};
}

}  // namespace millsound::drum
