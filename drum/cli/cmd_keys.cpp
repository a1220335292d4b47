// `millsound keys`: the scene key reference (drum/SCENE_KEYS.md is its output).
#include <iostream>

#include "commands.hpp"

namespace millsound::cli {

void add_keys(CLI::App& app, Action& action) {
  auto* cmd = app.add_subcommand("keys", "Print the table of every scene key (name, unit, default, meaning) as Markdown");
  cmd->callback([&action] {
    action = [] {
      std::cout << drum::scene_keys_markdown();
      return 0;
    };
  });
}

}  // namespace millsound::cli
