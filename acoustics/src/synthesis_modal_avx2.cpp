// The modal method's kernels compiled for AVX2 + FMA (see modal_kernel.hpp); acoustics/CMakeLists.txt adds
// -mavx2 -mfma -ffp-contract=fast to the *_avx2.cpp files only, and these are called only when
// detail::avx2::available() (the CPU has both).
#if defined(__AVX2__) && defined(__FMA__)
#define MILLSOUND_SIMD_ISA avx2
#include "modal_kernel.hpp"
#undef MILLSOUND_SIMD_ISA
#else
#include "synthesis_detail.hpp"
namespace millsound::acoustics::detail::avx2 {
void modal_block(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, std::size_t k0, std::size_t k1, double* z_re,
                 double* z_im) {
  baseline::modal_block(plan, n0, n1, k0, k1, z_re, z_im);
}
void modal_ringdown(const ModalPlan& plan, SampleIndex n0, SampleIndex n1, double* c_re, double* c_im) {
  baseline::modal_ringdown(plan, n0, n1, c_re, c_im);
}
}  // namespace millsound::acoustics::detail::avx2
#endif
