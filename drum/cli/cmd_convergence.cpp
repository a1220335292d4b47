// `millsound convergence [SCENE] --out DIR [--set k=v]... [--threads N] [--quick]`: error against run time.
#include <cstdio>

#include "commands.hpp"
#include "millsound/study/convergence.hpp"

namespace millsound::cli {
namespace {

struct ConvergenceArgs {
  std::string scene;
  std::string out;
  std::vector<std::string> sets;
  int threads = 1;
  bool quick = false;
  bool quiet = false;
};

int convergence_command(const ConvergenceArgs& a) {
  const std::string file = a.scene.empty() ? shipped_scene("convergence/small_drum") : a.scene;
  const drum::Scene scene = drum::load_scene(file, parse_overrides(a.sets));
  study::ConvergenceOptions o;
  o.out_dir = a.out.empty() ? std::filesystem::path("out") / (scene.name + "_convergence") : std::filesystem::path(a.out);
  o.threads = a.threads;
  o.quiet = a.quiet;
  if (a.quick) {  // a smoke run: three points per knob
    o.hertz_dt_fractions = {0.05, 0.2, 0.5};
    o.drum_dt_fractions = {0.1, 0.2};
    o.skin_factors = {0.5, 1.0};
    o.direct_windows_s = {0.01, 0.05};
    o.welch_segments = {1, 7};
  }
  const study::ConvergenceResult result = study::run_convergence(scene, o);
  if (!a.quiet)
    std::printf("%s: %zu rows (convergence.csv, convergence.md, convergence.svg)\n", o.out_dir.string().c_str(), result.rows.size());
  return 0;
}

}  // namespace

void add_convergence(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<ConvergenceArgs>(app, action, "convergence", "Error against run time: vary dt, skin, AE window and FFT length; write table + plot", convergence_command);
  cmd->add_option("scene", args->scene, "Drum scene (TOML); default: the shipped convergence/small_drum.toml");
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist or be empty); default out/<scene>_convergence");
  cmd->add_option("--set", args->sets, "Override a scene key: section.key=value; repeatable");
  cmd->add_option("--threads,-j", args->threads, "TBB worker threads per run (default 1, so wall times compare)")->check(whole_number_at_least(0));
  cmd->add_flag("--quick", args->quick, "Two or three values per knob (smoke test)");
  cmd->add_flag("--quiet,-q", args->quiet, "No progress lines and no summary line");
}

}  // namespace millsound::cli
