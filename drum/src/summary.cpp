// summary.json <-> the typed summaries (summary.hpp): drum::RunSummary of a drum run, drum::SingleContactSummary of a
// plate_impact or sphere_collision run.
#include "millsound/drum/summary.hpp"

#include <cmath>
#include <limits>
#include <string_view>

#include "millsound/acoustics/json_fields.hpp"

namespace millsound::drum {
namespace {

template <class Enum, std::size_t N>
Enum enum_from_name(const nlohmann::json& j, const char* key, const Enum (&values)[N], Enum fallback) {
  if (!j.contains(key)) return fallback;
  if (j.at(key).is_string())
    for (Enum v : values)
      if (j.at(key).get<std::string>() == to_string(v)) return v;
  throw SummaryError(std::string("summary: unknown '") + key + "': " + j.at(key).dump());
}

/// The fields of a summary record (or of its bed or window), read with SummaryError messages.
acoustics::JsonFields<SummaryError> fields(const nlohmann::json& j, const char* record = "summary") {
  return {j, record, "is it a drum run's summary.json?"};
}

nlohmann::json distribution_json(const std::vector<EnergyQuantile>& d) {
  nlohmann::json out = nlohmann::json::array();
  for (const EnergyQuantile& q : d) out.push_back({{"energy_J", q.energy_J}, {"fraction", q.fraction}});
  return out;
}

nlohmann::json phase_json(const PhaseSummary& p) {
  return {{"name", p.name}, {"steps", p.steps}, {"wall_s", p.wall_s}, {"simulated_s", p.simulated_s}, {"particle_steps_per_s", p.particle_steps_per_s}};
}

nlohmann::json json_number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); }  // NaN -> null
nlohmann::json json_vec(const values::Vec3& v) { return nlohmann::json::array({v.x, v.y, v.z}); }

/// A number of a record that may be null (a NaN as written, JSON has none): NaN then.
double number_or_nan(const acoustics::JsonFields<SummaryError>& f, const char* key) {
  const nlohmann::json& v = f.required(key);
  if (v.is_null()) return std::numeric_limits<double>::quiet_NaN();
  if (!v.is_number()) f.fail(std::string("'") + key + "' must be a number, got " + v.dump());
  return v.get<double>();  // a record built in memory may hold a NaN as a number
}

values::Vec3 vec_from(const acoustics::JsonFields<SummaryError>& f, const char* key) {
  const nlohmann::json& v = f.required(key);
  if (!v.is_array() || v.size() != 3) f.fail(std::string("'") + key + "' must be an array of 3 numbers");
  return {f.finite(v[0], key), f.finite(v[1], key), f.finite(v[2], key)};
}

/// null or {}: what to_json writes for an unset scene (scene_to_json never writes an empty record).
bool is_empty_record(const nlohmann::json& j) { return j.is_null() || (j.is_object() && j.empty()); }

/// summary.json `scene`: the scene record (scene_record_from_json), a SceneError as SummaryError.
Scene scene_from_summary(const nlohmann::json& j) {
  try {
    return scene_record_from_json(j, "summary 'scene'");
  } catch (const SceneError& e) {
    throw SummaryError(e.what());
  }
}

/// summary.json `acoustics`: the synthesis report (acoustics' from_json), its errors as SummaryError.
acoustics::SynthesisSummary synthesis_from_summary(const nlohmann::json& j) {
  try {
    return j.get<acoustics::SynthesisSummary>();
  } catch (const std::invalid_argument& e) {
    throw SummaryError(std::string("summary 'acoustics': ") + e.what());
  } catch (const nlohmann::json::exception& e) {
    throw SummaryError(std::string("summary 'acoustics': ") + e.what());
  }
}

/// The peaks of a summary from before the synthesis report: [{[sensor], modes: [{f_hz, amplitude_pa}], [top]}]
/// (a sensor without a name is s<index>); not an array: none.
std::vector<acoustics::ChannelPeaks> peaks_from(const nlohmann::json& peaks) {
  std::vector<acoustics::ChannelPeaks> out;
  if (!peaks.is_array()) return out;
  const auto list = [](const acoustics::JsonFields<SummaryError>& f, const char* key, bool required) {
    std::vector<acoustics::Peak> v;
    const nlohmann::json* a = required ? &f.required(key) : f.find(key);
    if (!a) return v;
    if (!a->is_array()) f.fail(std::string("'") + key + "' must be an array of {f_hz, amplitude_pa}");
    for (const nlohmann::json& p : *a) {
      const auto pf = fields(p, "summary peak");
      v.push_back({pf.finite(pf.required("f_hz"), "f_hz"), pf.finite(pf.required("amplitude_pa"), "amplitude_pa")});
    }
    return v;
  };
  for (const nlohmann::json& ch : peaks) {
    const auto f = fields(ch, "summary 'peaks'");
    std::string unnamed = "s";  // appended, not "s" + ...: g++ 12 flags that with a false -Wrestrict at -O3
    unnamed += std::to_string(out.size());
    out.push_back({ch.value("sensor", unnamed), list(f, "modes", true), list(f, "top", false)});
  }
  return out;
}

