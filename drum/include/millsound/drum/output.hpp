#pragma once
// Atomic output directories: results are written into a hidden sibling staging directory and renamed onto
// the target only when complete, so a failed or interrupted command never leaves a half-written result.
#include <filesystem>
#include <string_view>
#include <vector>

namespace millsound::drum {

/// A staging directory `<parent>/.<name>.partial-<pid>-<n>` that becomes `target` on commit().
class StagedDirectory {
 public:
  /// Checks that target does not exist or is an empty directory (allow_existing: any content is replaced
  /// on commit), that its parent can be created, and creates the staging directory.
  explicit StagedDirectory(std::filesystem::path target, bool allow_existing = false);
  StagedDirectory(const StagedDirectory&) = delete;
  StagedDirectory& operator=(const StagedDirectory&) = delete;
  /// Removes the staging directory unless committed.
  ~StagedDirectory();
  const std::filesystem::path& path() const { return staging_; }
  const std::filesystem::path& target() const { return target_; }
  /// Renames the staging directory onto the target (replacing an existing target).
  void commit();
  /// Staging directories of the same target left by processes that no longer exist (a SIGKILLed run, a second
  /// Ctrl-C), removed by the constructor (remove_stale_staging).
  const std::vector<std::filesystem::path>& stale_removed() const { return stale_removed_; }

 private:
  std::filesystem::path target_, staging_;
  bool committed_ = false;
  std::vector<std::filesystem::path> stale_removed_;
};

/// Removes the staging directories `.<name>.partial-<pid>-<n>` beside `target` whose process <pid> no longer exists
/// (a live or reused pid keeps its directory); returns what it removed.
std::vector<std::filesystem::path> remove_stale_staging(const std::filesystem::path& target);

/// Writes text to a file atomically (temp file in the same directory + rename).
void write_text_file(const std::filesystem::path& file, std::string_view text);

}  // namespace millsound::drum
