// `millsound run [SCENE] --out DIR [--set k=v]... [--threads N] [--quiet] [--resume DIR]`
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <iostream>
#include <optional>

#include "commands.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/summary.hpp"

namespace millsound::cli {
namespace {

/// First SIGINT/SIGTERM: checkpoint at the end of the current chunk (exit 4). A second one stops at once: no
/// checkpoint, only the hidden staging directory is left, which the next run into the same directory removes.
constexpr char kSecondSignal[] = "\nmillsound: second signal: stopped at once, nothing written (no checkpoint)\n";

struct RunArgs {
  std::string scene;
  std::string out;
  std::vector<std::string> sets;
  int threads = 0;
  bool quiet = false;
  std::string resume;
};

std::string clock_text(double s) {
  if (!(s >= 0.0) || s > 1e7) return "--:--";
  const long t = static_cast<long>(s + 0.5);
  char buf[32];
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
  else std::snprintf(buf, sizeof buf, "%ld:%02ld", t / 60, t % 60);
  return buf;
}

/// Without a terminal (a log file, nohup, a batch job): one line per phase and every kLogEvery_s of wall time.
constexpr double kLogEvery_s = 10.0;
void log_progress(const Progress& p) {
  static std::optional<RunPhase> phase;
  static double last_wall = -1.0;
  if (p.phase == phase && p.wall_s - last_wall < kLogEvery_s && p.phase != RunPhase::done) return;
  phase = p.phase, last_wall = p.wall_s;
  const double rate = p.wall_s > 0.0 ? p.simulated_s / p.wall_s : 0.0;
  const double eta = rate > 0.0 ? (p.target_s - p.simulated_s) / rate : -1.0;
  std::fprintf(stderr, "millsound: %-6s t = %.3f of %s%.3f s simulated, %.3g particle-steps/s, wall %s, ETA %s\n", to_string(p.phase),
               p.simulated_s, p.phase == RunPhase::fill ? "at most " : "", p.target_s, p.particle_steps_per_s, clock_text(p.wall_s).c_str(),
               p.phase == RunPhase::fill ? "after the fill" : clock_text(eta).c_str());
  std::fflush(stderr);
}

/// One-line progress bar on stderr: the fraction done (of the fill's cap during the fill, of the run after it),
/// phase, simulated time, speed, ETA.
void draw_progress(const Progress& p) {
  const double frac = p.target_s > 0.0 ? std::min(1.0, p.simulated_s / p.target_s) : 0.0;
  constexpr int width = 28;
  const int filled = static_cast<int>(frac * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, '.');
  const double rate = p.wall_s > 0.0 ? p.simulated_s / p.wall_s : 0.0;
  const double eta = rate > 0.0 ? (p.target_s - p.simulated_s) / rate : -1.0;
  std::fprintf(stderr, "\r[%s] %3.0f %% %-6s %7.3f/%.3f s  %.2e particle-steps/s  ETA %s   ", bar.c_str(), 100.0 * frac,
               to_string(p.phase), p.simulated_s, p.target_s, p.particle_steps_per_s, clock_text(eta).c_str());
  std::fflush(stderr);
}

int run_command(const RunArgs& a) {
  RunOptions opt;
  opt.threads = a.threads;
  opt.stop = &stop_flag();
  opt.progress_bar = !a.quiet && ::isatty(STDERR_FILENO);
  if (opt.progress_bar) opt.on_progress = draw_progress;
  else if (!a.quiet) opt.on_progress = log_progress;
  install_stop_signals(kSecondSignal);
  nlohmann::json summary;
  std::optional<drum::Scene> scene;  // a new run's (a resumed run's scene is in its checkpoint)
  try {
    if (!a.resume.empty()) {
      if (!a.scene.empty() || !a.sets.empty())
        throw UsageError("--resume DIR continues the scene stored in DIR's checkpoint; drop the scene argument and --set");
      if (!a.out.empty() && std::filesystem::weakly_canonical(a.out) != std::filesystem::weakly_canonical(a.resume))
        throw UsageError("--resume " + a.resume + " finishes the run in " + a.resume + " itself; drop --out " + a.out +
                         " (copy the directory first to keep the checkpoint)");
      opt.out_dir = a.resume;
      summary = resume(opt);
    } else {
      const std::string file = a.scene.empty() ? shipped_scene("quick") : a.scene;
      scene = drum::load_scene(file, parse_overrides(a.sets));
      opt.out_dir = a.out.empty() ? std::filesystem::path("out") / scene->name : std::filesystem::path(a.out);
      summary = run(*scene, opt);
    }
  } catch (...) {
    if (opt.progress_bar) std::fputs("\n", stderr);
    throw;
  }
  if (opt.progress_bar) std::fputs("\n", stderr);
  if (a.quiet) return 0;
  if (drum::summary_kind(summary) == drum::SceneKind::drum) {
    const auto r = summary.get<drum::RunSummary>();
    std::printf("%s: %lld particles, FL %.3f, %.1f rpm, %lld steps (%.3f s simulated) in %.1f s wall, %.3g particle-steps/s\n",
                opt.out_dir.string().c_str(), static_cast<long long>(r.particles), r.fill_level, r.rpm, static_cast<long long>(r.steps),
                r.simulated_s, r.wall_s, r.particle_steps_per_s);
    const drum::ImpactStatistics& st = r.statistics;
    std::printf("impacts %lld counted (of %lld onsets), E80 %.4g J, E50 %.4g J, power %.4g W, Froude %.3g\n",
                static_cast<long long>(st.impacts), static_cast<long long>(st.onsets), st.e80_J, st.e50_J, r.power_W, r.froude);
  } else if (scene) {  // a single-contact scene (plate_impact, sphere_collision): never checkpointed, so a new run's
    const drum::SingleContactResult c = summary.get<drum::SingleContactSummary>().contact;
    std::printf("peak force %.5g N (Hertz %.5g N), contact %.5g s (Hertz %.5g s), restitution %.4f (scene %.4g)\n", c.peak_normal_force_n,
                c.hertz_peak_force_n, c.contact_duration_s, c.hertz_duration_s, c.normal_restitution, scene->particles.material.restitution);
  }
  return 0;
}

}  // namespace

void add_run(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<RunArgs>(app, action, "run", "Run a scene: fill, settle, rotate to steady state, record impacts (and AE)", run_command);
  cmd->add_option("scene", args->scene, "Scene file (TOML); default: the shipped quick.toml");
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist or be empty); default out/<scene name>");
  cmd->add_option("--set", args->sets, "Override a scene key: section.key=value (value parsed as TOML); repeatable");
  cmd->add_option("--threads,-j", args->threads, "TBB worker threads (default: all cores)")->check(whole_number_at_least(0));
  cmd->add_flag("--quiet,-q", args->quiet, "No progress bar and no summary line");
  cmd->add_option("--resume", args->resume, "Continue the interrupted run whose checkpoint is in DIR");
}

}  // namespace millsound::cli
