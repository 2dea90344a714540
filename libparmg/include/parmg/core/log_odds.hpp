// SPDX-License-Identifier: BSD-3-Clause
#pragma once

#include <algorithm>
#include <cmath>

namespace parmg {

/// logit(p) = ln(p / (1 - p)); p must lie in (0, 1).
inline double Logit(double p) {
  return std::log(p / (1.0 - p));
}

/// The inverse of Logit: 1 / (1 + exp(-l)).
inline double Probability(double log_odds) {
  return 1.0 / (1.0 + std::exp(-log_odds));
}

/// Clamps a log-odds value to [-limit, limit].
inline float ClampLogOdds(float value, float limit) {
  return std::min(std::max(value, -limit), limit);
}

}  // namespace parmg
