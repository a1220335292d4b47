// `millsound validate [--out DIR] [--no-plots] [--python PATH] [--script PATH] [--steps-per-contact N] [--quiet]`: the
// Chung & Ooi (2011) single-contact benchmarks; exit code 3 when a gated check leaves its tolerance.
#include <cstdio>

#include <tbb/global_control.h>

#include "commands.hpp"

#ifndef MILLSOUND_VALIDATION_SOURCE_DIR
#define MILLSOUND_VALIDATION_SOURCE_DIR ""
#endif
#include "millsound/validation/chung_ooi.hpp"

namespace millsound::cli {
namespace {

struct ValidateArgs {
  std::string out = "out/validation";
  std::string script;
  std::string python = "/usr/bin/python3";
  double steps_per_contact = 400.0;
  bool no_plots = false;
  bool quiet = false;
};

int validate_command(const ValidateArgs& a) {
  validation::ValidationOutput out;
  out.dir = a.out;
  out.python = a.python;
  if (!a.no_plots) out.script = find_script("plot_validation.py", a.script, "MILLSOUND_VALIDATION_SCRIPT", MILLSOUND_VALIDATION_SOURCE_DIR);
  validation::ValidationReport report;
  {
    // one contact at a time on one or two balls: a second thread has nothing to do
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    report = validation::run_chung_ooi({.steps_per_contact = a.steps_per_contact});
  }
  validation::write_validation(report, out);
  if (!a.quiet) {
    std::printf("%s", validation::validation_markdown(report).c_str());
    std::printf("\n%zu contacts, %zu checks in %.1f s: %s, %zu known differences reported; %s/validation.md%s\n", report.contacts,
                report.checks.size(), report.wall_s,
                report.passed() ? "all gated checks within tolerance" : (std::to_string(report.failed()) + " gated checks OUTSIDE tolerance").c_str(),
                report.differences(), out.dir.string().c_str(), out.script.empty() ? "" : ", figures test4.png test5.png test6.png test8.png");
  }
  if (!report.passed()) {
    std::fprintf(stderr, "millsound: error: %zu of %zu validation checks are outside their tolerance; see %s/checks.csv (pass = 0)\n",
                 report.failed(), report.checks.size(), out.dir.string().c_str());
    return kExitNumerical;
  }
  return 0;
}

}  // namespace

void add_validate(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<ValidateArgs>(app, action, "validate", "Chung & Ooi (2011) single-contact benchmarks against published and analytic values", validate_command);
  cmd->add_option("--out,-o", args->out, "Output directory (must not exist or be empty); default out/validation");
  cmd->add_option("--steps-per-contact", args->steps_per_contact, "Time resolution of each contact (default 400; the stiff plane's Rayleigh bound may refine it)")
      ->check(number_between(10.0, 1e6));
  cmd->add_flag("--no-plots", args->no_plots, "Write the tables but no figures (no Python needed)");
  cmd->add_option("--python", args->python, "Python 3 with matplotlib for the figures (default Debian's /usr/bin/python3 with python3-matplotlib)");
  cmd->add_option("--script", args->script, "Plotting script (default: <prefix>/share/millsound/report/plot_validation.py, else the source tree's drum/report/)");
  cmd->add_flag("--quiet,-q", args->quiet, "No table and no summary line on stdout");
}

}  // namespace millsound::cli
