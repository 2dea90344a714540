// SPDX-License-Identifier: BSD-3-Clause
// atan2 without a libm call, for the rasteriser's per-cell loops (libm's atan2f was a fifth of
// the occupied-footprint time). Octant reduction and a degree-13 odd polynomial fitted (weighted
// least squares towards minimax) to atan on [0, 1]: |error| <= 2.5e-7 rad, a float's own
// resolution of angles near 1 rad. The scalar, AVX2 and AVX-512 versions run the same float
// operations lane by lane (the scalar branches as blends), so they give the same bits.
#pragma once

#include <cmath>
#include <cstddef>
#include <iterator>

#include <immintrin.h>

#include "avx512_diagnostics.hpp"

namespace parmg::detail {

// atan(t) ≈ t·P(t²), P's coefficients from the highest power down.
inline constexpr float kAtanPoly[] = {0.00681171341F, -0.0336040036F, 0.0796234662F, -0.132333347F,
                                      0.198078154F,   -0.333173684F,  0.999996112F};
inline constexpr float kHalfPi = 1.57079633F;
inline constexpr float kPi = 3.14159265F;

inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay;
  const float lo = ax > ay ? ay : ax;
  if (hi == 0.0F) return 0.0F;
  const float t = lo / hi;
  const float t2 = t * t;
  float p = kAtanPoly[0];
  for (std::size_t i = 1; i < std::size(kAtanPoly); ++i) p = p * t2 + kAtanPoly[i];
  float a = p * t;
  if (ay > ax) a = kHalfPi - a;
  if (x < 0.0F) a = kPi - a;
  return y < 0.0F ? -a : a;
}

__attribute__((target("avx2"), always_inline)) inline __m256 FastAtan2Avx2(__m256 y, __m256 x) {
  const __m256 sign = _mm256_set1_ps(-0.0F), zero = _mm256_setzero_ps();
  const __m256 ax = _mm256_andnot_ps(sign, x), ay = _mm256_andnot_ps(sign, y);
  const __m256 x_wider = _mm256_cmp_ps(ax, ay, _CMP_GT_OQ);
  const __m256 hi = _mm256_blendv_ps(ay, ax, x_wider), lo = _mm256_blendv_ps(ax, ay, x_wider);
  const __m256 t = _mm256_div_ps(lo, hi);
  const __m256 t2 = _mm256_mul_ps(t, t);
  __m256 p = _mm256_set1_ps(kAtanPoly[0]);
  for (std::size_t i = 1; i < std::size(kAtanPoly); ++i) {
    p = _mm256_add_ps(_mm256_mul_ps(p, t2), _mm256_set1_ps(kAtanPoly[i]));
  }
  __m256 a = _mm256_mul_ps(p, t);
  a = _mm256_blendv_ps(a, _mm256_sub_ps(_mm256_set1_ps(kHalfPi), a), _mm256_cmp_ps(ay, ax, _CMP_GT_OQ));
  a = _mm256_blendv_ps(a, _mm256_sub_ps(_mm256_set1_ps(kPi), a), _mm256_cmp_ps(x, zero, _CMP_LT_OQ));
  a = _mm256_blendv_ps(a, _mm256_xor_ps(a, sign), _mm256_cmp_ps(y, zero, _CMP_LT_OQ));
  return _mm256_blendv_ps(a, zero, _mm256_cmp_ps(hi, zero, _CMP_EQ_OQ));
}

PARMG_AVX512_BEGIN

__attribute__((target("avx512f,avx512dq"), always_inline)) inline __m512 FastAtan2Avx512(__m512 y, __m512 x) {
  const __m512 sign = _mm512_set1_ps(-0.0F), zero = _mm512_setzero_ps();
  const __m512 ax = _mm512_andnot_ps(sign, x), ay = _mm512_andnot_ps(sign, y);
  const __mmask16 x_wider = _mm512_cmp_ps_mask(ax, ay, _CMP_GT_OQ);
  const __m512 hi = _mm512_mask_blend_ps(x_wider, ay, ax), lo = _mm512_mask_blend_ps(x_wider, ax, ay);
  const __m512 t = _mm512_div_ps(lo, hi);
  const __m512 t2 = _mm512_mul_ps(t, t);
  __m512 p = _mm512_set1_ps(kAtanPoly[0]);
  for (std::size_t i = 1; i < std::size(kAtanPoly); ++i) {
    p = _mm512_add_ps(_mm512_mul_ps(p, t2), _mm512_set1_ps(kAtanPoly[i]));
  }
  __m512 a = _mm512_mul_ps(p, t);
  a = _mm512_mask_sub_ps(a, _mm512_cmp_ps_mask(ay, ax, _CMP_GT_OQ), _mm512_set1_ps(kHalfPi), a);
  a = _mm512_mask_sub_ps(a, _mm512_cmp_ps_mask(x, zero, _CMP_LT_OQ), _mm512_set1_ps(kPi), a);
  a = _mm512_mask_xor_ps(a, _mm512_cmp_ps_mask(y, zero, _CMP_LT_OQ), a, sign);
  return _mm512_mask_mov_ps(a, _mm512_cmp_ps_mask(hi, zero, _CMP_EQ_OQ), zero);
}

PARMG_AVX512_END

}  // namespace parmg::detail
