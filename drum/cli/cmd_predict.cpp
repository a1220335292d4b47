// `millsound predict FIT.json SUMMARY.json|DIR [--json]`: E80 of new conditions from their AE peaks (Eq. 6).
#include <cstdio>
#include <fstream>

#include "commands.hpp"
#include "millsound/drum/summary.hpp"
#include "millsound/study/analysis.hpp"
#include "millsound/study/json_file.hpp"

namespace millsound::cli {
namespace {

struct PredictArgs {
  std::string fit;
  std::string target;
  bool json = false;
};

int predict_command(const PredictArgs& a) {
  namespace fs = std::filesystem;
  study::Eq6Fit fit;
  try {
    fit = study::eq6_from_json(study::read_json_file<UsageError>(a.fit));
  } catch (const std::invalid_argument& e) {
    throw UsageError(a.fit + ": " + e.what());
  }
  // every condition is read and predicted before anything is printed: a summary that is not a drum run's (a
  // plate impact, a damaged file) or lacks the fit's peaks is bad input, named with its file
  std::vector<study::ConditionResult> conds;
  std::vector<double> predicted;
  const fs::path t = a.target;
  try {
    const auto json_of = [](const fs::path& p) {
      nlohmann::json j = study::read_json_file<UsageError>(p);
      if (!j.is_object()) return j;
      drum::SceneKind kind = drum::SceneKind::drum;
      try {
        kind = drum::summary_kind(j);
      } catch (const drum::SummaryError& e) {
        throw UsageError(p.string() + ": " + e.what());
      }
      if (kind != drum::SceneKind::drum)
        throw UsageError(p.string() + ": a \"" + drum::to_string(kind) + "\" run's summary; predict takes a drum run's summary.json (with e80_J and AE peaks)");
      return j;
    };
    if (fs::is_directory(t) && fs::exists(t / "summary.json")) {
      conds.push_back(study::condition_from_summary(json_of(t / "summary.json"), t.filename().string(), t, (t / "summary.json").string()));
    } else if (fs::is_directory(t)) {
      conds = study::load_conditions(t);
      if (conds.empty()) throw UsageError(a.target + ": no finished condition (no summary.json here or in its sub-directories)");
    } else {
      conds.push_back(study::condition_from_summary(json_of(t), t.parent_path().filename().string(), t.parent_path(), t.string()));
    }
    for (const auto& c : conds) predicted.push_back(study::predict_e80(fit, c));
  } catch (const UsageError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw UsageError(e.what());
  }
  nlohmann::json out = nlohmann::json::array();
  if (!a.json) std::printf("%-24s %14s %14s %9s\n", "condition", "E80 pred. (J)", "E80 sim. (J)", "error");
  for (std::size_t i = 0; i < conds.size(); ++i) {
    const auto& c = conds[i];
    const double pred = predicted[i];
    out.push_back({{"name", c.name}, {"e80_predicted_J", pred}, {"e80_J", c.e80_J}});
    if (!a.json)
      std::printf("%-24s %14.6g %14.6g %8.2f%%\n", c.name.c_str(), pred, c.e80_J, c.e80_J != 0.0 ? 100.0 * (pred - c.e80_J) / c.e80_J : 0.0);
  }
  if (a.json) std::printf("%s\n", out.dump(2).c_str());
  return 0;
}

}  // namespace

void add_predict(CLI::App& app, Action& action) {
  auto [cmd, args] = add_subcommand<PredictArgs>(app, action, "predict", "Predict E80 of a condition from its AE peaks with a saved Eq. 6 fit", predict_command);
  cmd->add_option("fit", args->fit, "Fit file (eq6_fit.json written by `millsound report`)")->required()->check(existing_file());
  cmd->add_option("target", args->target, "A run's summary.json, its directory, or a sweep directory")->required()->check(existing_path());
  cmd->add_flag("--json", args->json, "Print the predictions as JSON");
}

}  // namespace millsound::cli
