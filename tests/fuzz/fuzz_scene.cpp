// libFuzzer target: the scene TOML parser (drum::parse_scene with --set overrides). See ROBUSTNESS.md.
#include <cstdio>
#include <cstdlib>

#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = millsound::fuzz::check_scene({data, size});
  if (!violation.empty()) {
    std::fprintf(stderr, "fuzz_scene: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
