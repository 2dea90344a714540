// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>

namespace parmg {

/// p = 1 / (1 + exp(-l)) in float, relative error below 1e-6 for |l| <= 10 (the map holds |l| <= 7)
/// and 3e-6 for |l| <= 40; exactly 0.5 at 0.
/// exp(-l) = 2^t with t = -l·log2(e) split into round(t) (put in the exponent bits) and a
/// fraction in [-0.5, 0.5] (a degree-6 Taylor polynomial). Plain multiplies and adds in a fixed
/// order, so the AVX2 ego view, which runs the same sequence on eight lanes, gives the same bits.
/// 2^f on [-0.5, 0.5]: the Taylor coefficients ln2^k / k!, from the highest power (k = 6) down.
inline constexpr float kExp2Poly[] = {1.5403530e-4F, 1.3333558e-3F, 9.6181291e-3F, 5.5504109e-2F,
                                      2.4022651e-1F, 6.9314718e-1F, 1.0F};

inline float Logistic(float log_odds) {
  constexpr float kLog2e = 1.44269504F;
  constexpr float kRound = 12582912.0F;  // 1.5·2^23: (t + kRound) - kRound rounds t to nearest
  float t = -log_odds * kLog2e;
  t = std::min(std::max(t, -120.0F), 120.0F);  // keeps 2^t a normal float
  const float n = (t + kRound) - kRound;
  const float f = t - n;
  float p = kExp2Poly[0];
  for (std::size_t i = 1; i < std::size(kExp2Poly); ++i) p = p * f + kExp2Poly[i];
  std::int32_t bits = 0;
  std::memcpy(&bits, &p, sizeof bits);
  bits += static_cast<std::int32_t>(n) * (1 << 23);
  float e = 0.0F;
  std::memcpy(&e, &bits, sizeof e);
  return 1.0F / (1.0F + e);
}

}  // namespace parmg
