#pragma once
// `millsound report`: merges a sweep's finished conditions (any shards) into the figure data (paper Figs. 2-5
// and the power draw), report.json, report.md and eq6_fit.json, and draws the figures with plot_report.py.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "millsound/study/estimators.hpp"

namespace millsound::study {

/// Pixel size of every PNG figure the report makes.
inline constexpr std::uint32_t kFigureWidthPx = 960;
inline constexpr std::uint32_t kFigureHeightPx = 720;

struct PngSize {
  std::uint32_t width = 0, height = 0;
};
/// Width and height from a PNG's IHDR chunk; nullopt when the file is missing or not a PNG.
std::optional<PngSize> png_size(const std::filesystem::path& file);

struct ReportOptions {
  std::filesystem::path python = "/usr/bin/python3";  ///< Debian's interpreter (python3-matplotlib, python3-numpy)
  std::filesystem::path script;        ///< plot_report.py (installed in <prefix>/share/millsound/report/); empty = no figures
  bool intercept = false;              ///< also fit E80 = sum w_i P_i + c
  std::optional<std::size_t> sensor;   ///< overrides the sweep file's [report] sensor
  std::vector<std::size_t> peaks;      ///< overrides the sweep file's [report] peaks when non-empty
  std::string featured;                ///< overrides the sweep file's [report] featured when non-empty
  std::string estimator = kDefaultEstimator;  ///< the estimators written into eq6_fit.json: `auto` (each target's held-out
                                              ///< winner) or one name for every target (estimators.hpp; eq6 = the paper's)
};

struct ReportResult {
  std::size_t conditions = 0;                   ///< finished conditions merged
  std::vector<std::string> missing;             ///< conditions of sweep.json without a result
  std::vector<std::string> failed;              ///< conditions with a DIR/<name>.error.txt
  std::filesystem::path markdown, json;
  std::vector<std::filesystem::path> figures;   ///< PNG files, each checked for size
  std::vector<std::string> warnings;
};

/// Merges every finished condition under dir (any shards), writes dir/report/data/*.csv (the numbers each
/// figure shows), dir/report.json (table + fits + the estimator comparison), dir/eq6_fit.json (primary Eq. 6 fit
/// and the chosen estimator for `predict`),
/// dir/report.md, and runs the plotting script; checks every PNG it lists exists at kFigureWidthPx x
/// kFigureHeightPx. Throws when no condition has finished, when options.script is set but options.python
/// is not an executable, std::invalid_argument when options.estimator is unknown or cannot be fitted to this
/// sweep (all before anything is written), or when the plotting fails (data files stay).
ReportResult write_report(const std::filesystem::path& dir, const ReportOptions& options);

}  // namespace millsound::study
