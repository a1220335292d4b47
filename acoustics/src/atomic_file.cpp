// Atomic output files: temp file in the target's directory + rename (POSIX rename is atomic on one filesystem).
#include "millsound/acoustics/atomic_file.hpp"

#include <atomic>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <system_error>

#include <unistd.h>

namespace millsound::acoustics {
namespace {

namespace fs = std::filesystem;

// Unique per process and call: ".<name>.tmp.<pid>.<counter>" next to the target.
fs::path temp_path_for(const fs::path& target) {
  static std::atomic<unsigned long> counter{0};
  const fs::path dir = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::string name = target.filename().string();  // appended piecewise (g++ 12 -Wrestrict false positive)
  name.insert(name.begin(), '.');
  name.append(".tmp.").append(std::to_string(::getpid())).append(".").append(std::to_string(counter.fetch_add(1)));
  return dir / name;
}

void remove_quietly(const fs::path& path) {
  std::error_code ignored;
  fs::remove(path, ignored);
}

void rename_or_throw(const fs::path& from, const fs::path& to) {
  std::error_code ec;
  fs::rename(from, to, ec);
  if (ec) {
    throw std::runtime_error("cannot move the finished output into place as '" + to.string() + "': " +
                             ec.message() + " (check that the directory is writable)");
  }
}

}  // namespace

void write_file_atomically(const fs::path& target, const std::function<void(const fs::path& temp)>& write) {
  if (target.filename().empty()) throw std::invalid_argument("output path '" + target.string() + "' names no file");
  const fs::path temp = temp_path_for(target);
  try {
    write(temp);
    rename_or_throw(temp, target);
  } catch (...) {
    remove_quietly(temp);
    throw;
  }
}

void write_text_atomically(const fs::path& target, std::string_view text) {
  write_file_atomically(target, [&](const fs::path& temp) {
    std::FILE* file = std::fopen(temp.c_str(), "wb");
    if (file == nullptr) {
      throw std::runtime_error("cannot create '" + temp.string() + "' to write '" + target.string() +
                               "' (check that the directory exists and is writable)");
    }
    const bool wrote = std::fwrite(text.data(), 1, text.size(), file) == text.size();
    const bool closed = std::fclose(file) == 0;
    if (!wrote || !closed) throw std::runtime_error("write error on '" + target.string() + "' (disk full?)");
  });
}

StagedFiles::~StagedFiles() {
  for (const auto& [temp, target] : staged_) remove_quietly(temp);
}

fs::path StagedFiles::stage(const fs::path& target) {
  if (target.filename().empty()) throw std::invalid_argument("output path '" + target.string() + "' names no file");
  staged_.emplace_back(temp_path_for(target), target);
  return staged_.back().first;
}

void StagedFiles::commit() {
  for (const auto& [temp, target] : staged_) rename_or_throw(temp, target);
  staged_.clear();
}

}  // namespace millsound::acoustics