nlohmann::json peaks_json(const std::vector<acoustics::ChannelPeaks>& peaks) {
  const auto list = [](const std::vector<acoustics::Peak>& v) {
    nlohmann::json a = nlohmann::json::array();
    for (const acoustics::Peak& p : v) a.push_back({{"f_hz", p.f_hz}, {"amplitude_pa", p.amplitude_pa}});
    return a;
  };
  nlohmann::json out = nlohmann::json::array();
  for (const acoustics::ChannelPeaks& c : peaks) out.push_back({{"sensor", c.sensor}, {"modes", list(c.modes)}, {"top", list(c.top)}});
  return out;
}

std::vector<EnergyQuantile> distribution_from(const nlohmann::json& j, const char* key) {
  std::vector<EnergyQuantile> d;
  if (j.contains(key))
    for (const auto& p : j.at(key)) d.push_back({p.at("energy_J").get<double>(), p.at("fraction").get<double>()});
  return d;
}

}  // namespace

void to_json(nlohmann::json& j, const BedOrigin& b) {
  if (b.empty()) {
    j = nullptr;
    return;
  }
  j = nlohmann::json::object();
  if (b.imported) {
    const ImportedBed& i = *b.imported;
    j["method"] = "import";
    j["file"] = i.file;
    j["format"] = i.format;
    j["velocities"] = i.velocities;
    j["angular_velocities"] = i.angular_velocities;
    j["start_time_s"] = i.start_time_s;
    j["max_overlap_ratio"] = i.max_overlap_ratio;
  } else if (b.fill) {
    j["method"] = to_string(*b.fill);
  }
  if (b.axial_layering) j["axial_layering"] = *b.axial_layering;
}

void from_json(const nlohmann::json& j, BedOrigin& b) {
  b = BedOrigin{};
  if (j.is_null()) return;
  const auto f = fields(j, "summary 'bed'");
  if (j.contains("method") && j.at("method") == "import") {
    b.imported = ImportedBed{j.value("file", ""), j.value("format", ""), j.value("velocities", false), j.value("angular_velocities", false),
                             j.value("start_time_s", 0.0), j.value("max_overlap_ratio", 0.0)};
  } else if (j.contains("method")) {
    b.fill = enum_from_name(j, "method", {FillMethod::compact, FillMethod::pour}, FillMethod::compact);
  }
  b.axial_layering = f.optional_number("axial_layering");
}

void to_json(nlohmann::json& j, const WindowMeans& w) {
  j = {{"from_rotation_s", w.from_rotation_s}, {"to_rotation_s", w.to_rotation_s}, {"samples", w.samples}};
  if (w.samples == 0) return;
  j["power_W"] = w.power_W;
  j["torque_N_m"] = w.torque_N_m;
  j["ke_translational_per_ball_J"] = w.ke_translational_per_ball_J;
  j["ke_rotational_per_ball_J"] = w.ke_rotational_per_ball_J;
  j["shell_contacts"] = w.shell_contacts;
  j["shell_slip_speed_mps"] = w.shell_slip_speed_mps;
}

void from_json(const nlohmann::json& j, WindowMeans& w) {
  fields(j, "summary 'window'");  // an object
  w = WindowMeans{j.value("from_rotation_s", 0.0), j.value("to_rotation_s", 0.0), j.value("samples", std::uint64_t{0}),
                  j.value("power_W", 0.0), j.value("torque_N_m", 0.0), j.value("ke_translational_per_ball_J", 0.0),
                  j.value("ke_rotational_per_ball_J", 0.0), j.value("shell_contacts", 0.0), j.value("shell_slip_speed_mps", 0.0)};
}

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
  for (const PhaseSummary& p : s.phases) phases.push_back(phase_json(p));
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
  if (s.bed && !s.bed->empty()) j["bed"] = *s.bed;
  if (s.window) j["window"] = *s.window;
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
  j["scene"] = s.scene ? scene_to_json(*s.scene) : nlohmann::json::object();
  if (s.acoustics) j["acoustics"] = *s.acoustics;
  else if (!s.peaks_without_report.empty()) j["acoustics"] = {{"peaks", peaks_json(s.peaks_without_report)}};
}

