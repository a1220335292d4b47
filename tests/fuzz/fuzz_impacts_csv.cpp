// libFuzzer target: the impacts CSV reader (acoustics::read_impacts_csv). See ROBUSTNESS.md for the command.
#include <cstdio>
#include <cstdlib>

#include "fuzz_harness.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string violation = millsound::fuzz::check_impacts_csv({data, size});
  if (!violation.empty()) {
    std::fprintf(stderr, "fuzz_impacts_csv: %s\n", violation.c_str());
    std::abort();
  }
  return 0;
}
