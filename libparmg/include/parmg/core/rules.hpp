// SPDX-License-Identifier: BSD-3-Clause
// The rules of the map, each written once (docs/radar-ism.md, "The per-cell rule"): log-odds and
// probability, the Bayesian evidence update with its clamp, the decay of dynamic evidence, the
// output rule that merges the static and the dynamic layer, and the fast logistic the ego view
// uses. Scalar code calls these functions; the vector kernels (src/core/kernels/) run the same
// operations lane by lane with the constants below and cite the function they mirror.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <iterator>

namespace parmg {

/// logit(p) = ln(p / (1 - p)); p must lie in (0, 1).
inline double Logit(double p) {
  return std::log(p / (1.0 - p));
}

/// The inverse of Logit: 1 / (1 + exp(-l)), in double (models, tests, scores).
inline double Probability(double log_odds) {
  return 1.0 / (1.0 + std::exp(-log_odds));
}

/// Clamps a log-odds value to [-limit, limit]. max then min, in this operand order: a NaN stays
/// NaN (the vector kernels use the same order).
inline float ClampLogOdds(float value, float limit) {
  return std::min(std::max(value, -limit), limit);
}

/// The Bayesian update of a cell by one scan's evidence (thesis eq. 4.1, in log-odds):
/// L <- clamp(L + l). Evidence from one scan reaches a cell at most once (the rasteriser's rule).
inline float UpdateLogOdds(float cell, float evidence, float limit) {
  return ClampLogOdds(cell + evidence, limit);
}

/// The evidential static layer (docs/radar-ism.md, "Evidence that agrees over scans"): a cell keeps
/// its occupied evidence O in [0, limit] and its free evidence F in [-limit, 0] apart, each summed
/// over scans and clamped on its own, and shows S = clamp(O + d·F) with the discount
/// d = exp(-O / kappa): free evidence counts the less the more a cell has been hit, whatever the
/// order in which hits and misses came. Where O is 0 (no hit yet: most cells), S = F, and the
/// layers keep F in S alone. A scan's free evidence l <= 0 adds to F:
inline float AddFreeEvidence(float free, float evidence, float limit) {
  return std::min(std::max(free + evidence, -limit), 0.0F);
}
/// ... a scan's occupied evidence l >= 0 to O:
inline float AddOccupiedEvidence(float occupied, float evidence, float limit) {
  return std::min(std::max(occupied + evidence, 0.0F), limit);
}
/// ... O sets the discount (computed when O changes, so the free update needs no exp):
inline float FreeDiscount(float occupied, float kappa) {
  return static_cast<float>(std::exp(-static_cast<double>(occupied) / static_cast<double>(kappa)));
}
/// ... and the cell shows
inline float EvidentialLogOdds(float occupied, float discount, float free, float limit) {
  return ClampLogOdds(occupied + discount * free, limit);
}

/// Forgetting of dynamic evidence: L_d <- clamp(factor · L_d), and 0 once |L_d| < forget_below
/// (factor = exp(-Δt / τ); the mapper computes it, the layers apply it).
inline float DecayLogOdds(float value, float factor, float limit, float forget_below) {
  const float v = ClampLogOdds(value * factor, limit);
  return std::abs(v) < forget_below ? 0.0F : v;
}

/// The output rule: a cell shows its dynamic evidence where that is positive and exceeds the
/// static evidence, else its static evidence.
inline bool DynamicShows(float static_log_odds, float dynamic_log_odds) {
  return dynamic_log_odds > 0.0F && dynamic_log_odds > static_log_odds;
}
inline float ShownLogOdds(float static_log_odds, float dynamic_log_odds) {
  return DynamicShows(static_log_odds, dynamic_log_odds) ? dynamic_log_odds : static_log_odds;
}

/// The fast logistic's constants. exp(-l) = 2^t with t = -l·log2(e), clamped to ±kLogisticTMax
/// (2^t stays a normal float), split into round(t) (put in the exponent bits) and a fraction in
/// [-0.5, 0.5] (a degree-6 Taylor polynomial of 2^f: ln2^k / k!, from the highest power down).
inline constexpr float kLog2e = 1.44269504F;
inline constexpr float kLogisticTMax = 120.0F;
inline constexpr float kRoundToNearest = 12582912.0F;  // 1.5·2^23: (t + it) - it rounds t to nearest
inline constexpr float kExp2Poly[] = {1.5403530e-4F, 1.3333558e-3F, 9.6181291e-3F, 5.5504109e-2F,
                                      2.4022651e-1F, 6.9314718e-1F, 1.0F};

/// p = 1 / (1 + exp(-l)) in float, relative error below 1e-6 for |l| <= 10 (the map holds |l| <= 7)
/// and 3e-6 for |l| <= 40; exactly 0.5 at 0. Plain multiplies and adds in a fixed order, so the
/// vector ego view, which runs the same sequence on its lanes, gives the same bits.
inline float Logistic(float log_odds) {
  float t = -log_odds * kLog2e;
  t = std::min(std::max(t, -kLogisticTMax), kLogisticTMax);
  const float n = (t + kRoundToNearest) - kRoundToNearest;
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
