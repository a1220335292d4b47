// summary.json of a drum run <-> drum::RunSummary (summary.hpp).
#include "millsound/drum/summary.hpp"

#include <string_view>

namespace millsound::drum {
namespace {

template <class Enum, std::size_t N>
Enum enum_from_name(const nlohmann::json& j, const char* key, const Enum (&values)[N], Enum fallback) {
  if (!j.contains(key)) return fallback;
  if (j.at(key).is_string())
    for (Enum v : values)
      if (j.at(key).get<std::string>() == to_string(v)) return v;
  throw SummaryError(std::string("summary has an unknown '") + key + "': " + j.at(key).dump());
}

double required_number(const nlohmann::json& j, const char* key) {
  if (!j.contains(key) || !j.at(key).is_number())
    throw SummaryError(std::string("summary has no numeric '") + key + "' (is it a drum run's summary.json?)");
  return j.at(key).get<double>();
}

std::optional<double> optional_number(const nlohmann::json& j, const char* key) {
  if (j.contains(key) && j.at(key).is_number()) return j.at(key).get<double>();
  return std::nullopt;
}

nlohmann::json distribution_json(const std::vector<EnergyQuantile>& d) {
  nlohmann::json out = nlohmann::json::array();
  for (const EnergyQuantile& q : d) out.push_back({{"energy_J", q.energy_J}, {"fraction", q.fraction}});
  return out;
}

std::vector<EnergyQuantile> distribution_from(const nlohmann::json& j, const char* key) {
  std::vector<EnergyQuantile> d;
  if (j.contains(key))
    for (const auto& p : j.at(key)) d.push_back({p.at("energy_J").get<double>(), p.at("fraction").get<double>()});
  return d;
}

}  // namespace

void to_json(nlohmann::json& j, const RunSummary& s) {
  j = nlohmann::json::object();
  j["name"] = s.name;
  j["kind"] = to_string(s.kind);
  j["particles"] = s.particles;
  j["fill_level"] = s.fill_level;
  j["fill_level_requested"] = s.fill_level_requested;
  j["fill_level_compacted"] = s.fill_level_compacted;
  j["fill_solid_fraction_compacted"] = s.fill_solid_fraction_compacted;
  j["particles_inserted"] = s.particles_inserted;
  j["particles_nominal"] = s.particles_nominal;
  j["fill_solid_fraction"] = s.fill_solid_fraction;
  j["fill_level_envelope"] = s.fill_level_envelope;
  j["rpm"] = s.rpm;
  j["dt_s"] = s.dt_s;
  j["steps"] = s.steps;
  j["simulated_s"] = s.simulated_s;
  j["wall_s"] = s.wall_s;
  j["particle_steps_per_s"] = s.particle_steps_per_s;
  j["fill_end_s"] = s.fill_end_s;
  j["threads"] = s.threads;
  nlohmann::json phases = nlohmann::json::array();
  for (const PhaseSummary& p : s.phases)
    phases.push_back({{"name", p.name}, {"steps", p.steps}, {"wall_s", p.wall_s}, {"simulated_s", p.simulated_s},
                      {"particle_steps_per_s", p.particle_steps_per_s}});
  j["phases"] = phases;
  j["power_W"] = s.power_W;
  j["torque_N_m"] = s.torque_N_m;
  j["kinetic_energy_J"] = s.kinetic_energy_J;
  j["froude"] = s.froude;
  j["critical_speed_fraction"] = s.critical_speed_fraction;
  j["bed_angular_velocity_rad_s"] = s.bed_angular_velocity_rad_s;
  const auto put = [&j](const char* key, const std::optional<double>& v) {
    if (v) j[key] = *v;
  };
  put("bed_rotation_ratio", s.bed_rotation_ratio);
  put("shell_layer_rotation_ratio", s.shell_layer_rotation_ratio);
  put("surface_angle_deg", s.surface_angle_deg);
  put("corotating_fraction", s.corotating_fraction);
  put("airborne_fraction", s.airborne_fraction);
  put("axial_velocity_fraction", s.axial_velocity_fraction);
  j["steady"] = {{"mode", to_string(s.steady_mode)}, {"reached_after_s", s.steady_reached_after_s}};
  if (!s.bed.is_null()) j["bed"] = s.bed;
  if (!s.window.is_null()) j["window"] = s.window;
  j["record_start_s"] = s.record_start_s;
  j["record_s"] = s.record_s;
  put("record_angle0_rad", s.record_angle0_rad);
  j["impacts_enabled"] = s.impacts_enabled;
  j["min_normal_velocity_mps"] = s.min_normal_velocity_mps;
  const ImpactStatistics& st = s.statistics;
  j["onsets"] = st.onsets;
  j["impacts"] = st.impacts;
  j["onsets_per_s"] = st.onsets_per_s;
  j["impacts_per_s"] = st.impacts_per_s;
  j["e50_J"] = st.e50_J;
  j["e80_J"] = st.e80_J;
  j["e50_all_J"] = st.e50_all_J;
  j["e80_all_J"] = st.e80_all_J;
  j["median_vn_all_mps"] = st.median_vn_all_mps;
  j["energy_distribution"] = distribution_json(s.energy_distribution);
  j["energy_distribution_all"] = distribution_json(s.energy_distribution_all);
  j["variant"] = s.variant;
  j["bytes_per_particle"] = s.bytes_per_particle;
  j["scene"] = s.scene;
  if (s.acoustics) j["acoustics"] = *s.acoustics;
}

void from_json(const nlohmann::json& j, RunSummary& s) {
  s = RunSummary{};
  // the keys every drum summary has had, in the order the study has always checked them
  s.rpm = required_number(j, "rpm");
  s.fill_level = required_number(j, "fill_level");
  s.particles = static_cast<std::int64_t>(required_number(j, "particles"));
  s.statistics.impacts = static_cast<std::uint64_t>(required_number(j, "impacts"));
  s.statistics.e80_J = required_number(j, "e80_J");
  s.power_W = required_number(j, "power_W");
  s.froude = required_number(j, "froude");

  s.name = j.value("name", "");
  s.kind = enum_from_name(j, "kind", {SceneKind::drum, SceneKind::plate_impact, SceneKind::sphere_collision}, SceneKind::drum);
  s.fill_level_requested = j.value("fill_level_requested", s.fill_level);
  s.fill_level_compacted = j.value("fill_level_compacted", 0.0);
  s.fill_level_envelope = j.value("fill_level_envelope", 0.0);
  s.fill_solid_fraction = j.value("fill_solid_fraction", 0.0);
  s.fill_solid_fraction_compacted = j.value("fill_solid_fraction_compacted", 0.0);
  s.particles_inserted = j.value("particles_inserted", std::int64_t{0});
  s.particles_nominal = j.value("particles_nominal", std::int64_t{0});
  s.dt_s = j.value("dt_s", 0.0);
  s.steps = j.value("steps", std::uint64_t{0});
  s.simulated_s = j.value("simulated_s", 0.0);
  s.wall_s = j.value("wall_s", 0.0);
  s.particle_steps_per_s = j.value("particle_steps_per_s", 0.0);
  s.fill_end_s = j.value("fill_end_s", 0.0);
  s.threads = j.value("threads", 0);
  if (j.contains("phases"))
    for (const auto& p : j.at("phases"))
      s.phases.push_back({p.value("name", ""), p.value("steps", std::uint64_t{0}), p.value("wall_s", 0.0), p.value("simulated_s", 0.0),
                          p.value("particle_steps_per_s", 0.0)});
  s.torque_N_m = j.value("torque_N_m", 0.0);
  s.kinetic_energy_J = j.value("kinetic_energy_J", 0.0);
  s.critical_speed_fraction = j.value("critical_speed_fraction", 0.0);
  s.bed_angular_velocity_rad_s = j.value("bed_angular_velocity_rad_s", 0.0);
  s.bed_rotation_ratio = optional_number(j, "bed_rotation_ratio");
  s.shell_layer_rotation_ratio = optional_number(j, "shell_layer_rotation_ratio");
  s.surface_angle_deg = optional_number(j, "surface_angle_deg");
  s.corotating_fraction = optional_number(j, "corotating_fraction");
  s.airborne_fraction = optional_number(j, "airborne_fraction");
  s.axial_velocity_fraction = optional_number(j, "axial_velocity_fraction");
  if (j.contains("bed")) s.bed = j.at("bed");
  if (j.contains("window")) s.window = j.at("window");
  s.record_angle0_rad = optional_number(j, "record_angle0_rad");
  if (j.contains("steady")) {
    s.steady_mode = enum_from_name(j.at("steady"), "mode", {SteadyMode::automatic, SteadyMode::fixed}, SteadyMode::automatic);
    s.steady_reached_after_s = j.at("steady").value("reached_after_s", 0.0);
  }
  s.record_start_s = j.value("record_start_s", 0.0);
  s.record_s = j.value("record_s", 0.0);
  s.impacts_enabled = j.value("impacts_enabled", true);
  s.min_normal_velocity_mps = j.value("min_normal_velocity_mps", 0.0);
  ImpactStatistics& st = s.statistics;
  st.onsets = j.value("onsets", st.impacts);
  const double impacts = static_cast<double>(st.impacts);
  st.impacts_per_s = j.value("impacts_per_s", s.record_s > 0.0 ? impacts / s.record_s : impacts);
  st.onsets_per_s = j.value("onsets_per_s", 0.0);
  st.e50_J = j.value("e50_J", 0.0);
  st.e50_all_J = j.value("e50_all_J", 0.0);
  st.e80_all_J = j.value("e80_all_J", st.e80_J);
  st.median_vn_all_mps = j.value("median_vn_all_mps", 0.0);
  s.energy_distribution = distribution_from(j, "energy_distribution");
  s.energy_distribution_all = distribution_from(j, "energy_distribution_all");
  s.variant = j.value("variant", "");
  s.bytes_per_particle = j.value("bytes_per_particle", 0.0);
  s.scene = j.value("scene", nlohmann::json::object());
  if (j.contains("acoustics")) s.acoustics = j.at("acoustics");
  if (j.contains("peaks") && !(s.acoustics && s.acoustics->contains("peaks"))) {  // a summary from before the acoustics block
    if (!s.acoustics) s.acoustics = nlohmann::json::object();
    (*s.acoustics)["peaks"] = j.at("peaks");
  }
}

std::vector<SensorPeaks> sensor_peaks(const RunSummary& s) {
  std::vector<SensorPeaks> out;
  if (!s.acoustics || !s.acoustics->contains("peaks") || !s.acoustics->at("peaks").is_array()) return out;
  for (const auto& ch : s.acoustics->at("peaks")) {
    std::string unnamed = "s";  // appended, not "s" + ...: g++ 12 flags that with a false -Wrestrict at -O3
    unnamed += std::to_string(out.size());
    SensorPeaks p;
    p.sensor = ch.value("sensor", unnamed);
    for (const auto& m : ch.at("modes")) p.modes.push_back({m.at("f_hz").get<double>(), m.at("amplitude_pa").get<double>()});
    out.push_back(std::move(p));
  }
  return out;
}

}  // namespace millsound::drum
