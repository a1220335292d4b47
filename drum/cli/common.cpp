// Helpers shared by the subcommands.
#include <filesystem>

#include "commands.hpp"

#ifndef MILLSOUND_SCENES_DIR
#define MILLSOUND_SCENES_DIR ""
#endif
#ifndef MILLSOUND_INSTALL_SCENES_DIR
#define MILLSOUND_INSTALL_SCENES_DIR ""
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

}  // namespace millsound::cli
