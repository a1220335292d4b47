// The source preparation kernel compiled for AVX2 + FMA (see sources_kernel.hpp); acoustics/CMakeLists.txt
// adds -mavx2 -mfma -ffp-contract=fast to the *_avx2.cpp files only, and this is called only when
// detail::avx2::available() (the CPU has both).
#if defined(__AVX2__) && defined(__FMA__)
#define MILLSOUND_SIMD_ISA avx2
#include "sources_kernel.hpp"
#undef MILLSOUND_SIMD_ISA
#else
#include "synthesis_detail.hpp"
namespace millsound::acoustics::detail::avx2 {
std::size_t source_amplitudes(const SourcePlan& plan, const SourceChunk& chunk, double* amplitude) {
  return baseline::source_amplitudes(plan, chunk, amplitude);
}
}  // namespace millsound::acoustics::detail::avx2
#endif
