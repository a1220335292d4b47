// `millsound synth IMPACTS.csv [--scene S] [--method m] [--set k=v]... --out DIR`
#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>

#include "commands.hpp"
#include "millsound/drum/api.hpp"

namespace millsound::cli {
namespace {

struct SynthArgs {
  std::string impacts;
  std::string scene;
  std::string method;
  std::vector<std::string> sets;
  std::string out;
  std::optional<double> start_s, end_s;
  bool quiet = false;
};

int synth_command(const SynthArgs& a) {
  auto overrides = parse_overrides(a.sets);
  const bool sensors_given = std::any_of(overrides.begin(), overrides.end(), [](const drum::Override& o) { return o.key.rfind("acoustics.sensors", 0) == 0; });
  if (a.scene.empty() && !sensors_given)  // the built-in defaults: one sensor on the shell at the drum bottom (paper Fig. 4)
    overrides.emplace_back("acoustics.sensors", "[{ name = \"bottom\", theta_rad = -1.5707963267948966, mount = \"shell\" }]",
                           "the default sensor of synth without --scene");
  if (!a.method.empty()) overrides.push_back({"acoustics.method", a.method, "command line '--method " + a.method + "'"});
  const drum::Scene scene = a.scene.empty() ? drum::parse_scene("", "(defaults)", overrides)
                                            : drum::load_scene(a.scene, overrides);
  const acoustics::AcousticsConfig cfg = acoustics_config(scene);
  acoustics::ImpactCsvOptions csv;
  csv.particle_mass_kg = drum::ball_mass(scene);  // as `windows` and `convergence` read a run's impacts.csv
  csv.impact_threshold_mps = scene.impacts.min_normal_velocity_mps;
  acoustics::ImpactList impacts;
  try {
    impacts = acoustics::read_impacts_csv(a.impacts, csv);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());  // a damaged impacts file is bad input (exit 2), not an internal failure
  }
  if (impacts.size() == 0)
    throw UsageError("impacts CSV '" + a.impacts + "' has a header but no rows: no impact to synthesise (a run with impacts.enabled = "
                     "false writes such a file; rerun it with --set impacts.enabled=true)");
  SynthesisWindow window;
  if (a.start_s) window.start_s = *a.start_s;
  if (a.end_s) window.end_s = *a.end_s;
  if (a.start_s && a.end_s && !(*a.end_s > *a.start_s))
    throw UsageError("--end (" + std::to_string(*a.end_s) + " s) must be after --start (" + std::to_string(*a.start_s) + " s)");
  const acoustics::SynthesisSummary summary = synthesise(impacts, scene, a.out, window);
  if (!a.quiet)
    std::printf("%s: %s synthesis of %zu impacts (of %zu rows in %s%s) at %zu sensor(s), %zu samples in %.3f s\n", a.out.c_str(),
                acoustics::to_string(summary.method), summary.impacts, impacts.size(), a.impacts.c_str(),
                scene.acoustics.counted_only ? "; counted impacts only, acoustics.counted_only" : "", cfg.sensors.size(), summary.samples,
                summary.synthesis_s);
  return 0;
}

}  // namespace

void add_synth(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<SynthArgs>(app, action, "synth", "Synthesise the AE signal, spectrum and peaks of an impact list (CSV)", synth_command);
  cmd->add_option("impacts", args->impacts, "Impacts CSV (millsound's impacts.csv or another DEM code's export)")->required()->check(existing_file());
  cmd->add_option("--scene", args->scene, "Scene giving ball size, materials, modes and sensors (default: built-in defaults)");
  cmd->add_option("--method", args->method, "modal | direct | response (overrides acoustics.method)");
  cmd->add_option("--set", args->sets, "Override a scene key: section.key=value; repeatable");
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist or be empty)")->required();
  cmd->add_option("--start", args->start_s,
                  "Signal start time [s] (default: the first impact); a run's window is its summary's record_start_s")
      ->check(finite_number([](double) { return true; }, "a finite time in s"));
  cmd->add_option("--end", args->end_s,
                  "Signal end time [s] (default: the last impact + 0.05 s ring-out); a run's is record_start_s + record_s")
      ->check(finite_number([](double) { return true; }, "a finite time in s"));
  cmd->add_flag("--quiet,-q", args->quiet, "No summary line");
}

}  // namespace millsound::cli
