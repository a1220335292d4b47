#pragma once
// Subcommand registry of the `millsound` tool. Each subcommand lives in its own cmd_<name>.cpp and exposes one
// `add_<name>(CLI::App&, Action&)`; main.cpp lists them in one table (adding a command = one line there).
#include <atomic>
#include <filesystem>
#include <functional>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>

#include "millsound/drum/scene.hpp"

namespace millsound::cli {

/// What a chosen subcommand does once the command line is parsed; returns the exit code.
using Action = std::function<int()>;

/// Registers a subcommand on the app; stores its action in `action` (run only when it was selected).
using Register = void (*)(CLI::App& app, Action& action);

/// A registered subcommand: its CLI11 app (add the options there) and the arguments they fill.
template <class Args>
struct Subcommand {
  CLI::App* cmd;
  std::shared_ptr<Args> args;
};

/// Registers subcommand `name` whose action, once it is chosen, is command(args): the start of every add_<name>.
template <class Args, class Command>
Subcommand<Args> add_subcommand(CLI::App& app, Action& action, const std::string& name, const std::string& help, Command command) {
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(name, help);
  cmd->callback([&action, args, command] { action = [args, command] { return command(*args); }; });
  return {cmd, args};
}

/// Bad command-line usage or input (exit code 2).
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Exit codes: 0 ok, 1 unexpected failure, 2 usage / bad input, 3 numerical failure, 4 interrupted (resumable).
inline constexpr int kExitInput = 2;
inline constexpr int kExitNumerical = 3;
inline constexpr int kExitInterrupted = 4;

/// Option checks whose errors give the allowed values in words ("a whole number >= 1, got -1"), not CLI11's raw
/// numeric ranges: a whole number >= min; a number in [lo, hi]; an existing file, path or directory.
CLI::Validator whole_number_at_least(long long min);
CLI::Validator number_between(double lo, double hi);
/// A finite number for which `ok` holds, described in `words` ("a time >= 0 s"): NaN, inf and "1e999" are refused.
CLI::Validator finite_number(bool (*ok)(double), const std::string& words);
CLI::Validator existing_file();
CLI::Validator existing_path();
CLI::Validator existing_directory();
/// A file to write: not a directory, in a directory that exists.
CLI::Validator output_file();

/// The stop flag of a long command (RunOptions::stop, SweepOptions::stop): set by the first SIGINT/SIGTERM once
/// install_stop_signals ran, so the command checkpoints and exits 4.
std::atomic<bool>& stop_flag();
/// SIGINT/SIGTERM handlers: the first sets stop_flag(); a second writes `second_signal_message` (a string that
/// lives as long as the program) to stderr and exits 4 at once.
void install_stop_signals(const char* second_signal_message);

/// Parses each `--set k=v` text into overrides (throws SceneError on a malformed one).
std::vector<drum::Override> parse_overrides(const std::vector<std::string>& sets);

/// A shipped plotting script (e.g. "plot_report.py"): `given` (--script), $env_var, the install next to this
/// executable (<prefix>/bin/millsound -> <prefix>/share/millsound/report/<file>), else `source_dir` of the source
/// tree this binary was built from (the build-tree binary). Throws UsageError listing where it looked.
std::filesystem::path find_script(const std::string& file, const std::string& given, const char* env_var, const char* source_dir);

/// --python PATH of a command that draws figures (report, predict --out): throws UsageError unless it names an
/// executable file.
void check_python(const std::string& python);

/// Default scene path: drum/scenes/<name>.toml next to the source tree, the install share dir, or the binary.
std::string shipped_scene(const std::string& name);

void add_run(CLI::App& app, Action& action);
void add_synth(CLI::App& app, Action& action);
void add_calibrate(CLI::App& app, Action& action);
void add_keys(CLI::App& app, Action& action);
void add_sweep(CLI::App& app, Action& action);
void add_report(CLI::App& app, Action& action);
void add_predict(CLI::App& app, Action& action);
void add_convergence(CLI::App& app, Action& action);
void add_bed(CLI::App& app, Action& action);
void add_validate(CLI::App& app, Action& action);
void add_windows(CLI::App& app, Action& action);

}  // namespace millsound::cli
