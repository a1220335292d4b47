#pragma once
// Atomic output: write to a temporary file in the target's directory, then rename over the target, so a
// crash or an exception never leaves a half-written file behind.
#include <filesystem>
#include <functional>
#include <string_view>
#include <vector>

namespace millsound::acoustics {

/// Calls write(temp_path), then renames temp_path to target; on any exception the temp file is removed and
/// the exception propagates (target untouched).
void write_file_atomically(const std::filesystem::path& target,
                           const std::function<void(const std::filesystem::path& temp)>& write);

/// Writes `text` to target atomically.
void write_text_atomically(const std::filesystem::path& target, std::string_view text);

/// Several outputs made visible together: stage() returns a temp path per target, commit() renames them
/// all; destroying an uncommitted set removes its temp files.
class StagedFiles {
 public:
  StagedFiles() = default;
  StagedFiles(const StagedFiles&) = delete;
  StagedFiles& operator=(const StagedFiles&) = delete;
  ~StagedFiles();
  /// A fresh temp path in target's directory; the file written there becomes `target` on commit().
  std::filesystem::path stage(const std::filesystem::path& target);
  /// Renames every staged file onto its target.
  void commit();

 private:
  std::vector<std::pair<std::filesystem::path, std::filesystem::path>> staged_;  // (temp, target)
};

}  // namespace millsound::acoustics
