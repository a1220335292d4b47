#pragma once
// Running a shipped Python script at the edge (the report's, the estimates' and the validation's figures): the
// one shell quoting, the one check that an interpreter runs, the one call with its log and its failure message,
// for the study (report, predict) and the validation alike.
#include <filesystem>
#include <string>
#include <vector>

namespace millsound::drum {

/// s quoted for /bin/sh: inside single quotes, a ' written as '\''.
std::string shell_quote(const std::string& s);

/// Whether `program` runs: a path (with a '/') to an executable regular file, or a name found in $PATH as the
/// shell finds it.
bool program_runs(const std::filesystem::path& program);

/// A script's log: the file's text without its trailing newlines ("" when it cannot be read).
std::string read_log(const std::filesystem::path& log);

/// Runs `python script args...` through /bin/sh (every word quoted), its stdout and stderr into `log`. When it
/// does not exit with 0, throws std::runtime_error "plotting failed (<python> <script>, exit status N): <the
/// log>" followed by `after_failure` (what is kept, e.g. " -- the data files are in ...").
void run_python_script(const std::filesystem::path& python, const std::filesystem::path& script, const std::vector<std::string>& args,
                       const std::filesystem::path& log, const std::string& after_failure = "");

}  // namespace millsound::drum
