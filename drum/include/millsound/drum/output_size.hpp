#pragma once
// What a drum run writes, estimated before its first step, against the free space of the output's filesystem
// (issue 15: refuse, exit 2, what would exhaust the disk, naming the limit). The estimate is an upper bound
// built from the widest row each writer emits (%.17g numbers) and, for impacts.csv, a measured rate of
// impact onsets with a factor of two above the highest seen (README "Limits").
#include <cstdint>
#include <filesystem>
#include <string>

#include "millsound/drum/scene.hpp"

namespace millsound::drum {

/// Bytes a run's files take at most (each a count × the widest row or record its writer emits).
struct OutputEstimate {
  double impacts_csv = 0.0;  ///< onsets × kImpactRowBytes: kOnsetsPerBallSecond × balls × max(1, rpm/60) × time.record_s rows
  double monitors_csv = 0.0; ///< (settle + rotation + record steps) / output.monitors_every rows × kMonitorRowBytes
  double snapshots = 0.0;    ///< (steps / output.vtk_every + final.vtp) × (balls × kSnapshotBytesPerBall + header)
  double beds = 0.0;         ///< settled and final beds (output.beds) × (balls × bytes per ball of the format + header)
  double signal = 0.0;       ///< signal.wav (4 B) + signal.csv (25 B) per sample and sensor, spectrum.csv
  double other = 0.0;        ///< summary.json and the directory entries
  double total() const { return impacts_csv + monitors_csv + snapshots + beds + signal + other; }
  OutputEstimate& operator+=(const OutputEstimate& o) {  // a sweep's conditions
    impacts_csv += o.impacts_csv, monitors_csv += o.monitors_csv, snapshots += o.snapshots, beds += o.beds, signal += o.signal;
    other += o.other;
    return *this;
  }
  /// "impacts.csv 1.2 GB, snapshots 30 GB, ..." (the parts above 1 % of the total, largest first)
  std::string parts() const;
};

/// Impact onsets per ball and second of recording the estimate assumes: the highest rate measured in the shipped
/// and test scenes (summary.json onsets / particles / record_s: 5–58 at FL 0.35–0.5, 45–60 rpm; the paper drum
/// 23.5 at FL 0.5, 45 rpm). Twice that over-estimated a 10 s paper run 7× (1.6 GB for 237 MB written) and would
/// refuse runs that fit; at this rate and 300 B a row (the paper run's rows average 226 B) the same run reads 0.80 GB.
inline constexpr double kOnsetsPerBallSecond = 60.0;
inline constexpr double kImpactRowBytes = 300.0;          ///< 11 numbers at ≤ 24 characters + id + flag + separators
inline constexpr double kMonitorRowBytes = 240.0;         ///< 8 numbers at ≤ 24 characters + 3 counts + separators
inline constexpr double kSnapshotBytesPerBall = 200.0;    ///< write_vtp: 12 numbers at %.9g + 3 integers per ball
inline constexpr double kDataBedBytesPerBall = 400.0;     ///< LAMMPS data: 6 + 7 numbers at %.17g per ball
inline constexpr double kFileHeaderBytes = 1024.0;        ///< the header of each snapshot and bed file
/// Margin of the disk check: a run is refused when margin × its estimate exceeds the free space.
inline constexpr double kDiskMargin = 1.25;

/// How to write less, for the refusal's message.
inline constexpr const char* kLessOutputHint =
    "Free space or choose another --out, or write less: output.vtk_every = 0 (or larger), a shorter time.record_s, "
    "impacts.enabled = false, output.beds = \"none\"";

/// The upper estimate of a drum scene's outputs (0 for the single-contact scenes, whose outputs are kilobytes).
OutputEstimate estimate_output(const Scene& scene);

/// Free bytes for an unprivileged user on the filesystem that holds `dir` (or its nearest existing parent):
/// statvfs f_bavail × f_frsize. The environment variable MILLSOUND_FREE_BYTES, when set to a number, replaces
/// the figure (for tests of the refusal, which must not fill a disk). Negative when it cannot be measured.
double free_bytes(const std::filesystem::path& dir);

/// Throws SceneError when kDiskMargin × `bytes` exceeds free_bytes(dir): "<what> would write about X GB
/// (<parts>) into DIR, whose filesystem has Y GB free (limit: free space / 1.25); <fix>".
void check_free_space(double bytes, const std::string& parts, const std::filesystem::path& dir, const std::string& what,
                      const std::string& fix);

}  // namespace millsound::drum
