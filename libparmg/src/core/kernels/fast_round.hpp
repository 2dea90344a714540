// SPDX-License-Identifier: BSD-3-Clause
// floor, ceil and round (half away from zero, as std::llround) of a double to an integer without a
// libm call (x86-64's baseline SSE2 has no rounding instruction); exact for |x| < 2^52. Scalar code
// only (see kernels.hpp).
#pragma once

#include <cstdint>

namespace parmg::kernels {

inline std::int64_t FastFloor(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t - (static_cast<double>(t) > x ? 1 : 0);
}
inline std::int64_t FastCeil(double x) {
  const auto t = static_cast<std::int64_t>(x);
  return t + (static_cast<double>(t) < x ? 1 : 0);
}
inline std::int64_t FastLround(double x) {
  const auto t = static_cast<std::int64_t>(x);  // toward zero; x - t is exact below 2^52
  const double fraction = x - static_cast<double>(t);
  return t + (fraction >= 0.5 ? 1 : 0) - (fraction <= -0.5 ? 1 : 0);
}

}  // namespace parmg::kernels
