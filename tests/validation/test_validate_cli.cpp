// `millsound validate`: the Chung & Ooi suite from the command line — exit 0 and its files, exit 3 when a
// gated check leaves its tolerance, exit 2 (nothing written) without a Python for the figures.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "../common/test_util.hpp"

namespace fs = std::filesystem;
using millsound::testutil::ScratchDir;

namespace {
struct Result {
  int code;
  std::string err;
};

Result cli(const ScratchDir& dir, const std::string& args) {
  const fs::path err = dir / "stderr.txt";
  const std::string cmd = std::string(MILLSOUND_CLI) + " " + args + " 2> " + err.string() + " > /dev/null";
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, millsound::testutil::read_file(err)};
}
}  // namespace

TEST(Validate, PassesAndWritesItsTables) {
  ScratchDir dir("validate");
  const fs::path out = dir / "v";
  const Result r = cli(dir, "validate --no-plots --quiet --out " + out.string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"checks.csv", "curves.csv", "validation.md", "summary.json"}) EXPECT_TRUE(fs::is_regular_file(out / f)) << f;
  const auto j = nlohmann::json::parse(millsound::testutil::read_file(out / "summary.json"));
  EXPECT_TRUE(j["passed"].get<bool>());
  EXPECT_EQ(j["failed"].get<int>(), 0);
  EXPECT_EQ(j["not_covered"][0]["test"].get<int>(), 8);
  EXPECT_LT(j["wall_s"].get<double>(), 60.0);  // CI budget (measured 0.8 s)
}

TEST(Validate, CoarseContactsFailWithExitCode3) {
  ScratchDir dir("validate_coarse");
  const Result r = cli(dir, "validate --no-plots --quiet --steps-per-contact 10 --out " + (dir / "v").string());
  EXPECT_EQ(r.code, 3) << r.err;
  EXPECT_TRUE(millsound::testutil::contains(r.err, "outside their tolerance")) << r.err;
  EXPECT_TRUE(fs::is_regular_file(dir / "v" / "checks.csv"));  // the tables say which
}

TEST(Validate, MissingPythonIsBadInputAndWritesNothing) {
  ScratchDir dir("validate_python");
  const Result r = cli(dir, "validate --quiet --python /no/such/python3 --out " + (dir / "v").string());
  EXPECT_EQ(r.code, 2) << r.err;
  EXPECT_TRUE(millsound::testutil::contains(r.err, "--no-plots")) << r.err;
  EXPECT_FALSE(fs::exists(dir / "v"));
}

TEST(Validate, DrawsTheFiguresWithDebianPython) {
  if (std::system("/usr/bin/python3 -c 'import matplotlib' > /dev/null 2>&1") != 0)
    GTEST_SKIP() << "/usr/bin/python3 with matplotlib not installed (apt-get install python3-matplotlib)";
  ScratchDir dir("validate_plots");
  const Result r = cli(dir, "validate --quiet --out " + (dir / "v").string());
  ASSERT_EQ(r.code, 0) << r.err;
  for (const char* f : {"test4.png", "test5.png", "test6.png", "test8.png"}) EXPECT_GT(fs::file_size(dir / "v" / f), 10000u) << f;
}
