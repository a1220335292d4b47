// `millsound sweep SWEEP.toml --out DIR [--shard i/n] [--jobs J] [--threads N] [--protocol independent|chain] [--quiet]`
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <csignal>
#include <cstdio>
#include <map>
#include <optional>
#include <string>

#include "commands.hpp"
#include "millsound/study/sweep.hpp"

namespace millsound::cli {
namespace {

/// First signal: the running conditions checkpoint (exit 4); a second one stops at once, nothing written.
constexpr char kSecondSignal[] = "\nmillsound: second signal: stopped at once (the running conditions are not checkpointed)\n";

struct SweepArgs {
  std::string file;
  std::string out;
  std::string shard = "1/1";
  int jobs = 1;
  int threads = 0;
  std::string protocol;  // "" = the sweep file's
  bool quiet = false;
};

int sweep_command(const SweepArgs& a) {
  const std::string file = std::filesystem::exists(a.file) ? a.file : shipped_scene("sweeps/" + a.file);
  study::Sweep sweep;
  study::SweepOptions opt;
  try {
    std::optional<study::Protocol> protocol;  // --protocol: the conditions are checked as they will run
    if (a.protocol == "chain") protocol = study::Protocol::chain;
    else if (a.protocol == "independent") protocol = study::Protocol::independent;
    sweep = study::load_sweep(file, [](const std::string& name) { return std::filesystem::path(shipped_scene(name)); }, protocol);
    opt.shard = study::parse_shard(a.shard);
  } catch (const study::SweepError& e) {
    throw UsageError(e.what());
  }
  opt.out_dir = a.out.empty() ? std::filesystem::path("out") / ("sweep_" + sweep.name) : std::filesystem::path(a.out);
  opt.jobs = a.jobs;
  opt.threads = a.threads;
  opt.stop = &stop_flag();
  const bool quiet = a.quiet;
  opt.on_event = [quiet](const study::SweepEvent& e) {
    using K = study::SweepEvent::Kind;
    if (quiet && e.kind != K::failed) return;
    const char* name = e.condition->name.c_str();
    switch (e.kind) {
      case K::skipped: std::fprintf(stderr, "[%zu/%zu] %s: already finished, skipped\n", e.done, e.total, name); break;
      case K::started: std::fprintf(stderr, "[%zu/%zu] %s: running (sweep %.0f s so far)\n", e.done, e.total, name, e.wall_s); break;
      case K::finished:
        std::fprintf(stderr, "[%zu/%zu] %s: done in %.1f s: %lld impacts, E80 %.4g J, power %.4g W\n", e.done, e.total, name,
                     e.wall_s, static_cast<long long>(e.summary->statistics.impacts), e.summary->statistics.e80_J, e.summary->power_W);
        break;
      case K::failed: std::fprintf(stderr, "[%zu/%zu] %s: FAILED: %s\n", e.done, e.total, name, e.message.c_str()); break;
      case K::interrupted: std::fprintf(stderr, "[%zu/%zu] %s: interrupted, checkpointed (rerun the sweep to continue)\n", e.done, e.total, name); break;
    }
    std::fflush(stderr);
  };
  if (!quiet)  // a line per condition and phase, and every 30 s, so a log file or batch job shows the sweep moving
    opt.on_progress = [](const study::Condition& c, const Progress& p) {
      static std::map<std::string, std::pair<std::optional<RunPhase>, double>> last;  // condition -> (phase, wall_s)
      auto& [phase, wall] = last[c.name];
      if (p.phase == phase && p.wall_s - wall < 30.0) return;
      phase = p.phase, wall = p.wall_s;
      std::fprintf(stderr, "  %s: %-6s t = %.3f of %s%.3f s simulated, %.3g particle-steps/s\n", c.name.c_str(), to_string(p.phase),
                   p.simulated_s, p.phase == RunPhase::fill ? "at most " : "", p.target_s, p.particle_steps_per_s);
      std::fflush(stderr);
    };
  install_stop_signals(kSecondSignal);
  study::SweepResult r;
  try {
    r = study::run_sweep(sweep, opt);
  } catch (const study::SweepError& e) {  // the output directory refused (another sweep's results in it): bad input
    throw UsageError(e.what());
  }
  if (!a.quiet)
    std::printf("%s: shard %zu/%zu: %zu of %zu conditions assigned, %zu run, %zu already finished, %zu failed, %zu interrupted, %.1f s\n",
                opt.out_dir.string().c_str(), opt.shard.index, opt.shard.count, r.assigned, r.total, r.ran, r.skipped,
                r.failed.size(), r.interrupted, r.wall_s);
  if (!r.failed.empty()) {
    std::string names;
    for (const auto& f : r.failed) names += (names.empty() ? "" : ", ") + f.name;
    std::fprintf(stderr, "millsound: error: %zu condition(s) failed: %s (details in %s/<name>.error.txt)\n", r.failed.size(),
                 names.c_str(), opt.out_dir.string().c_str());
    const bool numerical = std::all_of(r.failed.begin(), r.failed.end(), [](const study::FailedCondition& f) { return f.numerical; });
    return numerical ? kExitNumerical : 1;
  }
  if (r.interrupted > 0 || stop_flag().load()) {
    std::fprintf(stderr, "millsound: sweep interrupted; run the same command again to continue\n");
    return kExitInterrupted;
  }
  return 0;
}

}  // namespace

void add_sweep(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<SweepArgs>(app, action, "sweep", "Run a grid of conditions (paper: FL x rpm) into DIR/<condition>/, resumable and shardable", sweep_command);
  cmd->add_option("sweep", args->file, "Sweep file (TOML), or a shipped sweep name (paper, paper_replicates, paper_table2_damping, paper_mixture, tiny, tiny_replicates, tiny_chain)")->required();
  cmd->add_option("--out,-o", args->out, "Output directory (default out/sweep_<name>); finished conditions in it are skipped");
  cmd->add_option("--shard", args->shard, "Run only shard i of n (round-robin over the conditions; whole chains under the chain protocol), e.g. --shard $SLURM_ARRAY_TASK_ID/4");
  cmd->add_option("--jobs,-J", args->jobs, "Conditions run concurrently (threads are split between them)")->check(whole_number_at_least(1));
  cmd->add_option("--threads,-j", args->threads, "Total TBB worker threads (default: all cores)")->check(whole_number_at_least(0));
  cmd->add_option("--protocol", args->protocol,
                  "How the conditions start, overriding the sweep file's `protocol`: independent (each from its own bed at rest, "
                  "the [set] time.* keys: the paper's fixed 4 s) or chain (each from the previous speed's final state, [chain])")
      ->check(CLI::IsMember({"independent", "chain"}));
  cmd->add_flag("--quiet,-q", args->quiet, "Print only failures");
}

}  // namespace millsound::cli
