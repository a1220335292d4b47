// The direct method's kernel compiled for AVX2 + FMA (see direct_kernel.hpp); acoustics/CMakeLists.txt adds
// -mavx2 -mfma -ffp-contract=fast to this file only, and direct_block is called only when the CPU has both.
#if defined(__AVX2__) && defined(__FMA__)
#define MILLSOUND_DIRECT_ISA avx2
#include "direct_kernel.hpp"
#undef MILLSOUND_DIRECT_ISA

#include <cstdlib>

namespace millsound::acoustics::detail::avx2 {
// MILLSOUND_NO_AVX2 set (to anything) selects the baseline kernels, so tests can run both on one machine.
bool available() {
  return std::getenv("MILLSOUND_NO_AVX2") == nullptr && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
}
}  // namespace millsound::acoustics::detail::avx2
#else
#include "synthesis_detail.hpp"
namespace millsound::acoustics::detail::avx2 {
bool available() { return false; }
void direct_block(const DirectProblem& problem, SampleIndex b0, SampleIndex b1) { baseline::direct_block(problem, b0, b1); }
}  // namespace millsound::acoustics::detail::avx2
#endif