void from_json(const nlohmann::json& j, RunSummary& s) {
  s = RunSummary{};
  const auto f = fields(j);
  // the keys every drum summary has had, in the order the study has always checked them
  s.rpm = f.required_number("rpm");
  s.fill_level = f.required_number("fill_level");
  s.particles = static_cast<std::int64_t>(f.required_number("particles"));
  s.statistics.impacts = static_cast<std::uint64_t>(f.required_number("impacts"));
  s.statistics.e80_J = f.required_number("e80_J");
  s.power_W = f.required_number("power_W");
  s.froude = f.required_number("froude");

  s.name = j.value("name", "");
  s.kind = summary_kind(j);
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
  s.bed_rotation_ratio = f.optional_number("bed_rotation_ratio");
  s.shell_layer_rotation_ratio = f.optional_number("shell_layer_rotation_ratio");
  s.surface_angle_deg = f.optional_number("surface_angle_deg");
  s.corotating_fraction = f.optional_number("corotating_fraction");
  s.airborne_fraction = f.optional_number("airborne_fraction");
  s.axial_velocity_fraction = f.optional_number("axial_velocity_fraction");
  if (j.contains("bed") && !j.at("bed").is_null()) s.bed = j.at("bed").get<BedOrigin>();
  if (j.contains("window") && !j.at("window").is_null()) s.window = j.at("window").get<WindowMeans>();
  s.record_angle0_rad = f.optional_number("record_angle0_rad");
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
  if (const nlohmann::json* scene = f.find("scene"); scene && !is_empty_record(*scene)) s.scene = scene_from_summary(*scene);
  const nlohmann::json* report = f.find("acoustics");
  if (report && report->is_null()) report = nullptr;
  if (report && report->is_object() && report->size() == 1 && report->contains("peaks"))
    s.peaks_without_report = peaks_from(report->at("peaks"));  // peaks alone: no synthesis report
  else if (report)
    s.acoustics = synthesis_from_summary(*report);
  else if (const nlohmann::json* peaks = f.find("peaks"))  // a summary from before the acoustics block
    s.peaks_without_report = peaks_from(*peaks);
}

bool is_finished_run_summary(const nlohmann::json& j) { return j.is_object() && j.contains("e80_J"); }

nlohmann::json strip_timing(nlohmann::json j) {
  // bytes_per_particle: the capacity the engine's arrays grew to, which depends on how the bed got into the
  // engine (a fill inserts and trims, a settled bed or checkpoint is loaded at its size), not on the physics
  static const char* timing[] = {"wall_s", "particle_steps_per_s", "threads", "synthesis_s", "spectrum_s", "files", "bytes_per_particle"};
  if (j.is_object()) {
    for (const char* k : timing) j.erase(k);
    for (auto& [k, v] : j.items()) v = strip_timing(std::move(v));
  } else if (j.is_array()) {
    for (auto& v : j) v = strip_timing(std::move(v));
  }
  return j;
}

