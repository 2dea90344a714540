// SPDX-License-Identifier: BSD-3-Clause
// atan2 without a libm call, for the rasteriser's per-cell loops (libm's atan2f was a fifth of
// the occupied-footprint time). Octant reduction and a degree-13 odd polynomial fitted (weighted
// least squares towards minimax) to atan on [0, 1]: |error| <= 2.5e-7 rad, a float's own
// resolution of angles near 1 rad.
#pragma once

#include <cmath>

namespace parmg::detail {

inline float FastAtan2(float y, float x) {
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float hi = ax > ay ? ax : ay;
  const float lo = ax > ay ? ay : ax;
  if (hi == 0.0F) return 0.0F;
  const float t = lo / hi;
  const float t2 = t * t;
  float p = 0.00681171341F;
  p = p * t2 - 0.0336040036F;
  p = p * t2 + 0.0796234662F;
  p = p * t2 - 0.132333347F;
  p = p * t2 + 0.198078154F;
  p = p * t2 - 0.333173684F;
  p = p * t2 + 0.999996112F;
  float a = p * t;
  if (ay > ax) a = 1.57079633F - a;
  if (x < 0.0F) a = 3.14159265F - a;
  return y < 0.0F ? -a : a;
}

}  // namespace parmg::detail
