// Running a shipped Python script (script.hpp).
#include "millsound/drum/script.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace millsound::drum {

namespace fs = std::filesystem;

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

bool program_runs(const fs::path& program) {
  const auto runs = [](const fs::path& p) {
    std::error_code ec;
    return fs::is_regular_file(p, ec) && ::access(p.c_str(), X_OK) == 0;
  };
  if (program.string().find('/') != std::string::npos) return runs(program);
  const char* path = std::getenv("PATH");
  std::stringstream dirs(path ? path : "");
  std::string d;
  while (std::getline(dirs, d, ':'))
    if (runs(fs::path(d.empty() ? "." : d) / program)) return true;
  return false;
}

std::string read_log(const fs::path& log) {
  std::ifstream in(log);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  while (!text.empty() && text.back() == '\n') text.pop_back();
  return text;
}

void run_python_script(const fs::path& python, const fs::path& script, const std::vector<std::string>& args, const fs::path& log,
                       const std::string& after_failure) {
  // appended word by word, not " " + ...: g++ 12 flags that with a false -Wrestrict at -O3
  std::string cmd = shell_quote(python.string());
  cmd.append(" ").append(shell_quote(script.string()));
  for (const std::string& a : args) cmd.append(" ").append(shell_quote(a));
  cmd.append(" > ").append(shell_quote(log.string())).append(" 2>&1");
  const int status = std::system(cmd.c_str());
  if (status != 0)
    throw std::runtime_error("plotting failed (" + python.string() + " " + script.string() + ", exit status " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) + "): " + read_log(log) + after_failure);
}

}  // namespace millsound::drum
