// Atomic output directories and files.
#include "millsound/drum/output.hpp"

#include <unistd.h>

#include <atomic>
#include <fstream>
#include <stdexcept>
#include <system_error>

namespace millsound::drum {
namespace fs = std::filesystem;

namespace {
std::atomic<unsigned> g_counter{0};
std::string unique_suffix() { return std::to_string(::getpid()) + "-" + std::to_string(g_counter++); }
// ".<name><tag><pid>-<n>": a hidden sibling of `target`, unique within this process. Built with append
// rather than `"." + string&&`, which g++ 12 flags with a false -Wrestrict at -O2.
std::string hidden_name(const fs::path& target, const char* tag) {
  std::string name = ".";
  name += target.filename().string();
  name += tag;
  name += unique_suffix();
  return name;
}
}  // namespace

StagedDirectory::StagedDirectory(fs::path target, bool allow_existing) : target_(std::move(target)) {
  if (target_.empty()) throw std::invalid_argument("output directory: empty path; pass --out DIR");
  target_ = fs::absolute(target_).lexically_normal();
  if (target_.filename().empty()) target_ = target_.parent_path();
  std::error_code ec;
  if (fs::exists(target_, ec)) {
    if (!fs::is_directory(target_, ec))
      throw std::invalid_argument(target_.string() + ": exists and is not a directory; choose another --out");
    if (!allow_existing && !fs::is_empty(target_, ec))
      throw std::invalid_argument(target_.string() + ": output directory exists and is not empty; choose another --out or remove it");
  }
  fs::create_directories(target_.parent_path(), ec);
  if (ec) throw std::invalid_argument(target_.parent_path().string() + ": cannot create the output's parent directory (" + ec.message() + ")");
  staging_ = target_.parent_path() / hidden_name(target_, ".partial-");
  fs::create_directory(staging_, ec);
  if (ec) throw std::invalid_argument(staging_.string() + ": cannot create the staging directory (" + ec.message() + "); is the output location writable?");
}

StagedDirectory::~StagedDirectory() {
  if (committed_) return;
  std::error_code ec;
  fs::remove_all(staging_, ec);
}

void StagedDirectory::commit() {
  std::error_code ec;
  fs::path old;
  if (fs::exists(target_, ec)) {
    old = target_.parent_path() / hidden_name(target_, ".old-");
    fs::rename(target_, old, ec);
    if (ec) throw std::runtime_error(target_.string() + ": cannot move the old directory aside (" + ec.message() + ")");
  }
  fs::rename(staging_, target_, ec);
  if (ec) {
    if (!old.empty()) fs::rename(old, target_);
    throw std::runtime_error(target_.string() + ": cannot rename the finished results into place (" + ec.message() + ")");
  }
  committed_ = true;
  if (!old.empty()) fs::remove_all(old, ec);
}

void write_text_file(const fs::path& file, std::string_view text) {
  const fs::path tmp = file.parent_path() / hidden_name(file, ".tmp-");
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error(tmp.string() + ": cannot open for writing (is the directory writable?)");
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) {
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error(file.string() + ": write failed (disk full?)");
    }
  }
  std::error_code ec;
  fs::rename(tmp, file, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw std::runtime_error(file.string() + ": cannot rename the temporary file into place");
  }
}

}  // namespace millsound::drum
