// Helpers shared by the subcommands.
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

std::filesystem::path find_script(const std::string& file, const std::string& given, const char* env_var, const char* source_dir) {
  namespace fs = std::filesystem;
  if (!given.empty()) return given;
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

}  // namespace millsound::cli
