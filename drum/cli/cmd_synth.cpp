// `millsound synth IMPACTS.csv [--scene S] [--method m] [--set k=v]... --out DIR`
#include <cstdio>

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
  bool quiet = false;
};

int synth_command(const SynthArgs& a) {
  auto overrides = parse_overrides(a.sets);
  if (!a.method.empty()) overrides.push_back({"acoustics.method", a.method});
  const drum::Scene scene = a.scene.empty() ? drum::parse_scene("", "(defaults)", overrides)
                                            : drum::load_scene(a.scene, overrides);
  const acoustics::AcousticsConfig cfg = acoustics_config(scene);
  acoustics::ImpactCsvOptions csv;
  csv.particle_mass_kg = cfg.body.density_kg_m3 * 4.0 / 3.0 * 3.14159265358979323846 * std::pow(cfg.body.radius_m, 3);
  csv.impact_threshold_mps = scene.impacts.min_normal_velocity_mps;
  acoustics::ImpactList impacts;
  try {
    impacts = acoustics::read_impacts_csv(a.impacts, csv);
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());  // a damaged impacts file is bad input (exit 2), not an internal failure
  }
  const nlohmann::json summary = synthesise(impacts, scene, a.out);
  if (!a.quiet)
    std::printf("%s: %s synthesis of %zu impacts at %zu sensor(s), %lld samples in %.3f s\n", a.out.c_str(),
                summary.value("method", std::string("?")).c_str(), impacts.size(), cfg.sensors.size(),
                summary.value("samples", 0LL), summary.value("synthesis_s", 0.0));
  return 0;
}

}  // namespace

void add_synth(CLI::App& app, Action& action) {
  auto args = std::make_shared<SynthArgs>();
  auto* cmd = app.add_subcommand("synth", "Synthesise the AE signal, spectrum and peaks of an impact list (CSV)");
  cmd->add_option("impacts", args->impacts, "Impacts CSV (millsound's impacts.csv or another DEM code's export)")->required();
  cmd->add_option("--scene", args->scene, "Scene giving ball size, materials, modes and sensors (default: built-in defaults)");
  cmd->add_option("--method", args->method, "modal | direct | response (overrides acoustics.method)");
  cmd->add_option("--set", args->sets, "Override a scene key: section.key=value; repeatable");
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist or be empty)")->required();
  cmd->add_flag("--quiet,-q", args->quiet, "No summary line");
  cmd->callback([&action, args] { action = [args] { return synth_command(*args); }; });
}

}  // namespace millsound::cli