void to_json(nlohmann::json& j, const SingleContactResult& r) {
  j = {{"normal_speed_mps", r.normal_speed_m_s},
       {"tangential_speed_mps", r.tangential_speed_m_s},
       {"contact_tangential_speed_mps", r.contact_tangential_speed_m_s},
       {"peak_force_N", r.peak_normal_force_n},
       {"contact_duration_s", r.contact_duration_s},
       {"max_overlap_m", r.max_overlap_m},
       {"normal_restitution", r.normal_restitution},
       {"tangential_restitution", json_number(r.tangential_restitution)},
       {"rebound_normal_speed_mps", r.rebound_normal_speed_m_s},
       {"rebound_tangential_speed_mps", r.rebound_tangential_speed_m_s},
       {"rebound_contact_tangential_speed_mps", r.rebound_contact_tangential_speed_m_s},
       {"rebound_angle_centre_deg", r.rebound_angle_centre_deg},
       {"rebound_angle_contact_deg", r.rebound_angle_contact_deg},
       {"final_velocity_1_mps", json_vec(r.final_1.velocity_m_s)},
       {"final_spin_1_rad_s", json_vec(r.final_1.angular_velocity_rad_s)},
       {"final_velocity_2_mps", json_vec(r.final_2.velocity_m_s)},
       {"final_spin_2_rad_s", json_vec(r.final_2.angular_velocity_rad_s)},
       {"touch_time_s", r.touch_time_s},
       {"hertz", {{"peak_force_N", r.hertz_peak_force_n}, {"contact_duration_s", r.hertz_duration_s}, {"max_overlap_m", r.hertz_max_overlap_m},
                  {"effective_modulus_pa", r.effective_modulus_pa}, {"effective_radius_m", r.effective_radius_m}, {"effective_mass_kg", r.effective_mass_kg}}},
       {"law", {{"peak_force_N", r.law_peak_force_n}, {"contact_duration_s", r.law_duration_s}, {"max_overlap_m", r.law_max_overlap_m},
                {"restitution", r.law_restitution}}}};
}

void from_json(const nlohmann::json& j, SingleContactResult& r) {
  r = SingleContactResult{};
  const auto f = fields(j, "summary 'contact'");
  r.normal_speed_m_s = number_or_nan(f, "normal_speed_mps");
  r.tangential_speed_m_s = number_or_nan(f, "tangential_speed_mps");
  r.contact_tangential_speed_m_s = number_or_nan(f, "contact_tangential_speed_mps");
  r.peak_normal_force_n = number_or_nan(f, "peak_force_N");
  r.contact_duration_s = number_or_nan(f, "contact_duration_s");
  r.max_overlap_m = number_or_nan(f, "max_overlap_m");
  r.normal_restitution = number_or_nan(f, "normal_restitution");
  r.tangential_restitution = number_or_nan(f, "tangential_restitution");
  r.rebound_normal_speed_m_s = number_or_nan(f, "rebound_normal_speed_mps");
  r.rebound_tangential_speed_m_s = number_or_nan(f, "rebound_tangential_speed_mps");
  r.rebound_contact_tangential_speed_m_s = number_or_nan(f, "rebound_contact_tangential_speed_mps");
  r.rebound_angle_centre_deg = number_or_nan(f, "rebound_angle_centre_deg");
  r.rebound_angle_contact_deg = number_or_nan(f, "rebound_angle_contact_deg");
  r.final_1 = {vec_from(f, "final_velocity_1_mps"), vec_from(f, "final_spin_1_rad_s")};
  r.final_2 = {vec_from(f, "final_velocity_2_mps"), vec_from(f, "final_spin_2_rad_s")};
  r.touch_time_s = number_or_nan(f, "touch_time_s");
  const auto hertz = fields(f.required("hertz"), "summary 'contact.hertz'");
  r.hertz_peak_force_n = number_or_nan(hertz, "peak_force_N");
  r.hertz_duration_s = number_or_nan(hertz, "contact_duration_s");
  r.hertz_max_overlap_m = number_or_nan(hertz, "max_overlap_m");
  r.effective_modulus_pa = number_or_nan(hertz, "effective_modulus_pa");
  r.effective_radius_m = number_or_nan(hertz, "effective_radius_m");
  r.effective_mass_kg = number_or_nan(hertz, "effective_mass_kg");
  const auto law = fields(f.required("law"), "summary 'contact.law'");
  r.law_peak_force_n = number_or_nan(law, "peak_force_N");
  r.law_duration_s = number_or_nan(law, "contact_duration_s");
  r.law_max_overlap_m = number_or_nan(law, "max_overlap_m");
  r.law_restitution = number_or_nan(law, "restitution");
}

