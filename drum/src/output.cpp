// Atomic output directories and files.
#include "millsound/drum/output.hpp"

#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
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

std::vector<fs::path> remove_stale_staging(const fs::path& target) {
  std::vector<fs::path> removed;
  std::error_code ec;
  const fs::path abs = fs::absolute(target, ec).lexically_normal();
  const fs::path parent = abs.filename().empty() ? abs.parent_path().parent_path() : abs.parent_path();
  const std::string name = abs.filename().empty() ? abs.parent_path().filename().string() : abs.filename().string();
  {  // not .old-: a crash inside commit() can leave the previous results only there
    const std::string prefix = "." + name + ".partial-";
    for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string entry = it->path().filename().string();
      if (entry.rfind(prefix, 0) != 0) continue;
      // .<name><tag><pid>-<n>: only a process that no longer exists gives up its directory
      const std::string rest = entry.substr(prefix.size());
      const std::size_t dash = rest.find('-');
      if (dash == 0 || dash == std::string::npos || rest.find_first_not_of("0123456789-") != std::string::npos) continue;
      const long pid = std::stol(rest.substr(0, dash));
      if (pid <= 0 || pid == ::getpid() || ::kill(static_cast<pid_t>(pid), 0) == 0 || errno != ESRCH) continue;
      std::error_code rm;
      fs::remove_all(it->path(), rm);
      if (!rm) removed.push_back(it->path());
    }
  }
  return removed;
}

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
  stale_removed_ = remove_stale_staging(target_);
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
