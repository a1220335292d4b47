// The one runner of the shipped Python scripts (script.hpp; the report's, the estimates' and the validation's
// figures): quoting for /bin/sh, the interpreter check, the call with its arguments, its log and its failure.
#include <gtest/gtest.h>

#include "../common/test_util.hpp"

#include <fstream>

#include "millsound/drum/script.hpp"

namespace fs = std::filesystem;
using millsound::testutil::contains;
using millsound::testutil::error_of;
using millsound::testutil::read_file;
using millsound::testutil::ScratchDir;

TEST(Script, ShellQuoteKeepsEveryCharacter) {
  EXPECT_EQ(millsound::drum::shell_quote("a b"), "'a b'");
  EXPECT_EQ(millsound::drum::shell_quote("it's $HOME"), "'it'\\''s $HOME'");
}

TEST(Script, ProgramRunsIsAnExecutableFileOrOneInPath) {
  const ScratchDir dir("script_runs");
  EXPECT_TRUE(millsound::drum::program_runs("sh"));        // found in $PATH
  EXPECT_TRUE(millsound::drum::program_runs("/bin/sh"));
  EXPECT_FALSE(millsound::drum::program_runs(dir.path()));  // a directory is no program
  EXPECT_FALSE(millsound::drum::program_runs(dir / "none"));
  EXPECT_FALSE(millsound::drum::program_runs("millsound-no-such-program"));
}

TEST(Script, RunsWithQuotedArgumentsAndReportsAFailureWithItsLog) {
  const ScratchDir dir("script_run");
  // /bin/sh as the "interpreter": the script sees its arguments as they were given, spaces and quotes included
  std::ofstream(dir / "echo.sh") << "printf '%s|' \"$@\" > \"$1\"\necho to the log\n";
  const fs::path out = dir / "out file's.txt";
  millsound::drum::run_python_script("/bin/sh", dir / "echo.sh", {out.string(), "two words"}, dir / "ok.log");
  EXPECT_EQ(read_file(out), out.string() + "|two words|");
  EXPECT_EQ(millsound::drum::read_log(dir / "ok.log"), "to the log");

  std::ofstream(dir / "fail.sh") << "echo 'no module named matplotlib' >&2\nexit 3\n";
  const std::string e = error_of([&] { millsound::drum::run_python_script("/bin/sh", dir / "fail.sh", {}, dir / "fail.log", " -- kept"); });
  EXPECT_TRUE(contains(e, "plotting failed (/bin/sh " + (dir / "fail.sh").string() + ", exit status 3): no module named matplotlib -- kept")) << e;
}
