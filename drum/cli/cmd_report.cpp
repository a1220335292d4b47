// `millsound report DIR [--script PATH] [--python PATH] [--no-plots] [--intercept] [--sensor I] [--peaks 1,2,..]`
#include <algorithm>
#include <cstdio>
#include <limits>
#include <cstdlib>

#include "commands.hpp"
#include "millsound/drum/suggest.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/estimators.hpp"
#include "millsound/study/report.hpp"

#ifndef MILLSOUND_REPORT_SOURCE_DIR
#define MILLSOUND_REPORT_SOURCE_DIR ""
#endif

namespace millsound::cli {
namespace {

struct ReportArgs {
  std::string dir;
  std::string script;
  std::string python = "/usr/bin/python3";
  bool no_plots = false;
  bool intercept = false;
  int sensor = -1;
  std::vector<std::size_t> peaks;
  std::string featured;
  std::string estimator = study::kDefaultEstimator;
};

int report_command(const ReportArgs& a) {
  namespace fs = std::filesystem;
  // what is wrong with the directory or the interpreter is said before any work (exit 2)
  if (fs::exists(fs::path(a.dir) / "summary.json"))
    throw UsageError(a.dir + ": holds one run's summary.json, not a sweep; `millsound report` merges the conditions of a sweep "
                     "(millsound sweep SWEEP.toml --out DIR, then millsound report DIR)");
  std::vector<study::ConditionResult> conds;
  try {
    conds = study::load_conditions(a.dir);
    if (conds.empty())
      throw UsageError(a.dir + ": no finished condition (no <condition>/summary.json with e80_J); run `millsound sweep SWEEP.toml --out " +
                       a.dir + "` first");
  } catch (const UsageError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  // --sensor, --peaks and --featured name what the conditions have
  std::size_t sensors = conds.front().sensors.size();
  for (const auto& c : conds) sensors = std::min(sensors, c.sensors.size());
  if (a.sensor >= 0 && static_cast<std::size_t>(a.sensor) >= sensors) {
    std::string have;
    for (std::size_t s = 0; s < conds.front().sensors.size(); ++s) have += (s ? ", " : "") + std::to_string(s) + " = " + conds.front().sensors[s];
    throw UsageError("--sensor " + std::to_string(a.sensor) + ": the conditions have " +
                     (sensors ? std::to_string(sensors) + " sensor(s) (" + have + "); give an index from 0 to " + std::to_string(sensors - 1)
                              : std::string("no sensors (no AE); leave --sensor out")));
  }
  const std::size_t sensor = a.sensor >= 0 ? static_cast<std::size_t>(a.sensor) : 0;
  if (sensor < sensors) {
    std::size_t peaks = std::numeric_limits<std::size_t>::max();
    for (const auto& c : conds) peaks = std::min(peaks, sensor < c.peaks.size() ? c.peaks[sensor].size() : std::size_t{0});
    for (std::size_t p : a.peaks)
      if (p > peaks)
        throw UsageError("--peaks " + std::to_string(p) + ": sensor " + conds.front().sensors[sensor] + " has peaks P1..P" + std::to_string(peaks) +
                         "; give numbers from 1 to " + std::to_string(peaks));
  }
  if (!a.featured.empty()) {
    std::vector<std::string> names;
    std::string list;
    for (const auto& c : conds) names.push_back(c.name), list += (list.empty() ? "" : ", ") + c.name;
    if (std::find(names.begin(), names.end(), a.featured) == names.end())
      throw UsageError("--featured '" + a.featured + "': no finished condition of that name" + drum::did_you_mean(a.featured, names) +
                       "; conditions: " + list);
  }
  try {
    study::check_estimator_choice(a.estimator);
  } catch (const std::invalid_argument& e) {
    throw UsageError("--estimator: " + std::string(e.what()));
  }
  if (!a.no_plots) check_python(a.python);
  study::ReportOptions opt;
  opt.python = a.python;
  if (!a.no_plots) opt.script = find_script("plot_report.py", a.script, "MILLSOUND_REPORT_SCRIPT", MILLSOUND_REPORT_SOURCE_DIR);
  opt.intercept = a.intercept;
  if (a.sensor >= 0) opt.sensor = static_cast<std::size_t>(a.sensor);
  opt.peaks = a.peaks;
  opt.featured = a.featured;
  opt.estimator = a.estimator;
  study::ReportResult r;
  try {
    r = study::write_report(a.dir, opt);
  } catch (const std::invalid_argument& e) {
    throw UsageError(a.dir + ": " + e.what());
  }
  std::printf("%s: %zu conditions merged (%zu missing, %zu failed), %zu figures; see %s\n", a.dir.c_str(), r.conditions,
              r.missing.size(), r.failed.size(), r.figures.size(), r.markdown.string().c_str());
  if (!opt.script.empty()) std::printf("figures drawn by %s %s\n", opt.python.c_str(), opt.script.c_str());
  for (const auto& w : r.warnings) std::fprintf(stderr, "millsound: warning: %s\n", w.c_str());
  return 0;
}

}  // namespace

void add_report(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<ReportArgs>(app, action, "report", "Merge a sweep's finished conditions (any shards): figures, Eq. 6 fit, report.md", report_command);
  cmd->add_option("dir", args->dir, "Sweep output directory")->required()->check(existing_directory());
  cmd->add_option("--script", args->script, "Plotting script (default: <prefix>/share/millsound/report/plot_report.py, else the source tree's drum/study/report/)");
  cmd->add_option("--python", args->python, "Python 3 interpreter with numpy and matplotlib (default Debian's /usr/bin/python3 with python3-numpy, python3-matplotlib)");
  cmd->add_flag("--no-plots", args->no_plots, "Write the data, tables and fit but no figures");
  cmd->add_flag("--intercept", args->intercept, "Also fit Eq. 6 with an intercept, E80 = sum w_i P_i + c");
  cmd->add_option("--sensor", args->sensor, "Sensor index whose peaks are fitted (default: the sweep file's, else 0)")->check(whole_number_at_least(0));
  cmd->add_option("--peaks", args->peaks, "1-based peaks P_i used by the fit, e.g. --peaks 1,2,3 (default: all)")->delimiter(',')->check(whole_number_at_least(1));
  cmd->add_option("--featured", args->featured, "Condition shown in Figs. 2 and 4 (default: closest to FL 0.5, 45 rpm)");
  cmd->add_option("--estimator", args->estimator,
                  "Estimator written into eq6_fit.json for `millsound predict`: auto (the default) takes for each target the one of least "
                  "mean held-out nRMSE, a name puts that one on every target (the report compares them all): auto, " +
                      study::estimator_names());
}

}  // namespace millsound::cli
