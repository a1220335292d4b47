// The impact list (SoA) and its CSV form: a tolerant reader (any column order, extra columns ignored, so
// other DEM codes' exports work) that never returns a partial list, and a full-precision atomic writer.
#include "millsound/acoustics/impacts.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <numbers>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <string_view>

#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/acoustics/config.hpp"
#include "millsound/acoustics/model.hpp"

namespace millsound::acoustics {

void ImpactList::reserve(std::size_t n) {
  for (auto* column : {&t_s, &x_m, &y_m, &z_m, &theta_rad, &axial_m, &vn_mps, &vt_mps, &energy_J, &peak_force_N,
                       &duration_s})
    column->reserve(n);
  particle.reserve(n);
  counted.reserve(n);
}

void ImpactList::clear() {
  for (auto* column : {&t_s, &x_m, &y_m, &z_m, &theta_rad, &axial_m, &vn_mps, &vt_mps, &energy_J, &peak_force_N,
                       &duration_s})
    column->clear();
  particle.clear();
  counted.clear();
}

void ImpactList::push_back(const Impact& impact) {
  t_s.push_back(impact.t_s);
  particle.push_back(impact.particle);
  x_m.push_back(impact.x_m);
  y_m.push_back(impact.y_m);
  z_m.push_back(impact.z_m);
  theta_rad.push_back(impact.theta_rad);
  axial_m.push_back(impact.axial_m);
  vn_mps.push_back(impact.vn_mps);
  vt_mps.push_back(impact.vt_mps);
  energy_J.push_back(impact.energy_J);
  peak_force_N.push_back(impact.peak_force_N);
  duration_s.push_back(impact.duration_s);
  counted.push_back(impact.counted);
}

Impact ImpactList::row(std::size_t i) const {
  return {t_s[i],    particle[i], x_m[i],      y_m[i],          z_m[i],        theta_rad[i], axial_m[i],
          vn_mps[i], vt_mps[i],   energy_J[i], peak_force_N[i], duration_s[i], counted[i]};
}

namespace {

namespace fs = std::filesystem;

// Column order of the writer; the reader accepts any order.
enum Column : int { kT, kParticle, kX, kY, kZ, kTheta, kAxial, kVn, kVt, kEnergy, kForce, kDuration, kCounted, kColumns };
constexpr const char* kColumnNames[kColumns] = {"t_s",       "particle", "x_m",          "y_m",        "z_m",
                                                "theta_rad", "axial_m",  "vn_mps",       "vt_mps",     "energy_J",
                                                "peak_force_N", "duration_s", "counted"};

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '"')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r' || s.back() == '"')) s.remove_suffix(1);
  return s;
}

class CsvError {
 public:
  explicit CsvError(const fs::path& path) : path_(path.string()) {}
  [[noreturn]] void at(std::size_t line, const std::string& what) const {
    throw std::runtime_error("impacts CSV '" + path_ + "', line " + std::to_string(line) + ": " + what);
  }
  [[noreturn]] void file(const std::string& what) const {
    throw std::runtime_error("impacts CSV '" + path_ + "': " + what);
  }

 private:
  std::string path_;
};

}  // namespace