void to_json(nlohmann::json& j, const SingleContactSummary& s) {
  const SingleContactResult& c = s.contact;
  j = nlohmann::json::object();
  j["name"] = s.name;
  j["kind"] = to_string(s.kind);
  j["particles"] = s.particles;
  j["dt_s"] = c.dt_s;
  j["steps"] = c.steps;
  j["simulated_s"] = c.simulated_s;
  j["wall_s"] = s.wall_s;
  j["particle_steps_per_s"] = s.particle_steps_per_s;
  j["threads"] = s.threads;
  j["impacts"] = s.impacts;
  j["impact_speed_mps"] = c.normal_speed_m_s;
  j["peak_force_N"] = c.peak_normal_force_n;
  j["contact_duration_s"] = c.contact_duration_s;
  j["restitution"] = c.normal_restitution;
  j["energy_J"] = s.energy_J;
  j["hertz"] = {{"peak_force_N", c.hertz_peak_force_n}, {"contact_duration_s", c.hertz_duration_s}, {"effective_modulus_pa", c.effective_modulus_pa}};
  j["steps_per_contact"] = c.hertz_duration_s / c.dt_s;
  j["contact"] = c;
  j["phases"] = nlohmann::json::array({phase_json({"impact", c.steps, s.wall_s, c.simulated_s, s.particle_steps_per_s})});
  j["scene"] = s.scene ? scene_to_json(*s.scene) : nlohmann::json::object();
  if (s.acoustics) j["acoustics"] = *s.acoustics;
}

void from_json(const nlohmann::json& j, SingleContactSummary& s) {
  s = SingleContactSummary{};
  const acoustics::JsonFields<SummaryError> f{j, "summary", "is it a plate_impact or sphere_collision run's summary.json?"};
  s.kind = summary_kind(j);
  if (s.kind == SceneKind::drum) f.fail("a drum run's summary (kind \"drum\"); read it as a RunSummary");
  s.contact = f.required("contact").get<SingleContactResult>();
  s.contact.dt_s = f.required_number("dt_s");
  const nlohmann::json& steps = f.required("steps");
  if (!steps.is_number_unsigned()) f.fail("'steps' must be a non-negative integer");
  s.contact.steps = steps.get<std::uint64_t>();
  s.contact.simulated_s = f.required_number("simulated_s");
  s.name = j.value("name", "");
  s.particles = j.value("particles", s.kind == SceneKind::sphere_collision ? 2 : 1);
  s.wall_s = j.value("wall_s", 0.0);
  s.particle_steps_per_s = j.value("particle_steps_per_s", 0.0);
  s.threads = j.value("threads", 0);
  s.impacts = j.value("impacts", std::uint64_t{0});
  s.energy_J = j.value("energy_J", 0.0);
  if (const nlohmann::json* scene = f.find("scene"); scene && !is_empty_record(*scene)) s.scene = scene_from_summary(*scene);
  if (const nlohmann::json* report = f.find("acoustics"); report && !report->is_null()) s.acoustics = synthesis_from_summary(*report);
}

SceneKind summary_kind(const nlohmann::json& j) {
  return enum_from_name(j, "kind", {SceneKind::drum, SceneKind::plate_impact, SceneKind::sphere_collision}, SceneKind::drum);
}

RunSummary recording_summary_from_json(const nlohmann::json& j) {
  if (j.contains("kind") && j.at("kind").is_string() && j.at("kind").get<std::string>() != to_string(SceneKind::drum))
    throw SummaryError("a '" + j.at("kind").get<std::string>() + "' run; windows need a drum run's recording");
  if (!j.contains("scene")) throw SummaryError("no 'scene' (written by an older millsound? rerun the condition)");
  // what a recording needs beyond from_json's required keys (an older summary defaults them to 0)
  const auto f = fields(j);
  for (const char* key : {"particles", "dt_s", "record_start_s", "record_s"}) f.required_number(key);
  RunSummary s = j.get<RunSummary>();
  if (!s.scene) throw SummaryError("an empty 'scene' (written by an older millsound? rerun the condition)");
  return s;
}

std::int64_t scene_seed(const RunSummary& s) { return s.scene ? static_cast<std::int64_t>(s.scene->seed) : -1; }

double scene_drum_diameter_m(const RunSummary& s) { return s.scene ? s.scene->drum.diameter_m : 0.0; }

nlohmann::json scene_record_without(const RunSummary& s, const std::vector<std::string>& dotted_keys) {
  nlohmann::json scene = s.scene ? scene_to_json(*s.scene) : nlohmann::json::object();
  for (const std::string& k : dotted_keys) {
    const auto dot = k.find('.');
    const std::string table = k.substr(0, dot), key = k.substr(dot + 1);
    if (scene.contains(table) && scene[table].is_object()) scene[table].erase(key);
  }
  return scene;
}

std::vector<SensorPeaks> sensor_peaks(const RunSummary& s) {
  std::vector<SensorPeaks> out;
  for (const acoustics::ChannelPeaks& c : s.acoustics ? s.acoustics->peaks : s.peaks_without_report) out.push_back({c.sensor, c.modes});
  return out;
}

}  // namespace millsound::drum
