// millsound command-line tool: a small dispatcher; each subcommand is in its own cmd_<name>.cpp.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <sstream>

#include "commands.hpp"
#include "millsound/drum/api.hpp"
#include "millsound/drum/suggest.hpp"
#include "millsound/drum/version.hpp"

namespace {
// The subcommands, in help order. To add one: write cmd_<name>.cpp with add_<name>() and add a row here.
constexpr millsound::cli::Register kCommands[] = {
    millsound::cli::add_run,
    millsound::cli::add_synth,
    millsound::cli::add_calibrate,
    millsound::cli::add_keys,
    millsound::cli::add_sweep,
    millsound::cli::add_report,
    millsound::cli::add_windows,
    millsound::cli::add_predict,
    millsound::cli::add_convergence,
    millsound::cli::add_bed,
    millsound::cli::add_validate,
};

int error(const std::string& what, int code) {
  std::fprintf(stderr, "millsound: error: %s\n", what.c_str());
  return code;
}
}  // namespace

int main(int argc, char** argv) {
  using namespace millsound;
  CLI::App app{"millsound: DEM of a rotating grinding drum, its particle–wall impacts and their acoustic emission"};
  app.set_version_flag("--version", std::string("millsound ") + drum::version());
  app.require_subcommand(1);
  app.option_defaults()->always_capture_default();  // every --help shows the defaults
  cli::Action action;
  for (auto reg : kCommands) reg(app, action);
  std::vector<std::string> names;
  for (const CLI::App* sub : app.get_subcommands({})) names.push_back(sub->get_name());
  std::string list;
  for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
  if (argc == 1) return error("no command given; commands: " + list + " (see millsound --help)", cli::kExitInput);
  if (argv[1][0] != '-') {  // the first word names the command: an unknown one is named, with the closest
    if (std::find(names.begin(), names.end(), argv[1]) == names.end())
      return error("unknown command '" + std::string(argv[1]) + "'" + drum::did_you_mean(argv[1], names) + "; commands: " + list +
                       " (see millsound --help)",
                   cli::kExitInput);
  } else if (std::string(argv[1]) != "--help" && std::string(argv[1]) != "-h" && std::string(argv[1]) != "--version") {
    return error("'" + std::string(argv[1]) + "' before the command: options follow it, e.g. millsound run --threads 2 (commands: " + list + ")",
                 cli::kExitInput);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ExtrasError& e) {
    // an unknown option of the chosen command: named as typed, with the closest of that command's options
    const CLI::App* cmd = nullptr;
    for (const CLI::App* sub : app.get_subcommands({}))
      if (sub->get_name() == argv[1]) cmd = sub;
    std::vector<std::string> options;
    if (cmd)
      for (const CLI::Option* o : cmd->get_options())
        for (const auto& n : o->get_lnames()) options.push_back("--" + n);
    for (int i = 2; i < argc; ++i) {
      const std::string word = argv[i];
      if (word.rfind("--", 0) != 0 || std::find(options.begin(), options.end(), word.substr(0, word.find('='))) != options.end()) continue;
      std::string all;
      for (const auto& o : options) all += (all.empty() ? "" : ", ") + o;
      return error(std::string(argv[1]) + ": unknown option '" + word + "'" + drum::did_you_mean(word, options) + "; options: " + all +
                       " (see millsound " + argv[1] + " --help)",
                   cli::kExitInput);
    }
    // a word the command takes no place for (a second scene, an argument to `keys`): named as typed, with the usage
    std::string usage;
    if (cmd) {
      for (const CLI::Option* o : cmd->get_options())
        if (o->get_positional()) usage += " " + o->get_name();
    }
    std::string extra;  // CLI11 lists them after "not expected: ", separated by spaces
    const std::string what = e.what();
    const std::size_t at = what.find("expected: ");
    if (at != std::string::npos) {
      std::istringstream words(what.substr(at + 10));
      for (std::string w; words >> w;) extra += (extra.empty() ? "'" : ", '") + w + "'";
    }
    if (!extra.empty())
      return error(std::string(argv[1]) + ": unexpected argument " + extra + ": `millsound " + argv[1] + "` takes " +
                       (usage.empty() ? std::string("no arguments besides its options") : "the arguments" + usage + " and its options") +
                       " (see millsound " + argv[1] + " --help)",
                   cli::kExitInput);
    return error(std::string(e.what()) + " (see millsound " + std::string(argv[1]) + " --help)", cli::kExitInput);
  } catch (const CLI::ParseError& e) {
    return error(std::string(e.what()) + " (see millsound --help)", cli::kExitInput);
  }
  try {
    return action ? action() : 0;
  } catch (const Interrupted& e) {
    return error(e.what(), cli::kExitInterrupted);
  } catch (const drum::FillStopped& e) {
    return error(e.what(), cli::kExitInterrupted);
  } catch (const NumericalFailure& e) {
    return error(e.what(), cli::kExitNumerical);
  } catch (const drum::SceneError& e) {
    return error(e.what(), cli::kExitInput);
  } catch (const cli::UsageError& e) {
    return error(e.what(), cli::kExitInput);
  } catch (const std::invalid_argument& e) {
    return error(e.what(), cli::kExitInput);
  } catch (const std::exception& e) {
    return error(e.what(), 1);
  }
}