ImpactList read_impacts_csv(const fs::path& path, const ImpactCsvOptions& options) {
  const CsvError error(path);
  std::ifstream in(path, std::ios::binary);
  if (!in) error.file("cannot open the file (check the path and permissions)");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  const std::string text = buffer.str();
  if (in.bad()) error.file("read error");

  // Split into lines lazily; skip blank lines and lines starting with '#'.
  std::size_t pos = 0, line_no = 0;
  auto next_line = [&](std::string_view& line) {
    while (pos < text.size()) {
      const std::size_t end = text.find('\n', pos);
      const std::size_t stop = end == std::string::npos ? text.size() : end;
      line = std::string_view(text).substr(pos, stop - pos);
      pos = stop + 1;
      ++line_no;
      const std::string_view t = trim(line);
      if (!t.empty() && t.front() != '#') return true;
    }
    return false;
  };

  std::string_view header;
  if (!next_line(header))
    error.file("the file is empty: expected a header row such as 't_s,theta_rad,axial_m,vn_mps' and one row per impact");
  const std::size_t header_line = line_no;
  std::vector<int> role;  // per file column: Column or -1 (ignored)
  int index_of[kColumns];
  for (int& i : index_of) i = -1;
  {
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = header.find(',', start);
      const std::string_view name = trim(header.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      int r = -1;
      for (int c = 0; c < kColumns; ++c)
        if (name == kColumnNames[c]) r = c;
      if (r >= 0) {
        if (index_of[r] >= 0)
          error.at(header_line, "column '" + std::string(name) + "' appears twice in the header: keep one");
        index_of[r] = static_cast<int>(role.size());
      }
      role.push_back(r);
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
  }
  const bool has_angle = index_of[kTheta] >= 0 && index_of[kAxial] >= 0;
  const bool has_xyz = index_of[kX] >= 0 && index_of[kY] >= 0 && index_of[kZ] >= 0;
  if (index_of[kT] < 0) error.at(header_line, "missing required column 't_s' (impact onset time in s)");
  if (!has_angle && !has_xyz)
    error.at(header_line, "missing the impact point: give columns 'theta_rad' and 'axial_m' (shell frame) or 'x_m', 'y_m', 'z_m' (lab frame)");
  if (index_of[kVn] < 0) {
    if (index_of[kEnergy] < 0)
      error.at(header_line, "missing required column 'vn_mps' (normal impact speed in m/s) or 'energy_J'");
    if (!(options.particle_mass_kg > 0.0))
      error.at(header_line, "has 'energy_J' but no 'vn_mps': the particle mass is needed to convert (set the ball size and density in the scene, or add a 'vn_mps' column)");
  }

  ImpactList list;
  std::string_view line;
  double cell[kColumns];
  while (next_line(line)) {
    for (double& v : cell) v = 0.0;
    std::size_t start = 0, column = 0;
    while (true) {
      const std::size_t comma = line.find(',', start);
      const std::string_view raw = trim(line.substr(start, comma == std::string_view::npos ? std::string_view::npos : comma - start));
      if (column >= role.size())
        error.at(line_no, "has more cells than the header's " + std::to_string(role.size()) + " columns (a stray comma?)");
      const int r = role[column];
      if (r >= 0) {
        double value = 0.0;
        const auto [end, ec] = std::from_chars(raw.data(), raw.data() + raw.size(), value);
        if (raw.empty() || ec != std::errc() || end != raw.data() + raw.size() || !std::isfinite(value))
          error.at(line_no, "column " + std::to_string(column + 1) + " ('" + kColumnNames[r] + "'): '" + std::string(raw) +
                                "' is not a finite number; fix or remove the row");
        cell[r] = value;
      }
      ++column;
      if (comma == std::string_view::npos) break;
      start = comma + 1;
    }
    if (column != role.size())
      error.at(line_no, "has " + std::to_string(column) + " cells but the header has " + std::to_string(role.size()) +
                            " columns (truncated row?); complete or remove it");
    auto bad = [&](int c, const std::string& why) {
      error.at(line_no, "column " + std::to_string(index_of[c] + 1) + " ('" + kColumnNames[c] + "') = " +
                            std::to_string(cell[c]) + ": " + why);
    };
    Impact impact;
    impact.t_s = cell[kT];
    if (index_of[kParticle] >= 0) {
      const double p = cell[kParticle];
      if (p < 0 || p != std::floor(p) || p > std::numeric_limits<ParticleId>::max()) bad(kParticle, "must be a whole number in [0, 2^32)");
      impact.particle = static_cast<ParticleId>(p);
    }
    impact.x_m = cell[kX];
    impact.y_m = cell[kY];
    impact.z_m = cell[kZ];
    if (has_angle) {
      impact.theta_rad = cell[kTheta];
      impact.axial_m = cell[kAxial];
    } else {  // drum axis = lab z: theta_drum = atan2(y, x) - drum_angle(t)
      impact.theta_rad = std::atan2(cell[kY], cell[kX]) - drum_angle(impact.t_s, options.omega_rad_per_s, options.drum_angle0_rad);
      impact.theta_rad = wrap_angle(impact.theta_rad);
      impact.axial_m = cell[kZ];
    }
    impact.vt_mps = cell[kVt];
    impact.energy_J = cell[kEnergy];
    impact.peak_force_N = cell[kForce];
    impact.duration_s = cell[kDuration];
    if (impact.energy_J < 0) bad(kEnergy, "must be >= 0");
    if (impact.peak_force_N < 0) bad(kForce, "must be >= 0 (0 = unknown)");
    if (impact.duration_s < 0) bad(kDuration, "must be >= 0 (0 = unknown)");
    if (index_of[kVn] >= 0) {
      impact.vn_mps = cell[kVn];
      if (impact.vn_mps < 0) bad(kVn, "must be >= 0 (the magnitude of the normal approach speed)");
      if (index_of[kEnergy] < 0 && options.particle_mass_kg > 0.0)
        impact.energy_J = impact_energy(options.particle_mass_kg, impact.vn_mps);  // E = 1/2 m v_n^2
    } else {
      impact.vn_mps = std::sqrt(2.0 * impact.energy_J / options.particle_mass_kg);  // v_n = sqrt(2E/m)
    }
    if (index_of[kCounted] >= 0) {
      if (cell[kCounted] != 0.0 && cell[kCounted] != 1.0) bad(kCounted, "must be 0 or 1");
      impact.counted = static_cast<std::uint8_t>(cell[kCounted]);
    } else {
      impact.counted = impact.vn_mps >= options.impact_threshold_mps ? 1 : 0;
    }
    list.push_back(impact);
  }
  return list;
}

void write_impacts_csv(const fs::path& path, const ImpactList& impacts) {
  const std::size_t n = impacts.size();
  for (const auto* column : {&impacts.x_m, &impacts.y_m, &impacts.z_m, &impacts.theta_rad, &impacts.axial_m,
                             &impacts.vn_mps, &impacts.vt_mps, &impacts.energy_J, &impacts.peak_force_N,
                             &impacts.duration_s})
    if (column->size() != n) throw std::invalid_argument("write_impacts_csv: ImpactList columns differ in length");
  if (impacts.particle.size() != n || impacts.counted.size() != n)
    throw std::invalid_argument("write_impacts_csv: ImpactList columns differ in length");

  write_file_atomically(path, [&](const fs::path& temp) {
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (file == nullptr) throw std::runtime_error("cannot create '" + path.string() + "' (check that the directory exists and is writable)");
    std::string out;
    out.reserve(1 << 20);
    bool ok = true;
    for (int c = 0; c < kColumns; ++c) {
      out += kColumnNames[c];
      out += c + 1 < kColumns ? ',' : '\n';
    }
    char number[32];
    auto put = [&](double v, char sep) {  // %.17g: round-trips every double
      const auto result = std::to_chars(number, number + sizeof number, v, std::chars_format::general, 17);
      out.append(number, result.ptr);
      out += sep;
    };
    for (std::size_t i = 0; i < n; ++i) {
      put(impacts.t_s[i], ',');
      out += std::to_string(impacts.particle[i]);
      out += ',';
      put(impacts.x_m[i], ',');
      put(impacts.y_m[i], ',');
      put(impacts.z_m[i], ',');
      put(impacts.theta_rad[i], ',');
      put(impacts.axial_m[i], ',');
      put(impacts.vn_mps[i], ',');
      put(impacts.vt_mps[i], ',');
      put(impacts.energy_J[i], ',');
      put(impacts.peak_force_N[i], ',');
      put(impacts.duration_s[i], ',');
      out += impacts.counted[i] ? '1' : '0';
      out += '\n';
      if (out.size() > (1u << 20) - 512) {
        ok = ok && std::fwrite(out.data(), 1, out.size(), file) == out.size();
        out.clear();
      }
    }
    ok = ok && std::fwrite(out.data(), 1, out.size(), file) == out.size();
    ok = (std::fclose(file) == 0) && ok;
    if (!ok) throw std::runtime_error("write error on '" + path.string() + "' (disk full?)");
  });
}

double drum_angle0_from_impacts(const ImpactList& impacts, double omega) {
  auto has_lab_point = [&](std::size_t i) { return impacts.x_m[i] != 0.0 || impacts.y_m[i] != 0.0; };
  auto angle0_of = [&](std::size_t i) {  // drum angle at t = 0 that row i implies
    return drum_angle0(std::atan2(impacts.y_m[i], impacts.x_m[i]) - impacts.theta_rad[i], omega, impacts.t_s[i]);
  };
  double c = 0.0, s = 0.0;
  std::size_t n = 0;
  for (std::size_t i = 0; i < impacts.size(); ++i)
    if (has_lab_point(i)) c += std::cos(angle0_of(i)), s += std::sin(angle0_of(i)), ++n;
  if (n == 0)
    throw std::invalid_argument("a lab-mounted sensor needs the impacts' lab-frame positions (columns x_m, y_m) to place "
                                "them relative to the turning drum; the list has none. Give the list x_m, y_m or mount the sensor on the shell");
  const double angle0 = std::atan2(s, c);
  constexpr double kTolerance_rad = 1e-6;  // 0.3 µm of arc at R = 0.3 m: rounding, not a speed change
  for (std::size_t i = 0; i < impacts.size(); ++i) {
    if (!has_lab_point(i)) continue;
    const double off = wrap_angle(angle0_of(i) - angle0);
    if (std::abs(off) > kTolerance_rad) {
      char buf[640];
      std::snprintf(buf, sizeof buf,
                    "impact row %zu (t = %.9g s): its lab and drum-frame angles are %.3g rad off a drum turning at a constant "
                    "%.6g rad/s (drum.rpm = %.6g); lab-mounted sensors need a list recorded at the scene's constant speed "
                    "(not during the ramp): set drum.rpm to the run's, or mount the sensor on the shell",
                    i + 2, impacts.t_s[i], off, omega, omega * 30.0 / std::numbers::pi);
      throw std::invalid_argument(buf);
    }
  }
  return angle0;
}

}  // namespace millsound::acoustics
