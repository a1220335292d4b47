// Replays the fuzz seed corpus and every crashing input the fuzzers found (tests/fuzz/regressions/) through
// the same property checks the libFuzzer targets run, in the normal g++ build.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "fuzz_harness.hpp"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> inputs(const std::string& target) {
  std::vector<fs::path> files;
  for (const char* kind : {"corpus", "regressions"}) {
    const fs::path dir = fs::path(MILLSOUND_SOURCE_DIR) / "tests" / "fuzz" / kind / target;
    if (!fs::is_directory(dir)) continue;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file()) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<std::uint8_t> bytes_of(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

TEST(FuzzRegressions, ImpactsCsvCorpusAndCrashesAreHandled) {
  const auto files = inputs("impacts_csv");
  ASSERT_GE(files.size(), 5u) << "the seed corpus tests/fuzz/corpus/impacts_csv is missing";
  for (const auto& f : files) {
    const auto data = bytes_of(f);
    EXPECT_EQ(millsound::fuzz::check_impacts_csv(data), "") << f;
  }
}

TEST(FuzzRegressions, SceneCorpusAndCrashesAreHandled) {
  const auto files = inputs("scene");
  ASSERT_GE(files.size(), 5u) << "the seed corpus tests/fuzz/corpus/scene is missing";
  for (const auto& f : files) {
    const auto data = bytes_of(f);
    EXPECT_EQ(millsound::fuzz::check_scene(data), "") << f;
  }
}

// The harness must be able to fail: a reader that accepted a NaN or a negative speed would be caught.
TEST(FuzzRegressions, HarnessFlagsBadLists) {
  millsound::acoustics::ImpactList l;
  l.push_back({.t_s = 0.0, .vn_mps = -1.0});
  EXPECT_NE(millsound::fuzz::impact_list_violation(l), "");
  l.clear();
  l.push_back({.t_s = std::nan(""), .vn_mps = 1.0});
  EXPECT_NE(millsound::fuzz::impact_list_violation(l), "");
  l.clear();
  l.push_back({.t_s = 0.5, .vn_mps = 1.0});
  EXPECT_EQ(millsound::fuzz::impact_list_violation(l), "");
}

}  // namespace
