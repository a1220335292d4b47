#pragma once
// Properties the fuzz targets check, shared with the gtest that replays the corpus and the crash regressions
// (tests/robustness/test_fuzz_regressions.cpp). Each check returns "" when the input was handled as documented
// (a valid result that satisfies the invariants below, or the documented exception type) and otherwise a
// description of the violation. Crashes, sanitizer reports and hangs are caught by the fuzzer/ctest itself.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <string_view>
#include <system_error>
#include <unistd.h>
#include <vector>

#include <nlohmann/json.hpp>

#include "millsound/acoustics/impacts.hpp"
#include "millsound/drum/scene.hpp"

namespace millsound::fuzz {

/// A per-process scratch directory (the fuzzer runs one input at a time per process).
inline const std::filesystem::path& scratch_dir() {
  static const std::filesystem::path dir = [] {
    auto d = std::filesystem::temp_directory_path() / ("millsound-fuzz-" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline bool all_finite(const std::vector<double>& column) {
  for (double v : column)
    if (!std::isfinite(v)) return false;
  return true;
}

/// Every number in a JSON tree is finite (a validated scene must never carry NaN/Inf).
inline bool json_all_finite(const nlohmann::json& j, std::string& where, const std::string& path = "") {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!json_all_finite(*it, where, path.empty() ? it.key() : path + "." + it.key())) return false;
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i)
      if (!json_all_finite(j[i], where, path + "[" + std::to_string(i) + "]")) return false;
  } else if (j.is_number_float() && !std::isfinite(j.get<double>())) {
    where = path + " = " + std::to_string(j.get<double>());
    return false;
  }
  return true;
}

/// Invariants of a list read_impacts_csv returned: equal column lengths, finite values, v_n >= 0,
/// counted in {0, 1}, energy/force/duration >= 0.
inline std::string impact_list_violation(const acoustics::ImpactList& l) {
  const std::size_t n = l.size();
  for (const auto* c : {&l.x_m, &l.y_m, &l.z_m, &l.theta_rad, &l.axial_m, &l.vn_mps, &l.vt_mps, &l.energy_J,
                        &l.peak_force_N, &l.duration_s})
    if (c->size() != n) return "columns differ in length";
  if (l.particle.size() != n || l.counted.size() != n) return "columns differ in length";
  for (const auto* c : {&l.t_s, &l.x_m, &l.y_m, &l.z_m, &l.theta_rad, &l.axial_m, &l.vn_mps, &l.vt_mps,
                        &l.energy_J, &l.peak_force_N, &l.duration_s})
    if (!all_finite(*c)) return "a returned value is NaN or Inf";
  for (std::size_t i = 0; i < n; ++i) {
    if (l.vn_mps[i] < 0) return "row " + std::to_string(i) + ": vn_mps < 0 returned";
    if (l.counted[i] > 1) return "row " + std::to_string(i) + ": counted not 0/1";
    if (l.energy_J[i] < 0 || l.peak_force_N[i] < 0 || l.duration_s[i] < 0)
      return "row " + std::to_string(i) + ": negative energy/force/duration returned";
  }
  return "";
}

inline bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

/// Impacts CSV reader: the first byte picks the reader options (particle mass 0 / 1e-6 kg / 8.4e-3 kg, an
/// impact threshold, a drum speed), the rest is the file. Documented outcome: a list satisfying
/// impact_list_violation() == "" that write_impacts_csv + read_impacts_csv reproduce bit for bit, or
/// std::runtime_error (never another exception type).
inline std::string check_impacts_csv(std::span<const std::uint8_t> data) {
  acoustics::ImpactCsvOptions options;
  if (!data.empty()) {
    const std::uint8_t b = data[0];
    constexpr double kMasses[] = {0.0, 1e-6, 8.4e-3, 1e-300};  // 8.4e-3 kg = the 12.7 mm steel ball
    options.particle_mass_kg = kMasses[b & 3];
    options.impact_threshold_mps = (b & 4) ? 0.1 : 0.0;
    options.omega_rad_per_s = (b & 8) ? 4.712 : 0.0;  // 45 rpm
    options.drum_angle0_rad = (b & 16) ? 1.0 : 0.0;
    data = data.subspan(1);
  }
  const auto in = scratch_dir() / "in.csv";
  {
    std::ofstream f(in, std::ios::binary | std::ios::trunc);
    f.write(reinterpret_cast<const char*>(data.data()), static_cast<std::streamsize>(data.size()));
  }
  acoustics::ImpactList list;
  try {
    list = acoustics::read_impacts_csv(in, options);
  } catch (const std::runtime_error&) {
    return "";  // documented: bad input -> std::runtime_error naming file, line, column
  } catch (const std::exception& e) {
    return std::string("read_impacts_csv threw an undocumented exception type: ") + e.what();
  }
  if (auto v = impact_list_violation(list); !v.empty()) return "read_impacts_csv returned a bad list: " + v;
  const auto out = scratch_dir() / "out.csv";
  try {
    acoustics::write_impacts_csv(out, list);
    const acoustics::ImpactList back = acoustics::read_impacts_csv(out);
    const bool same = same_bits(back.t_s, list.t_s) && same_bits(back.x_m, list.x_m) &&
                      same_bits(back.y_m, list.y_m) && same_bits(back.z_m, list.z_m) &&
                      same_bits(back.theta_rad, list.theta_rad) && same_bits(back.axial_m, list.axial_m) &&
                      same_bits(back.vn_mps, list.vn_mps) && same_bits(back.vt_mps, list.vt_mps) &&
                      same_bits(back.energy_J, list.energy_J) && same_bits(back.peak_force_N, list.peak_force_N) &&
                      same_bits(back.duration_s, list.duration_s) && back.particle == list.particle &&
                      back.counted == list.counted;
    if (!same) return "write_impacts_csv -> read_impacts_csv does not reproduce the list bit for bit";
  } catch (const std::exception& e) {
    return std::string("writing back a list the reader accepted failed: ") + e.what();
  }
  return "";
}

/// Scene parser: leading lines "#set key=value" (TOML comments) become --set overrides, the whole text is
/// the scene. Documented outcome: a Scene whose resolved values are all finite, that scene_to_toml +
/// parse_scene reproduce exactly (same scene_to_json), with fill_particle_count >= 0; or drum::SceneError.
inline std::string check_scene(std::span<const std::uint8_t> data) {
  const std::string text(reinterpret_cast<const char*>(data.data()), data.size());
  std::vector<drum::Override> overrides;
  std::size_t pos = 0;
  while (text.compare(pos, 5, "#set ") == 0) {
    const std::size_t end = text.find('\n', pos);
    const std::string line = text.substr(pos + 5, end == std::string::npos ? std::string::npos : end - pos - 5);
    try {
      overrides.push_back(drum::parse_override(line));
    } catch (const drum::SceneError&) {
      return "";
    } catch (const std::exception& e) {
      return std::string("parse_override threw an undocumented exception type: ") + e.what();
    }
    if (end == std::string::npos) break;
    pos = end + 1;
  }
  drum::Scene scene;
  try {
    scene = drum::parse_scene(text, "fuzz.toml", overrides);
  } catch (const drum::SceneError&) {
    return "";  // documented: bad input -> SceneError naming key, file:line:column and the fix
  } catch (const std::exception& e) {
    return std::string("parse_scene threw an undocumented exception type: ") + e.what();
  }
  try {
    const nlohmann::json j = drum::scene_to_json(scene);
    std::string where;
    if (!json_all_finite(j, where)) return "parse_scene accepted a non-finite value: " + where;
    if (drum::fill_particle_count(scene) < 0) return "fill_particle_count < 0";
    const drum::Scene again = drum::parse_scene(drum::scene_to_toml(scene), "roundtrip.toml");
    if (drum::scene_to_json(again) != j) return "scene_to_toml -> parse_scene does not reproduce the scene";
  } catch (const std::exception& e) {
    return std::string("a scene parse_scene accepted fails to round-trip: ") + e.what();
  }
  return "";
}

}  // namespace millsound::fuzz
