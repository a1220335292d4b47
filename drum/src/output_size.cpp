// The upper estimate of a drum run's outputs and the free-space check (output_size.hpp).
#include "millsound/drum/output_size.hpp"

#include <sys/statvfs.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <utility>
#include <vector>

#include "env_number.hpp"
#include "fill.hpp"
#include "millsound/acoustics/number_text.hpp"

namespace millsound::drum {
namespace fs = std::filesystem;

namespace {
std::string gb(double bytes) { return acoustics::number_text(bytes * 1e-9, 3) + " GB"; }
}  // namespace

std::string OutputEstimate::parts() const {
  std::vector<std::pair<double, const char*>> p = {{impacts_csv, "impacts.csv"}, {monitors_csv, "monitors.csv"},
                                                   {snapshots, "snapshots"},     {beds, "beds"},
                                                   {signal, "signal.wav/csv and spectrum.csv"}};
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) { return a.first > b.first; });
  std::string out;
  for (const auto& [bytes, name] : p)
    if (bytes > 0.01 * total()) out += (out.empty() ? "" : ", ") + std::string(name) + " " + gb(bytes);
  return out;
}

OutputEstimate estimate_output(const Scene& s) {
  OutputEstimate e;
  if (s.kind != SceneKind::drum) return e;
  const double balls = static_cast<double>(s.drum.particle_count > 0 ? s.drum.particle_count : fill_particle_count(s));
  const double dt = s.time.dt_s;
  const double rotation_s = s.time.steady == SteadyMode::fixed ? s.time.steady_s : s.time.max_s;  // auto: at most max_s
  const double steps = std::ceil((s.time.settle_s + rotation_s + s.time.record_s) / dt);
  if (s.impacts.enabled)
    e.impacts_csv = kOnsetsPerBallSecond * balls * std::max(1.0, s.drum.rpm / 60.0) * s.time.record_s * kImpactRowBytes;
  e.monitors_csv = (std::floor(steps / static_cast<double>(s.output.monitors_every)) + 1.0) * kMonitorRowBytes;
  const double snapshots = (s.output.vtk_every > 0 ? std::floor(steps / static_cast<double>(s.output.vtk_every)) : 0.0) +
                           (s.output.snapshots ? 1.0 : 0.0);
  e.snapshots = snapshots * (balls * kSnapshotBytesPerBall + kFileHeaderBytes);
  const bool data = s.output.beds == BedOutput::data || s.output.beds == BedOutput::both;
  const bool native = s.output.beds == BedOutput::native || s.output.beds == BedOutput::both;
  // settled + final; a native bed is the engine's state, at most what a ball takes in memory (kMaxBytesPerBall)
  e.beds = 2.0 * ((data ? balls * kDataBedBytesPerBall + kFileHeaderBytes : 0.0) + (native ? balls * kMaxBytesPerBall + kFileHeaderBytes : 0.0));
  if (s.acoustics.enabled && !s.acoustics.sensors.empty()) {
    const double samples = std::floor(s.time.record_s * s.acoustics.sample_rate_hz) + 1.0;
    const double sensors = static_cast<double>(s.acoustics.sensors.size());
    e.signal = samples * sensors * (4.0 + 25.0) + (0.5 * samples + 1.0) * (sensors + 1.0) * 25.0;  // as synthesise_to_directory
  }
  e.other = 1e6;  // summary.json (tens of kB) and the directory entries
  return e;
}

double free_bytes(const fs::path& dir) {
  if (const auto forced = env_number("MILLSOUND_FREE_BYTES"); forced && *forced >= 0.0) return *forced;  // tests of the refusal
  std::error_code ec;
  fs::path p = fs::absolute(dir, ec);
  while (!p.empty() && !fs::exists(p, ec) && p != p.parent_path()) p = p.parent_path();
  struct statvfs st {};
  if (p.empty() || ::statvfs(p.c_str(), &st) != 0) return -1.0;
  return static_cast<double>(st.f_bavail) * static_cast<double>(st.f_frsize);
}

void check_free_space(double bytes, const std::string& parts, const fs::path& dir, const std::string& what, const std::string& fix) {
  const double free = free_bytes(dir);
  if (free < 0.0 || kDiskMargin * bytes <= free) return;
  throw SceneError(what + " would write about " + gb(bytes) + " (" + parts + ") into " + dir.string() + ", whose filesystem has " +
                   gb(free) + " free; the limit is the free space / " + acoustics::number_text(kDiskMargin, 3) +
                   " (README \"Limits\"). " + fix);
}

}  // namespace millsound::drum
