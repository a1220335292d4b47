// Minimal SIMD helpers on GCC/Clang vector types (private to acoustics/src): 2 doubles on the x86-64
// baseline, 4 when the translation unit is compiled with AVX. Included by the *_kernel.hpp files, which
// are compiled once per ISA inside namespace detail::MILLSOUND_SIMD_ISA, so the two builds never mix.
#pragma once
#include <cstddef>
#include <cstdint>
#include <cstring>

#if defined(__AVX__)
#include <immintrin.h>
#elif defined(__SSE2__)
#include <emmintrin.h>
#endif

#ifndef MILLSOUND_SIMD_ISA
#error "define MILLSOUND_SIMD_ISA before including simd.hpp"
#endif

namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA {

#if defined(__AVX__)
typedef double VecD __attribute__((vector_size(32)));
typedef std::int64_t VecI __attribute__((vector_size(32)));
#else
typedef double VecD __attribute__((vector_size(16)));
typedef std::int64_t VecI __attribute__((vector_size(16)));
#endif
constexpr std::size_t kVec = sizeof(VecD) / sizeof(double);  // 2 or 4

inline VecD vload(const double* p) {
  VecD v;
  std::memcpy(&v, p, sizeof v);
  return v;
}
inline void vstore(double* p, VecD v) { std::memcpy(p, &v, sizeof v); }
inline VecD splat(double x) { return x - VecD{}; }  // x - 0 = x for every x, -0 included
inline VecI as_int(VecD v) {
  VecI i;
  std::memcpy(&i, &v, sizeof i);
  return i;
}
inline VecD as_double(VecI i) {
  VecD v;
  std::memcpy(&v, &i, sizeof v);
  return v;
}
inline VecD vsqrt(VecD v) {  // correctly rounded, as std::sqrt
#if defined(__AVX__)
  return _mm256_sqrt_pd(v);
#elif defined(__SSE2__)
  return _mm_sqrt_pd(v);
#else
  for (std::size_t l = 0; l < kVec; ++l) v[l] = __builtin_sqrt(v[l]);
  return v;
#endif
}
inline double hsum(VecD v) {  // fixed order
  double s = v[0];
  for (std::size_t l = 1; l < kVec; ++l) s += v[l];
  return s;
}

constexpr double kRoundShift = 0x1.8p52;  // x + 1.5 2^52 - 1.5 2^52 rounds |x| < 2^51 to the nearest integer

/// Nearest integer of |x| < 2^51 (ties to even), exact.
inline VecD round_nearest(VecD x) { return (x + kRoundShift) - kRoundShift; }

/// e^x to ~1 ulp for x in [-708, 709] (callers handle other x): x = n ln2 + r with |r| <= ln2/2 (Cody-Waite
/// two-part ln2, n ln2_hi exact), e^r by its degree-13 Taylor polynomial (truncation < 4e-18), 2^n from bits.
inline VecD vexp(VecD x) {
  constexpr double kLog2e = 1.4426950408889634074;
  constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 32 significant bits
  constexpr double kLn2Lo = 1.90821492927058770002e-10;
  const VecD shifted = x * kLog2e + kRoundShift;
  const VecD n = shifted - kRoundShift;
  const VecD r = (x - n * kLn2Hi) - n * kLn2Lo;
  // Estrin's scheme (short dependency chains): sum_{j<=13} r^j / j!
  const VecD r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const VecD p01 = 1.0 + r, p23 = 0.5 + r * (1.0 / 6.0), p45 = 1.0 / 24.0 + r * (1.0 / 120.0),
             p67 = 1.0 / 720.0 + r * (1.0 / 5040.0), p89 = 1.0 / 40320.0 + r * (1.0 / 362880.0),
             pab = 1.0 / 3628800.0 + r * (1.0 / 39916800.0), pcd = 1.0 / 479001600.0 + r * (1.0 / 6227020800.0);
  const VecD p03 = p01 + r2 * p23, p47 = p45 + r2 * p67, p8b = p89 + r2 * pab;
  const VecD p07 = p03 + r4 * p47, p8d = p8b + r4 * pcd;
  const VecD p = p07 + r8 * p8d;
  const VecI n_int = as_int(shifted) - as_int(splat(kRoundShift));
  return p * as_double((n_int + 1023) << 52);
}

/// ln v to ~2 ulp for positive normal v (callers handle other v): v = 2^e m with m in [sqrt(1/2), sqrt(2)),
/// ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| <= 0.172, by its series to s^21 (truncation < 1e-18).
inline VecD vlog(VecD v) {
  constexpr std::int64_t kMantissa = 0x000fffffffffffffLL, kOne = 0x3ff0000000000000LL;
  const VecI bits = as_int(v);
  VecI e = ((bits >> 52) & 0x7ff) - 1023;  // v > 0: the sign bit is 0, so >> is exact either way
  VecD m = as_double((bits & kMantissa) | kOne);  // [1, 2)
  const VecI high = m > 1.4142135623730951;
  m = high ? m * 0.5 : m;
  e = e - high;  // high = -1 where true
  const VecD e_d = as_double(e + as_int(splat(kRoundShift))) - kRoundShift;  // exact int64 -> double
  const VecD f = m - 1.0;  // exact
  const VecD s = f / (2.0 + f), z = s * s;
  VecD p = splat(1.0 / 21.0);
  p = p * z + 1.0 / 19.0;
  p = p * z + 1.0 / 17.0;
  p = p * z + 1.0 / 15.0;
  p = p * z + 1.0 / 13.0;
  p = p * z + 1.0 / 11.0;
  p = p * z + 1.0 / 9.0;
  p = p * z + 1.0 / 7.0;
  p = p * z + 1.0 / 5.0;
  p = p * z + 1.0 / 3.0;
  const VecD ln_m = 2.0 * s + 2.0 * s * (z * p);
  constexpr double kLn2Hi = 6.93147180369123816490e-01, kLn2Lo = 1.90821492927058770002e-10;
  return e_d * kLn2Hi + (ln_m + e_d * kLn2Lo);
}

}  // namespace millsound::acoustics::detail::MILLSOUND_SIMD_ISA
