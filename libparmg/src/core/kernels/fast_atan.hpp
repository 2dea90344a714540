// SPDX-License-Identifier: BSD-3-Clause
// atan2 without a libm call, for the rasteriser's per-cell loops (libm's atan2f was a fifth of
// the occupied-footprint time). Octant reduction and a degree-13 odd polynomial fitted (weighted
// least squares towards minimax) to atan on [0, 1]: |error| <= 2.5e-7 rad, a float's own
// resolution of angles near 1 rad. The AVX2 and AVX-512 twins (kernels/avx2.cpp, avx512.cpp) run
// the same float operations lane by lane (the branches as blends), so they give the same bits.
#pragma once

#include <cmath>
#include <cstddef>
#include <iterator>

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

}  // namespace parmg::detail
