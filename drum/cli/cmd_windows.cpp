// `millsound windows RUN_DIR [--window S] [--from S] [--to S] [--no-ring-in] [--out FILE.csv]`
#include <cmath>
#include <cstdio>
#include <optional>
#include <string>

#include "commands.hpp"
#include "millsound/acoustics/atomic_file.hpp"
#include "millsound/study/windows.hpp"

namespace millsound::cli {
namespace {

struct WindowsArgs {
  std::string run_dir;
  std::optional<double> window_s, from_s, to_s;
  bool no_ring_in = false;
  std::string out;
};

void print_spread(const char* name, const study::Spread& s) {
  if (s.n == 0)
    std::printf("  %-18s %12s %12s %10s  0 (no window has a value: no counted impact)\n", name, "-", "-", "-");
  else if (!s.measured())
    std::printf("  %-18s %12.5g %12s %10s  1 (one value: spread unmeasured)\n", name, s.mean, "-", "-");
  else if (std::isfinite(s.cv))
    std::printf("  %-18s %12.5g %12.5g %8.2f %%  %zu\n", name, s.mean, s.sd, 100.0 * s.cv, s.n);
  else
    std::printf("  %-18s %12.5g %12.5g %10s  %zu\n", name, s.mean, s.sd, "-", s.n);
}

int windows_command(const WindowsArgs& a) {
  study::WindowSeries ws;
  try {
    const study::RunRecording run = study::load_recording(a.run_dir);
    study::WindowOptions opt;
    opt.window_s = a.window_s;
    opt.from_s = a.from_s;
    opt.to_s = a.to_s;
    opt.ring_in = !a.no_ring_in;
    ws = study::cut_windows(run, opt);
  } catch (const study::RecordingError& e) {
    throw UsageError(e.what());
  }
  if (!a.out.empty()) acoustics::write_text_atomically(a.out, study::windows_csv(ws));
  std::printf("%s: %zu windows of %.6g s over %.6g-%.6g s of rotation (record %.6g-%.6g s)%s\n", a.run_dir.c_str(), ws.windows.size(),
              ws.window_s, ws.from_s, ws.from_s + static_cast<double>(ws.windows.size()) * ws.window_s, ws.record_from_s, ws.record_to_s,
              ws.ring_in ? "" : ", AE without ring-in");
  if (ws.uncovered_s > 0.0) std::printf("  the last %.6g s of the span are shorter than a window and left out\n", ws.uncovered_s);
  std::printf("  %-18s %12s %12s %10s  %s\n", "quantity", "mean", "sd", "CV", "n");
  print_spread("impacts_per_s", ws.impacts_per_s);
  print_spread("e50_J", ws.e50_J);
  print_spread("e80_J", ws.e80_J);
  print_spread("power_W", ws.power_W);
  print_spread("ke_per_ball_J", ws.ke_per_ball_J);
  for (std::size_t s = 0; s < ws.sensors.size(); ++s)
    for (std::size_t m = 0; m < ws.peaks[s].size(); ++m) {
      const std::string name = ws.sensors[s] + "_P" + std::to_string(m + 1) + "_pa";
      print_spread(name.c_str(), ws.peaks[s][m]);
    }
  if (!a.out.empty()) std::printf("per-window values and the spread rows: %s\n", a.out.c_str());
  return 0;
}

}  // namespace

void add_windows(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<WindowsArgs>(app, action, "windows", "Cut a finished run's recording into windows: E80, impact rate, power, KE, AE peaks per window and their spread", windows_command);
  cmd->add_option("run_dir", args->run_dir, "Output directory of `millsound run` (summary.json, impacts.csv, monitors.csv)")->required();
  cmd->add_option("--window", args->window_s, "Window length [s] (default: the run's time.record_s)")
      ->check(finite_number([](double v) { return v > 0.0; }, "a duration > 0 s"));
  cmd->add_option("--from", args->from_s, "Start of the first window, in rotation time [s] (default: the start of the record)")
      ->check(finite_number([](double) { return true; }, "a finite time in s"));
  cmd->add_option("--to", args->to_s, "End of the span, in rotation time [s] (default: the end of the record)")
      ->check(finite_number([](double) { return true; }, "a finite time in s"));
  cmd->add_flag("--no-ring-in", args->no_ring_in, "Synthesise each window from its own impacts only (default: earlier impacts ring into it)");
  cmd->add_option("--out,-o", args->out, "CSV file: one row per window, then rows mean, sd, cv, n")->check(output_file());
}

}  // namespace millsound::cli
