// Helpers shared by the subcommands.
#include <unistd.h>

#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <cstdlib>
#include <filesystem>

#include "commands.hpp"

#ifndef MILLSOUND_SCENES_DIR
#define MILLSOUND_SCENES_DIR ""
#endif
#ifndef MILLSOUND_INSTALL_SCENES_DIR
#define MILLSOUND_INSTALL_SCENES_DIR ""
#endif
#ifndef MILLSOUND_REPORT_FROM_BINDIR
#define MILLSOUND_REPORT_FROM_BINDIR "../share/millsound/report"
#endif

namespace millsound::cli {

CLI::Validator whole_number_at_least(long long min) {
  const std::string words = "a whole number >= " + std::to_string(min);
  return CLI::Validator(
      [min, words](std::string& text) -> std::string {
        long long v = 0;
        std::size_t used = 0;
        try {
          v = std::stoll(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used == 0 || used != text.size() || v < min) return "expected " + words + ", got '" + text + "'";
        return {};
      },
      ">= " + std::to_string(min));
}

namespace {

// The whole text read as one number (std::stod consumed all of it).
bool read_number(const std::string& text, double& v) {
  std::size_t used = 0;
  try {
    v = std::stod(text, &used);
  } catch (const std::exception&) {
    return false;
  }
  return used != 0 && used == text.size();
}

}  // namespace

CLI::Validator number_between(double lo, double hi) {
  char words[96];
  std::snprintf(words, sizeof words, "a number from %g to %g", lo, hi);
  return CLI::Validator(
      [lo, hi, w = std::string(words)](std::string& text) -> std::string {
        double v = 0.0;
        const bool number = read_number(text, v);
        if (!number || !(v >= lo && v <= hi)) return "expected " + w + ", got '" + text + "'";
        return {};
      },
      std::string(words).substr(9));
}

CLI::Validator finite_number(bool (*ok)(double), const std::string& words) {
  return CLI::Validator(
      [ok, words](std::string& text) -> std::string {
        double v = 0.0;
        const bool number = read_number(text, v);
        if (!number || !std::isfinite(v) || !ok(v)) return "expected " + words + ", got '" + text + "'";
        return {};
      },
      "");  // the option's own help text says what it takes
}

namespace {
CLI::Validator path_check(bool (*test)(const std::filesystem::path&, std::error_code&), const char* what) {
  return CLI::Validator(
      [test, what](std::string& text) -> std::string {
        std::error_code ec;
        if (test(text, ec)) return {};
        if (!std::filesystem::exists(text, ec)) return "'" + text + "': no such file or directory (check the path)";
        return "'" + text + "' is not " + what;
      },
      "");
}
}  // namespace

CLI::Validator existing_file() {
  return path_check([](const std::filesystem::path& p, std::error_code& ec) { return std::filesystem::is_regular_file(p, ec); }, "a file");
}
CLI::Validator existing_path() {
  return path_check([](const std::filesystem::path& p, std::error_code& ec) { return std::filesystem::exists(p, ec); }, "there");
}
CLI::Validator existing_directory() {
  return path_check([](const std::filesystem::path& p, std::error_code& ec) { return std::filesystem::is_directory(p, ec); }, "a directory");
}

CLI::Validator output_file() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        namespace fs = std::filesystem;
        std::error_code ec;
        if (fs::is_directory(text, ec)) return "'" + text + "' is a directory; give a file name inside it";
        const fs::path parent = fs::path(text).parent_path().empty() ? fs::path(".") : fs::path(text).parent_path();
        if (!fs::is_directory(parent, ec))
          return "'" + text + "': the directory '" + parent.string() + "' does not exist (create it first, e.g. mkdir -p " + parent.string() + ")";
        return {};
      },
      "");
}

std::vector<drum::Override> parse_overrides(const std::vector<std::string>& sets) {
  std::vector<drum::Override> out;
  for (const auto& s : sets) out.push_back(drum::parse_override(s));
  return out;
}

std::string shipped_scene(const std::string& name) {
  namespace fs = std::filesystem;
  for (const char* dir : {MILLSOUND_SCENES_DIR, MILLSOUND_INSTALL_SCENES_DIR}) {
    if (!*dir) continue;
    const fs::path p = fs::path(dir) / (name + ".toml");
    if (fs::exists(p)) return p.string();
  }
  throw UsageError("cannot find the shipped scene '" + name + ".toml' (looked in " MILLSOUND_SCENES_DIR " and " +
                   std::string(MILLSOUND_INSTALL_SCENES_DIR) + "); pass a scene file explicitly");
}

void check_python(const std::string& python) {
  if (::access(python.c_str(), X_OK) != 0)
    throw UsageError("--python " + python + ": not an executable (install python3-numpy and python3-matplotlib for Debian's "
                     "/usr/bin/python3, pass --python PATH, or use --no-plots)");
}

std::filesystem::path find_script(const std::string& file, const std::string& given, const char* env_var, const char* source_dir) {
  namespace fs = std::filesystem;
  if (!given.empty()) {
    std::error_code ec;
    if (!fs::is_regular_file(given, ec))
      throw UsageError("--script " + given + ": no such file (give the path of " + file + ", leave --script out for the installed one, or use --no-plots)");
    return given;
  }
  if (const char* env = std::getenv(env_var)) return env;
  std::vector<fs::path> tried;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) tried.push_back((exe.parent_path() / MILLSOUND_REPORT_FROM_BINDIR / file).lexically_normal());
  if (*source_dir) tried.push_back(fs::path(source_dir) / file);
  std::string list;
  for (const auto& p : tried) {
    if (fs::is_regular_file(p, ec)) return p;
    list += (list.empty() ? "" : ", ") + p.string();
  }
  throw UsageError("cannot find the plotting script " + file + " (looked in " + list +
                   "; `cmake --install` puts it in <prefix>/share/millsound/report/); pass --script PATH, set " +
                   env_var + ", or use --no-plots");
}

namespace {
std::atomic<bool> g_stop{false};
const char* g_second_signal = "";
std::size_t g_second_signal_bytes = 0;
extern "C" void on_stop_signal(int) {
  if (g_stop.exchange(true)) {  // the second signal: only async-signal-safe calls
    [[maybe_unused]] const auto n = ::write(STDERR_FILENO, g_second_signal, g_second_signal_bytes);
    ::_exit(kExitInterrupted);
  }
}
}  // namespace

std::atomic<bool>& stop_flag() { return g_stop; }

void install_stop_signals(const char* second_signal_message) {
  g_second_signal = second_signal_message;
  g_second_signal_bytes = std::strlen(second_signal_message);
  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
}

}  // namespace millsound::cli
