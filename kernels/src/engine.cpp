// Engine facade: config validation and resolution, dt refusal, particle insertion/removal, views, monitors,
// checkpointing. The hot loops live in pair_sweep.hpp, particle_pass.hpp and step_team.hpp.
#include "millsound/kernels/engine.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <numbers>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <type_traits>

#include "engine_state.hpp"
#include "number_text.hpp"
#include "millsound/kernels/time_step.hpp"
#include "variants.hpp"

namespace millsound::kernels {

namespace {

std::string fmt(double v) { return number_text(v, 6); }

[[noreturn]] void bad_config(const std::string& field, double value, const std::string& fix) {
  throw std::invalid_argument("EngineConfig." + field + " = " + fmt(value) + ": " + fix);
}

void validate_material(const Material& m, const std::string& name) {
  if (!(m.youngs_modulus_pa > 0.0)) bad_config(name + ".youngs_modulus_pa", m.youngs_modulus_pa, "must be > 0 Pa");
  if (!(m.poisson_ratio >= kMinPoissonRatio && m.poisson_ratio < kMaxPoissonRatio))
    bad_config(name + ".poisson_ratio", m.poisson_ratio, "must be in [" + fmt(kMinPoissonRatio) + ", " + fmt(kMaxPoissonRatio) + ")");
  if (!(m.density_kg_m3 > 0.0)) bad_config(name + ".density_kg_m3", m.density_kg_m3, "must be > 0 kg/m^3");
  if (!(m.restitution > kMinRestitution && m.restitution <= kMaxRestitution))
    bad_config(name + ".restitution", m.restitution, "must be in (" + fmt(kMinRestitution) + ", " + fmt(kMaxRestitution) + "]");
  if (!(m.friction >= 0.0)) bad_config(name + ".friction", m.friction, "must be >= 0");
  if (!(m.rolling_friction >= 0.0)) bad_config(name + ".rolling_friction", m.rolling_friction, "must be >= 0");
  if (m.normal_damping_coefficient && !(*m.normal_damping_coefficient >= 0.0))
    bad_config(name + ".normal_damping_coefficient", *m.normal_damping_coefficient, "must be >= 0 N s/m");
}

bool needs_damping(const Material& m) {
  return m.normal_damping_coefficient ? *m.normal_damping_coefficient > 0.0 : m.restitution < 1.0;
}

bool needs_damping(const PairContact& p) {
  return p.normal_damping_coefficient ? *p.normal_damping_coefficient > 0.0 : p.restitution < 1.0;
}

Features required_features(const EngineConfig& c) {
  Features f;
  f.rolling_friction = c.particle_material.rolling_friction > 0.0 || c.wall_material.rolling_friction > 0.0;
  f.tangential_history = c.particle_material.friction > 0.0 || c.wall_material.friction > 0.0;
  f.damping = needs_damping(c.particle_material) || needs_damping(c.wall_material);
  f.polydisperse = c.polydisperse;
  f.wall_events = c.record_wall_events;
  f.lifters = c.cylinder && c.cylinder->lifters.count > 0;
  f.materials = !c.extra_particle_materials.empty();
  for (const Material& m : c.extra_particle_materials) {  // a pair of one of them, and its wall contacts
    f.rolling_friction = f.rolling_friction || m.rolling_friction > 0.0;
    f.tangential_history = f.tangential_history || m.friction > 0.0;
    f.damping = f.damping || needs_damping(m);
  }
  if (f.materials)
    for (const PairContact& p : c.pair_contacts) {
      f.rolling_friction = f.rolling_friction || p.rolling_friction > 0.0;
      f.tangential_history = f.tangential_history || p.friction > 0.0;
      f.damping = f.damping || needs_damping(p);
    }
  return f;
}

/// The per-particle materials of a config (extra_particle_materials, pair_contacts), checked; fills the pair and
/// wall laws of every material pair (engine_state.hpp). Messages name the field and the fix.
void resolve_materials(EngineState& s) {
  const EngineConfig& c = s.config;
  const int count = 1 + static_cast<int>(c.extra_particle_materials.size());
  if (count == 1) {
    if (!c.pair_contacts.empty())
      bad_config("pair_contacts.size()", static_cast<double>(c.pair_contacts.size()),
                 "pair contacts need two particle materials; add extra_particle_materials or remove pair_contacts");
    return;
  }
  if (count > 256) bad_config("extra_particle_materials.size()", count - 1.0, "at most 255 (material indices are 8-bit)");
  if (!c.polydisperse)
    throw std::invalid_argument("EngineConfig.extra_particle_materials: several particle materials need per-ball masses; set "
                                "EngineConfig.polydisperse = true");
  for (std::size_t k = 0; k < c.extra_particle_materials.size(); ++k)
    validate_material(c.extra_particle_materials[k], "extra_particle_materials[" + std::to_string(k) + "]");
  for (std::size_t k = 0; k < c.pair_contacts.size(); ++k) {
    const PairContact& p = c.pair_contacts[k];
    const std::string name = "pair_contacts[" + std::to_string(k) + "]";
    for (int m : {p.material_a, p.material_b})
      if (m < 0 || m >= count) bad_config(name + ".material", m, "must name a particle material 0 .. " + std::to_string(count - 1));
    if (p.material_a == p.material_b)
      bad_config(name + ".material_b", p.material_b, "must differ from material_a: a pair of one material uses that material's own");
    for (std::size_t q = 0; q < k; ++q) {
      const PairContact& o = c.pair_contacts[q];
      if (std::min(o.material_a, o.material_b) == std::min(p.material_a, p.material_b) &&
          std::max(o.material_a, o.material_b) == std::max(p.material_a, p.material_b))
        bad_config(name + ".material_b", p.material_b, "this pair already has an entry (pair_contacts[" + std::to_string(q) + "]); give one");
    }
    Material m;  // the contact properties checked as a material's
    m.restitution = p.restitution;
    m.friction = p.friction;
    m.rolling_friction = p.rolling_friction;
    m.normal_damping_coefficient = p.normal_damping_coefficient;
    validate_material(m, name);
  }
  s.material_count = count;
  s.pair_laws.resize(static_cast<std::size_t>(count * count));
  s.wall_laws.resize(static_cast<std::size_t>(count));
  for (int a = 0; a < count; ++a) {
    for (int b = 0; b < count; ++b) s.pair_laws[static_cast<std::size_t>(a * count + b)] = particle_pair_law(c, a, b);
    s.wall_laws[static_cast<std::size_t>(a)] = make_contact_law(particle_material(c, a), c.wall_material, c.wall_material);
  }
}

void check_dt(const EngineState& s, double min_radius) {
  const EngineConfig& c = s.config;
  const double rayleigh = contact_rayleigh_time(c, min_radius);
  const double limit = c.max_dt_rayleigh_fraction * rayleigh;
  if (s.dt > limit)
    throw std::invalid_argument("EngineConfig.dt_s = " + fmt(s.dt) + " s is too large: the limit is max_dt_rayleigh_fraction (" +
                                fmt(c.max_dt_rayleigh_fraction) + ") x Rayleigh time " + fmt(rayleigh) +
                                " s of the smallest particle (R = " + fmt(min_radius) + " m) = " + fmt(limit) +
                                " s; use e.g. dt_s = " + fmt(0.2 * rayleigh) + " s (0.2 T_R)");
  if (c.max_impact_speed_m_s > 0.0) {
    const double m = sphere_mass(min_radius, c.particle_material.density_kg_m3);
    const double t_pair = hertz_contact_duration(s.pair_law.effective_modulus_pa, 0.5 * min_radius, 0.5 * m, c.max_impact_speed_m_s);
    const double t_wall = hertz_contact_duration(s.wall_law.effective_modulus_pa, min_radius, m, c.max_impact_speed_m_s);
    double t_contact = std::min(t_pair, t_wall);
    // several materials: the shortest contact of any pair of them (each ball of the smallest radius and its own
    // material's density) and of any of them on the walls
    for (int a = 0; a < s.material_count && s.material_count > 1; ++a) {
      const double ma = sphere_mass(min_radius, particle_material(c, a).density_kg_m3);
      t_contact = std::min(t_contact, hertz_contact_duration(s.wall_laws[static_cast<std::size_t>(a)].effective_modulus_pa, min_radius,
                                                             ma, c.max_impact_speed_m_s));
      for (int b = 0; b < s.material_count; ++b) {
        const double mb = sphere_mass(min_radius, particle_material(c, b).density_kg_m3);
        t_contact = std::min(t_contact, hertz_contact_duration(s.pair_laws[static_cast<std::size_t>(a * s.material_count + b)].effective_modulus_pa,
                                                               0.5 * min_radius, effective_mass(ma, mb), c.max_impact_speed_m_s));
      }
    }
    if (t_contact / s.dt < c.min_steps_per_contact)
      throw std::invalid_argument("EngineConfig.dt_s = " + fmt(s.dt) + " s is too large: a Hertz contact at max_impact_speed_m_s = " +
                                  fmt(c.max_impact_speed_m_s) + " m/s lasts " + fmt(t_contact) + " s = " +
                                  fmt(t_contact / s.dt) + " steps < min_steps_per_contact = " +
                                  fmt(c.min_steps_per_contact) + "; use dt_s <= " +
                                  fmt(t_contact / c.min_steps_per_contact) + " s");
  }
}

double resolve_radius(const EngineState& s, const ParticleInit& in) {
  const double r = in.radius_m == 0.0 ? s.config.particle_radius_m : in.radius_m;
  if (!s.features.polydisperse && std::fabs(r - s.config.particle_radius_m) > 1e-12 * s.config.particle_radius_m)
    throw std::invalid_argument("ParticleInit.radius_m = " + fmt(r) + " differs from EngineConfig.particle_radius_m = " +
                                fmt(s.config.particle_radius_m) +
                                " in a mono-sized engine; set EngineConfig.polydisperse = true or use radius_m = 0");
  if (!(r > 0.0) || !std::isfinite(r)) throw std::invalid_argument("ParticleInit.radius_m = " + fmt(r) + ": must be > 0 m");
  return r;
}

}  // namespace

NumericalError::NumericalError(StepCount step_, ParticleId particle_, std::string quantity_, double value_,
                               std::string hint)
    : std::runtime_error("numerical blow-up at step " + std::to_string(step_) + ", particle id " +
                         std::to_string(particle_) + ": " + quantity_ + " = " + fmt(value_) + ". " + hint),
      step(step_), particle(particle_), quantity(std::move(quantity_)), value(value_) {}

void throw_guard(const EngineState& s, ParticleIndex i, const char* quantity, double value) {
  const ParticleId id = i < s.p.size() ? s.p.id[i] : 0;
  throw NumericalError(s.step, id, quantity, value,
                       "Hint: the time step is too large for these contacts or the state is unphysical; reduce "
                       "dt_s from " + fmt(s.dt) + " s to e.g. " + fmt(0.5 * s.dt) +
                       " s, and check initial overlaps, velocities and the domain box.");
}

Engine::Engine(const EngineConfig& config, std::span<const ParticleInit> initial)
    : state_(std::make_unique<EngineState>()) {
  EngineState& s = *state_;
  s.config = config;
  const EngineConfig& c = s.config;
  validate_material(c.particle_material, "particle_material");
  validate_material(c.wall_material, "wall_material");
  if (!(c.particle_radius_m > 0.0)) bad_config("particle_radius_m", c.particle_radius_m, "must be > 0 m");
  if (!(c.skin_m > 0.0)) bad_config("skin_m", c.skin_m, "must be > 0 m (e.g. 0.15 x diameter)");
  if (!(c.max_overlap_ratio > 0.0)) bad_config("max_overlap_ratio", c.max_overlap_ratio, "must be > 0 (default 0.05)");
  const double lo[3] = {c.domain.lo.x, c.domain.lo.y, c.domain.lo.z}, hi[3] = {c.domain.hi.x, c.domain.hi.y, c.domain.hi.z};
  static const char* axis_name[3] = {"x", "y", "z"};
  for (int a = 0; a < 3; ++a) {
    if (!(hi[a] > lo[a])) bad_config(std::string("domain.hi.") + axis_name[a], hi[a], "must exceed domain.lo");
    s.box_length[a] = hi[a] - lo[a];
    s.half_box[a] = c.domain.periodic[a] ? 0.5 * s.box_length[a] : std::numeric_limits<double>::infinity();
  }
  s.features = required_features(c);
  if (c.force_features) {
    const Features& f = *c.force_features;
    const Features& r = s.features;
    if ((r.rolling_friction && !f.rolling_friction) || (r.tangential_history && !f.tangential_history) ||
        (r.damping && !f.damping) || r.polydisperse != f.polydisperse || r.wall_events != f.wall_events ||
        (r.lifters && !f.lifters) || r.materials != f.materials)
      throw std::invalid_argument("EngineConfig.force_features = {" + kernels::variant_name(f) +
                                  "} leaves out a term the scene needs {" + kernels::variant_name(r) +
                                  "}; force only a superset (polydisperse, events and materials must match the config)");
    if (f.lifters && !(c.cylinder && c.cylinder->lifters.count > 0))
      throw std::invalid_argument("EngineConfig.force_features.lifters = true needs cylinder->lifters.count > 0");
    s.features = f;
  }
  const VariantEntry entry = variant_for(s.features);
  s.step_fn = entry.step;
  s.setup_fn = entry.setup;

  s.pair_law = make_contact_law(c.particle_material, c.particle_material, c.particle_material);
  s.wall_law = make_contact_law(c.particle_material, c.wall_material, c.wall_material);
  resolve_materials(s);
  s.mono_radius = c.particle_radius_m;
  s.mono_mass = sphere_mass(s.mono_radius, c.particle_material.density_kg_m3);
  s.mono_inv_mass = 1.0 / s.mono_mass;
  s.mono_inv_inertia = 1.0 / sphere_inertia(s.mono_mass, s.mono_radius);
  s.max_radius = s.mono_radius;

  // walls and their history slots
  if (c.cylinder) {
    const CylinderWall& cy = *c.cylinder;
    if (!(cy.radius_m > 0.0)) bad_config("cylinder.radius_m", cy.radius_m, "must be > 0 m");
    if ((!c.domain.periodic[0] && (cy.centre_x_m - cy.radius_m < lo[0] || cy.centre_x_m + cy.radius_m > hi[0])) ||
        (!c.domain.periodic[1] && (cy.centre_y_m - cy.radius_m < lo[1] || cy.centre_y_m + cy.radius_m > hi[1])))
      bad_config("cylinder.radius_m", cy.radius_m, "the cylinder must lie inside the domain box in x and y; enlarge domain.lo/hi");
    if (c.domain.periodic[0] || c.domain.periodic[1])
      throw std::invalid_argument("EngineConfig.domain.periodic: x and y cannot be periodic with a cylinder wall (axis z); set them false");
    s.slot_cylinder = s.slot_count++;
    s.omega = cy.angular_velocity_rad_s;
    const Lifters& l = cy.lifters;
    if (l.count < 0) bad_config("cylinder.lifters.count", l.count, "must be >= 0");
    if (l.count > 0) {
      if (!(l.height_m > 0.0 && l.height_m < 0.5 * cy.radius_m))
        bad_config("cylinder.lifters.height_m", l.height_m, "must be in (0, radius/2)");
      if (!(l.width_m > 0.0)) bad_config("cylinder.lifters.width_m", l.width_m, "must be > 0 m");
      const double gap = 2.0 * std::numbers::pi * (cy.radius_m - l.height_m) / l.count - l.width_m;
      if (gap < 4.0 * c.particle_radius_m)
        bad_config("cylinder.lifters.count", l.count, "bars closer than two particle diameters (gap " + fmt(gap) +
                                                           " m); use fewer or narrower lifters");
      s.lifters = {l.count, cy.radius_m - l.height_m, 0.5 * l.width_m, l.phase_rad, 2.0 * std::numbers::pi / l.count};
    }
  }
  s.slot_plane0 = s.slot_count;
  for (std::size_t k = 0; k < c.planes.size(); ++k) {
    PlaneWall pl = c.planes[k];
    const double len = norm(pl.normal);
    if (!(len > 0.0)) bad_config("planes[" + std::to_string(k) + "].normal", len, "must be a non-zero vector");
    pl.normal = pl.normal * (1.0 / len);
    s.planes.push_back(pl);
    ++s.slot_count;
  }
  if (s.features.lifters) s.slot_lifters = s.slot_count++;
  if (s.slot_count > kMaxWallSlots)
    bad_config("planes.size()", static_cast<double>(c.planes.size()), "at most 8 wall slots (cylinder + planes + lifters)");
  s.slots.resize(s.slot_count);

  // time step
  double min_radius = c.particle_radius_m;
  for (const ParticleInit& p : initial)
    if (c.polydisperse && p.radius_m > 0.0) min_radius = std::min(min_radius, p.radius_m);
  if (c.dt_s > 0.0) s.dt = c.dt_s;
  else if (c.dt_rayleigh_fraction > 0.0) s.dt = stable_dt(c, min_radius);  // particles and walls (time_step.hpp)
  else bad_config("dt_s", c.dt_s, "give dt_s > 0 or dt_rayleigh_fraction > 0");
  check_dt(s, min_radius);

  s.nl.row_start.assign(1, 0);
  add_particles(initial);
  rebuild_neighbours(s);
  s.setup_fn(s);
  s.needs_setup = false;
}

Engine::~Engine() = default;
Engine::Engine(Engine&&) noexcept = default;
Engine& Engine::operator=(Engine&&) noexcept = default;

namespace {
/// t_onset of a contact that was in progress when event recording was switched on (its end is not reported).
constexpr double kUntrackedOnset = -std::numeric_limits<double>::infinity();
}  // namespace

void Engine::step(StepCount n) {
  EngineState& s = *state_;
  s.step_fn(s, n);
  if (s.features.wall_events)
    std::erase_if(s.ends, [](const WallContactEnd& e) { return e.t_onset_s == kUntrackedOnset; });
}

bool Engine::record_wall_events() const { return state_->features.wall_events; }

void Engine::set_record_wall_events(bool on) {
  EngineState& s = *state_;
  if (s.features.wall_events == on) return;
  s.features.wall_events = on;
  s.config.record_wall_events = on;
  if (s.config.force_features) s.config.force_features->wall_events = on;
  const VariantEntry entry = variant_for(s.features);
  s.step_fn = entry.step;
  s.setup_fn = entry.setup;
  s.onsets.clear();
  s.ends.clear();
  const std::size_t n = s.p.size();
  for (std::size_t k = 0; k < s.slots.size(); ++k) {
    WallSlot& w = s.slots[k];
    if (!on) {
      std::vector<double>().swap(w.t_onset);
      std::vector<float>().swap(w.peak_force);
      std::vector<WallIndex>().swap(w.wall);
      continue;
    }
    w.t_onset.assign(n, 0.0);
    w.peak_force.assign(n, 0.0f);
    const bool lifter_slot = static_cast<int>(k) == s.slot_lifters;
    if (lifter_slot) w.wall.assign(n, 0);
    const WallFlags bit = static_cast<WallFlags>(1u << k);
    for (std::size_t i = 0; i < n; ++i) {
      if (!(s.wall_flags[i] & bit)) continue;
      w.t_onset[i] = kUntrackedOnset;
      if (lifter_slot) {
        // the bar of the contact in progress, as the particle pass finds it (particle_pass.hpp): the last
        // force evaluation used these positions and this shell angle (step() ends without the next drift)
        const double px = s.p.x[i] - s.config.cylinder->centre_x_m, py = s.p.y[i] - s.config.cylinder->centre_y_m;
        const int bar = nearest_lifter_bar(s.lifters, s.cylinder_angle, px, py).bar;
        const std::size_t lifter_wall0 = (s.slot_cylinder >= 0 ? 1 : 0) + s.planes.size();
        w.wall[i] = static_cast<WallIndex>(lifter_wall0 + static_cast<std::size_t>(bar));
      }
    }
  }
}

void Engine::set_cylinder_angular_velocity(double omega_rad_s) {
  if (!state_->config.cylinder) throw std::logic_error("set_cylinder_angular_velocity: the engine has no cylinder wall");
  if (!std::isfinite(omega_rad_s)) throw std::invalid_argument("set_cylinder_angular_velocity: omega must be finite");
  state_->omega = omega_rad_s;
}
double Engine::cylinder_angular_velocity() const { return state_->omega; }
double Engine::cylinder_angle_rad() const { return state_->cylinder_angle; }
double Engine::time_s() const { return state_->time; }
StepCount Engine::step_count() const { return state_->step; }
double Engine::dt_s() const { return state_->dt; }
const EngineConfig& Engine::config() const { return state_->config; }
Features Engine::features() const { return state_->features; }
std::string Engine::variant_name() const { return kernels::variant_name(state_->features); }

ParticleView Engine::particles() const {
  const ParticleArrays& p = state_->p;
  ParticleView v;
  v.x = p.x; v.y = p.y; v.z = p.z;
  v.vx = p.vx; v.vy = p.vy; v.vz = p.vz;
  v.wx = p.wx; v.wy = p.wy; v.wz = p.wz;
  v.fx = p.fx; v.fy = p.fy; v.fz = p.fz;
  v.tx = p.tx; v.ty = p.ty; v.tz = p.tz;
  v.id = p.id;
  v.radius_array = p.radius;
  v.mass_array = p.mass;
  v.material_array = p.material;
  v.mono_radius_m = state_->mono_radius;
  v.mono_mass_kg = state_->mono_mass;
  return v;
}

ParticleIndex Engine::index_of(ParticleId id) const {
  return id < state_->index_of_id.size() ? state_->index_of_id[id] : kInvalidIndex;
}

std::vector<ParticleId> Engine::add_particles(std::span<const ParticleInit> particles) {
  EngineState& s = *state_;
  std::vector<double> radii;
  double min_radius = std::numeric_limits<double>::infinity();
  for (std::size_t k = 0; k < particles.size(); ++k) {
    const ParticleInit& in = particles[k];
    bool finite = true;
    for (const Vec3& q : {in.position_m, in.velocity_m_s, in.angular_velocity_rad_s})
      finite = finite && std::isfinite(q.x) && std::isfinite(q.y) && std::isfinite(q.z);
    if (!finite)
      throw std::invalid_argument("add_particles: particle " + std::to_string(k) + " has a non-finite position/velocity");
    if (in.material < 0 || in.material >= s.material_count)
      throw std::invalid_argument("add_particles: particle " + std::to_string(k) + " has material " + std::to_string(in.material) +
                                  ", but the engine has " + std::to_string(s.material_count) +
                                  " particle material(s) (0 = particle_material, k >= 1 = extra_particle_materials[k - 1])");
    radii.push_back(resolve_radius(s, in));
    min_radius = std::min(min_radius, radii.back());
  }
  if (particles.empty()) return {};
  if (s.features.polydisperse) check_dt(s, min_radius);
  if (s.next_id + particles.size() >= std::numeric_limits<ParticleId>::max())
    throw std::length_error("add_particles: particle ids exhausted (4e9)");
  stash_pair_contacts(s);
  const std::size_t old_n = s.p.size();
  resize_particle_arrays(s, old_n + particles.size());
  std::vector<ParticleId> ids;
  for (std::size_t k = 0; k < particles.size(); ++k) {
    const std::size_t i = old_n + k;
    const ParticleInit& in = particles[k];
    s.p.x[i] = in.position_m.x; s.p.y[i] = in.position_m.y; s.p.z[i] = in.position_m.z;
    s.p.vx[i] = in.velocity_m_s.x; s.p.vy[i] = in.velocity_m_s.y; s.p.vz[i] = in.velocity_m_s.z;
    s.p.wx[i] = in.angular_velocity_rad_s.x; s.p.wy[i] = in.angular_velocity_rad_s.y; s.p.wz[i] = in.angular_velocity_rad_s.z;
    if (s.features.polydisperse) {
      const double m = sphere_mass(radii[k], particle_material(s.config, in.material).density_kg_m3);
      if (s.features.materials) s.p.material[i] = static_cast<std::uint8_t>(in.material);
      s.p.radius[i] = radii[k];
      s.p.mass[i] = m;
      s.p.inv_mass[i] = 1.0 / m;
      s.p.inv_inertia[i] = 1.0 / sphere_inertia(m, radii[k]);
      s.max_radius = std::max(s.max_radius, radii[k]);
    }
    const ParticleId id = s.next_id++;
    s.p.id[i] = id;
    s.index_of_id.push_back(static_cast<ParticleIndex>(i));
    ids.push_back(id);
  }
  s.needs_setup = true;
  return ids;
}

void Engine::remove_particles(std::span<const ParticleId> ids) {
  EngineState& s = *state_;
  std::vector<char> remove(s.p.size(), 0);
  for (ParticleId id : ids) {
    const ParticleIndex i = index_of(id);
    if (i == kInvalidIndex) throw std::invalid_argument("remove_particles: unknown particle id " + std::to_string(id));
    remove[i] = 1;
  }
  if (ids.empty()) return;
  stash_pair_contacts(s);
  std::vector<ParticleIndex> order;
  for (std::size_t i = 0; i < s.p.size(); ++i)
    if (!remove[i]) order.push_back(static_cast<ParticleIndex>(i));
  for (ParticleId id : ids) s.index_of_id[id] = kInvalidIndex;
  reorder_particles(s, order);
  for (std::size_t i = 0; i < s.p.size(); ++i) s.index_of_id[s.p.id[i]] = static_cast<ParticleIndex>(i);
  s.needs_setup = true;
}

Monitors Engine::monitors() const { return state_->monitors; }
const std::vector<WallContactOnset>& Engine::wall_contact_onsets() const { return state_->onsets; }
const std::vector<WallContactEnd>& Engine::wall_contact_ends() const { return state_->ends; }

std::size_t Engine::wall_count() const {
  const EngineState& s = *state_;
  return (s.slot_cylinder >= 0 ? 1 : 0) + s.planes.size() + static_cast<std::size_t>(s.lifters.count);
}

WallInfo Engine::wall_info(WallIndex w) const {
  const EngineState& s = *state_;
  std::size_t k = w;
  if (s.slot_cylinder >= 0) {
    if (k == 0) return {WallKind::cylinder_shell, 0};
    --k;
  }
  if (k < s.planes.size()) return {WallKind::plane, static_cast<int>(k)};
  k -= s.planes.size();
  if (k < static_cast<std::size_t>(s.lifters.count)) return {WallKind::lifter, static_cast<int>(k)};
  throw std::out_of_range("wall_info: wall index " + std::to_string(w) + " >= wall_count() " + std::to_string(wall_count()));
}

// ---- checkpoint: one visitor lists every state field, used by both save and load -------------------------

namespace {
constexpr std::uint64_t kCheckpointMagic = 0x314b434b534c4d53ull;  // "SMLSKCK1"

struct Writer {
  std::ostream& out;
  template <class T>
  void operator()(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    out.write(reinterpret_cast<const char*>(&v), sizeof(T));
  }
  template <class T>
  void operator()(const std::vector<T>& v) {
    const std::uint64_t n = v.size();
    (*this)(n);
    out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
  }
};

struct Reader {
  std::istream& in;
  template <class T>
  void operator()(T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    in.read(reinterpret_cast<char*>(&v), sizeof(T));
    if (!in) throw std::runtime_error("Engine::load: checkpoint truncated or unreadable");
  }
  template <class T>
  void operator()(std::vector<T>& v) {
    std::uint64_t n = 0;
    (*this)(n);
    if (n > (std::uint64_t{1} << 40) / sizeof(T)) throw std::runtime_error("Engine::load: corrupt array length in checkpoint");
    v.resize(n);
    in.read(reinterpret_cast<char*>(v.data()), static_cast<std::streamsize>(n * sizeof(T)));
    if (!in) throw std::runtime_error("Engine::load: checkpoint truncated or unreadable");
  }
};

template <class A, class S>
void visit_state(A& a, S& s) {
  auto& p = s.p;
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz,
                  &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    a(*v);
  a(p.id);
  if (s.features.materials) a(p.material);  // only then: one-material checkpoints keep their format
  a(s.wall_flags);
  for (auto& w : s.slots) { a(w.history); a(w.t_onset); a(w.peak_force); a(w.wall); }
  a(s.grid.slab_start);
  a(s.nl.row_start); a(s.nl.partner); a(s.nl.history);
  a(s.pending_contacts);
  a(s.index_of_id);
  a(s.next_id); a(s.time); a(s.cylinder_angle); a(s.omega); a(s.step); a(s.needs_setup); a(s.started);
  a(s.displacement_bound_m); a(s.rebuild_count); a(s.monitors); a(s.max_radius);
}
}  // namespace

void Engine::save(std::ostream& out) const {
  const EngineState& s = *state_;
  Writer w{out};
  w(kCheckpointMagic);
  w(static_cast<std::int32_t>(variant_bits(s.features)));
  w(static_cast<std::int32_t>(s.slot_count));
  w(s.dt);
  w(s.mono_radius);
  visit_state(w, s);
  if (!out) throw std::runtime_error("Engine::save: write failed");
}

void Engine::load(std::istream& in) {
  EngineState& s = *state_;
  Reader r{in};
  std::uint64_t magic = 0;
  r(magic);
  if (magic != kCheckpointMagic) throw std::runtime_error("Engine::load: not a millsound kernels checkpoint (bad magic)");
  std::int32_t bits = 0, slots = 0;
  double dt = 0, radius = 0;
  r(bits); r(slots); r(dt); r(radius);
  // the event-recording bit may differ (set_record_wall_events): restore the checkpoint's setting
  const std::int32_t events_bit = variant_bits(Features{false, false, false, false, true, false});
  if ((bits & ~events_bit) == (variant_bits(s.features) & ~events_bit) && slots == s.slot_count && dt == s.dt &&
      radius == s.mono_radius)
    set_record_wall_events((bits & events_bit) != 0);
  if (bits != variant_bits(s.features) || slots != s.slot_count || dt != s.dt || radius != s.mono_radius)
    throw std::runtime_error("Engine::load: checkpoint written with a different config (variant " + std::to_string(bits) +
                             " vs " + std::to_string(variant_bits(s.features)) + ", dt " + fmt(dt) + " vs " + fmt(s.dt) +
                             "); construct the Engine with the config of the saved run");
  visit_state(r, s);
  s.nl.touching.clear();  // derived from the springs at the next pair pass (sync_touching)
  setup_grid(s);  // grid geometry and colouring from max_radius (slab ranges were restored)
  s.onsets.clear();
  s.ends.clear();
}

double Engine::bytes_per_particle() const {
  const EngineState& s = *state_;
  std::size_t bytes = 0;
  auto add = [&](const auto& v) { bytes += v.capacity() * sizeof(v[0]); };
  const ParticleArrays& p = s.p;
  for (auto* v : {&p.x, &p.y, &p.z, &p.vx, &p.vy, &p.vz, &p.wx, &p.wy, &p.wz, &p.fx, &p.fy, &p.fz, &p.tx, &p.ty, &p.tz,
                  &p.radius, &p.mass, &p.inv_mass, &p.inv_inertia})
    add(*v);
  add(p.id);
  add(p.material);
  add(s.wall_flags);
  for (const WallSlot& w : s.slots) { add(w.history); add(w.t_onset); add(w.peak_force); add(w.wall); }
  add(s.nl.row_start); add(s.nl.partner); add(s.nl.history); add(s.nl.touching);
  add(s.index_of_id);
  return p.size() ? static_cast<double>(bytes) / static_cast<double>(p.size()) : 0.0;
}

std::size_t Engine::neighbour_pair_count() const { return state_->nl.partner.size(); }
const PhaseTimes& Engine::phase_times() const { return state_->times; }
void Engine::reset_phase_times() { state_->times = PhaseTimes{}; }
std::size_t Engine::neighbour_rebuild_count() const { return state_->rebuild_count; }

std::vector<std::pair<ParticleId, ParticleId>> Engine::neighbour_pairs() const {
  const EngineState& s = *state_;
  std::vector<std::pair<ParticleId, ParticleId>> out;
  if (s.nl.row_start.size() != s.p.size() + 1) return out;
  for (std::size_t i = 0; i < s.p.size(); ++i)
    for (PairIndex k = s.nl.row_start[i]; k < s.nl.row_start[i + 1]; ++k) {
      const ParticleId a = s.p.id[i], b = s.p.id[s.nl.partner[k]];
      out.emplace_back(std::min(a, b), std::max(a, b));
    }
  std::sort(out.begin(), out.end());
  return out;
}

Vec3 Engine::pair_tangential_history(ParticleId a, ParticleId b) const {
  const EngineState& s = *state_;
  const ParticleIndex ia = index_of(a), ib = index_of(b);
  if (ia == kInvalidIndex || ib == kInvalidIndex || !s.features.tangential_history ||
      s.nl.row_start.size() != s.p.size() + 1)
    return {};
  const ParticleIndex i = std::min(ia, ib), j = std::max(ia, ib);
  const double sign = i == ia ? 1.0 : -1.0;
  for (PairIndex k = s.nl.row_start[i]; k < s.nl.row_start[i + 1]; ++k)
    if (s.nl.partner[k] == j) return Vec3{s.nl.history[3 * k], s.nl.history[3 * k + 1], s.nl.history[3 * k + 2]} * sign;
  return {};
}

}  // namespace millsound::kernels
