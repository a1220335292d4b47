#pragma once
// A JSON file read whole, raising the error type of the caller's contract: the study's std::runtime_error
// (exit 1 through the CLI), the CLI's UsageError for a file the user named (exit 2).
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

namespace millsound::study {

/// The JSON document in `file`. Throws Error("<file>: cannot open") or Error("<file>: not valid JSON (<why>)").
template <class Error = std::runtime_error>
nlohmann::json read_json_file(const std::filesystem::path& file) {
  std::ifstream in(file);
  if (!in) throw Error(file.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::parse_error& e) {
    throw Error(file.string() + ": not valid JSON (" + e.what() + ")");
  }
}

}  // namespace millsound::study
