// Checkpoint files of an interrupted run and the driver state they carry (see checkpoint.hpp).
#include "checkpoint.hpp"

#include <cstdio>
#include <fstream>
#include <sstream>

#include "adapters.hpp"
#include "millsound/drum/output.hpp"
#include "millsound/drum/scene.hpp"

namespace millsound::drum {

namespace {

const char* const kCheckpointFiles[] = {"engine.bin", "state.json", "scene.toml"};

std::string read_binary(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw SceneError(file.string() + ": checkpoint file missing or unreadable; the checkpoint is incomplete, start the run afresh");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

std::map<std::string, std::string> read_checkpoint(const std::filesystem::path& ck) {
  const std::filesystem::path mf = ck / "manifest.json";
  if (!std::filesystem::exists(mf))
    throw SceneError(mf.string() + ": missing; the checkpoint is incomplete (interrupted while it was written?) or was "
                     "written by an older millsound; start the run afresh");
  nlohmann::json manifest;
  try {
    manifest = nlohmann::json::parse(read_binary(mf));
  } catch (const nlohmann::json::exception& e) {
    throw SceneError(mf.string() + ": damaged, not valid JSON (" + e.what() + "); start the run afresh");
  }
  std::map<std::string, std::string> files;
  for (const char* name : kCheckpointFiles) {
    const std::filesystem::path f = ck / name;
    std::uint64_t bytes = 0;
    std::string hash;
    try {
      bytes = manifest.at("files").at(name).at("bytes").get<std::uint64_t>();
      hash = manifest.at("files").at(name).at("fnv1a64").get<std::string>();
    } catch (const nlohmann::json::exception& e) {
      throw SceneError(mf.string() + ": damaged, no valid entry for " + name + " (" + e.what() + "); start the run afresh");
    }
    std::string data = read_binary(f);
    if (data.size() != bytes)
      throw SceneError(f.string() + ": " + (data.size() < bytes ? "truncated" : "damaged") + ": " + std::to_string(data.size()) +
                     " bytes, the checkpoint manifest says " + std::to_string(bytes) + "; start the run afresh");
    if (fnv1a64_hex(data) != hash)
      throw SceneError(f.string() + ": damaged: its checksum (FNV-1a " + fnv1a64_hex(data) + ") differs from the manifest's (" +
                     hash + "); start the run afresh");
    files[name] = std::move(data);
  }
  return files;
}

std::string fnv1a64_hex(std::string_view data) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (unsigned char c : data) h = (h ^ c) * 0x100000001b3ull;
  char buf[19];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

void write_checkpoint(const std::filesystem::path& ck, const std::map<std::string, std::string>& files) {
  std::filesystem::create_directories(ck);
  nlohmann::json manifest;
  for (const auto& [name, data] : files) {
    write_text_file(ck / name, data);
    manifest["files"][name] = {{"bytes", data.size()}, {"fnv1a64", fnv1a64_hex(data)}};
  }
  write_text_file(ck / "manifest.json", manifest.dump(1) + "\n");  // last: a checkpoint without it is incomplete
}

RestoredRun restore_checkpoint(const Scene& s, const std::filesystem::path& ckpt, const std::map<std::string, std::string>& files) {
  RestoredRun r;
  const std::string state_file = (ckpt / "state.json").string(), engine_file = (ckpt / "engine.bin").string();
  nlohmann::json j;
  bool events = false;
  try {
    j = nlohmann::json::parse(files.at("state.json"));
    r.state.from_json(j);
    if (r.state.phase < kSettle || r.state.phase > kRecord) throw std::out_of_range("phase " + std::to_string(r.state.phase) + " is not 0..2");
    events = r.state.phase == kRecord && s.impacts.enabled;
    if (j.contains("wall_events") && j.at("wall_events").get<bool>() != events)
      throw std::out_of_range(std::string("wall_events is ") + (events ? "false" : "true") + " in the " + kPhaseNames[r.state.phase] + " phase");
    if (events) {
      r.recorder.emplace(s.impacts.min_normal_velocity_mps, s.drum.length_m);
      r.recorder->load(j.at("recorder"));
    }
  } catch (const std::exception& e) {
    throw SceneError(state_file + ": damaged or inconsistent driver state (" + e.what() + "); start the run afresh");
  }
  r.engine.emplace(engine_config(s, false));
  std::istringstream in(files.at("engine.bin"));
  try {
    r.engine->load(in);  // restores the checkpoint's event setting
  } catch (const std::exception& e) {
    throw SceneError(engine_file + ": damaged engine state (" + e.what() + "); start the run afresh");
  }
  if (in.peek() != std::char_traits<char>::eof())
    throw SceneError(engine_file + ": damaged engine state (" + std::to_string(files.at("engine.bin").size() - static_cast<std::size_t>(in.tellg())) +
                     " bytes after its end); start the run afresh");
  if (!j.contains("wall_events"))
    r.engine->set_record_wall_events(events);  // written before checkpoints said so (events on throughout): physics unchanged
  else if (r.engine->record_wall_events() != events)
    throw SceneError(engine_file + ": wall-event recording is " + (r.engine->record_wall_events() ? "on" : "off") +
                     " in the engine state but the run is in the " + kPhaseNames[r.state.phase] + " phase (events " +
                     (events ? "on" : "off") + " expected); the checkpoint is inconsistent, start the run afresh");
  if (r.engine->particles().size() != static_cast<std::size_t>(r.state.particles))
    throw SceneError(engine_file + ": holds " + std::to_string(r.engine->particles().size()) + " particles, " + state_file +
                     " says " + std::to_string(r.state.particles) + "; the checkpoint is inconsistent, start the run afresh");
  return r;
}

std::map<std::string, std::string> checkpoint_files(const Scene& scene, const DriverState& state, const kernels::Engine& engine,
                                                    const ImpactRecorder* recorder) {
  std::map<std::string, std::string> files;
  {
    std::ostringstream bin(std::ios::binary);
    engine.save(bin);
    files["engine.bin"] = bin.str();
  }
  nlohmann::json j = state.to_json();
  j["wall_events"] = engine.record_wall_events();  // engine.bin says so too; cross-checked on resume
  if (recorder) recorder->save(j["recorder"]);
  files["state.json"] = j.dump();
  files["scene.toml"] = scene_to_toml(scene);
  return files;
}

nlohmann::json DriverState::to_json() const {
  nlohmann::json j;
  j["phase"] = phase;
  j["phase_steps"] = std::vector<std::uint64_t>(std::begin(phase_steps), std::end(phase_steps));
  j["phase_wall_s"] = std::vector<double>(std::begin(phase_wall_s), std::end(phase_wall_s));
  j["fill_wall_s"] = fill_wall_s;
  j["fill_steps"] = fill_steps;
  j["fill_level_compacted"] = fill_level_compacted;
  j["fill_solid_fraction_compacted"] = fill_solid_fraction_compacted;
  j["particles_inserted"] = particles_inserted;
  j["fill_solid_fraction"] = fill_solid_fraction;
  j["fill_level_envelope"] = fill_level_envelope;
  j["particles"] = particles;
  j["fill_level"] = fill_level;
  j["rotate_steps_target"] = rotate_steps_target;
  j["win"] = {win_ke, win_power, prev_ke, prev_power, steady_at_s, record_start_s, record_angle0_rad};
  j["win_sq"] = {win_ke_sq, win_power_sq, prev_ke_sd, prev_power_sd};
  j["win_samples"] = win_samples;
  j["win_start_step"] = win_start_step;
  j["have_prev"] = have_prev;
  j["rec"] = {rec_ke, rec_torque, rec_power, rec_bed_omega, rec_shell_omega, rec_surface_angle, rec_corotating, rec_airborne, rec_axial};
  j["rec_samples"] = rec_samples;
  j["monitors"] = nlohmann::json::array();
  for (const MonitorSample& m : monitors) j["monitors"].push_back(m.to_array());
  j["origin"] = origin;
  return j;
}
void DriverState::from_json(const nlohmann::json& j) {
  phase = j.at("phase");
  for (int i = 0; i < 3; ++i) phase_steps[i] = j.at("phase_steps").at(i), phase_wall_s[i] = j.at("phase_wall_s").at(i);
  fill_wall_s = j.at("fill_wall_s");
  fill_steps = j.at("fill_steps");
  fill_level_compacted = j.at("fill_level_compacted");
  fill_solid_fraction_compacted = j.at("fill_solid_fraction_compacted");
  particles_inserted = j.at("particles_inserted");
  fill_solid_fraction = j.at("fill_solid_fraction");
  fill_level_envelope = j.at("fill_level_envelope");
  particles = j.at("particles");
  fill_level = j.at("fill_level");
  rotate_steps_target = j.at("rotate_steps_target");
  const auto& w = j.at("win");
  win_ke = w.at(0), win_power = w.at(1), prev_ke = w.at(2), prev_power = w.at(3), steady_at_s = w.at(4),
  record_start_s = w.at(5), record_angle0_rad = w.at(6);
  const auto& wq = j.at("win_sq");
  win_ke_sq = wq.at(0), win_power_sq = wq.at(1), prev_ke_sd = wq.at(2), prev_power_sd = wq.at(3);
  win_samples = j.at("win_samples");
  win_start_step = j.at("win_start_step");
  have_prev = j.at("have_prev");
  const auto& r = j.at("rec");
  rec_ke = r.at(0), rec_torque = r.at(1), rec_power = r.at(2), rec_bed_omega = r.at(3), rec_shell_omega = r.at(4);
  rec_surface_angle = r.at(5), rec_corotating = r.at(6);
  rec_airborne = r.size() > 7 ? r.at(7).get<double>() : 0.0;  // checkpoints before airborne_fraction
  rec_axial = r.size() > 8 ? r.at(8).get<double>() : 0.0;     // checkpoints before axial_velocity_fraction
  rec_samples = j.at("rec_samples");
  monitors.clear();
  for (const auto& row : j.at("monitors")) monitors.push_back(MonitorSample::from_array(row.get<std::vector<double>>()));
  origin = j.contains("origin") ? j.at("origin").get<BedOrigin>() : BedOrigin{};  // checkpoints before imported beds: empty
}

}  // namespace millsound::drum
