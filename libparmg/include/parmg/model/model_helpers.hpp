// SPDX-License-Identifier: BSD-3-Clause
// What every inverse sensor model in this shape needs and the in-tree ones would otherwise each
// copy: log-odds, degrees, a detection in polar form, the Gaussian occupied patch's geometry, the
// azimuth bins a beam covers and the usual parameter checks. Header-only and standard C++ on top
// of the model headers, so a plugin can use it with nothing but parmg::model_api.
// Using it is optional: the ABI is sensor_model.hpp; these are conveniences with no state.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <string>
#include <utility>
#include <vector>

#include "parmg/core/radar_scan.hpp"
#include "parmg/core/rules.hpp"
#include "parmg/model/model_params.hpp"
#include "parmg/model/polar_evidence.hpp"

namespace parmg::ism {

/// The map's rules (parmg/core/rules.hpp, header-only): log-odds of a probability and back.
using parmg::Logit;
using parmg::Probability;

/// Piecewise-linear y(x) through (xs, ys), constant beyond the ends; xs ascending and as long
/// as ys, at least one point (a datasheet's range-over-azimuth table, say).
inline double PiecewiseLinear(const std::vector<double>& xs, const std::vector<double>& ys, double x) {
  if (x <= xs.front()) return ys.front();
  if (x >= xs.back()) return ys.back();
  const auto it = std::upper_bound(xs.begin(), xs.end(), x);
  const std::size_t i = static_cast<std::size_t>(it - xs.begin());
  const double f = (x - xs[i - 1]) / (xs[i] - xs[i - 1]);
  return ys[i - 1] + f * (ys[i] - ys[i - 1]);
}

inline constexpr double kRadiansPerDegree = M_PI / 180.0;

/// Degrees to radians and back. Degrees() divides by the same factor Radians() multiplies by, so
/// a model's thresholds in degrees compare exactly as they always did.
constexpr double Radians(double degrees) {
  return degrees * kRadiansPerDegree;
}
constexpr double Degrees(double radians) {
  return radians / kRadiansPerDegree;
}

/// A detection in the sensor's polar coordinates (azimuth counter-clockwise from x, in (-π, π]).
struct Polar {
  double range_m;
  double azimuth_rad;
};
inline Polar ToPolar(const RadarDetection& d) {
  const auto x = static_cast<double>(d.x_m), y = static_cast<double>(d.y_m);
  return {std::hypot(x, y), std::atan2(y, x)};
}

/// Whether detection i moves: the host's 'dynamic' flags (Evaluate's second argument), absent = static.
inline bool IsDynamic(const std::vector<std::uint8_t>& dynamic, std::size_t i) {
  return i < dynamic.size() && dynamic[i] != 0;
}

/// Where the free space before a detection ends: k·σ_r short of it (the occupied area's near
/// edge), never below 0.
inline float FreeReach(double range_m, double sigma_range_m, double k_sigma) {
  return static_cast<float>(std::max(0.0, range_m - k_sigma * sigma_range_m));
}

/// The bin count per axis of an occupied patch that spans ±k·σ with 'bins_per_sigma' bins per σ.
/// Always odd: a bin centre lies on the detection, so its cell gets exactly the peak value.
inline std::uint32_t PatchBins(double k_sigma, double bins_per_sigma) {
  return 2 * static_cast<std::uint32_t>(std::ceil(k_sigma * bins_per_sigma)) + 1;
}

/// The centre of bin i of n spanning [-k, k] (in σ): where a patch samples its Gaussian.
inline double PatchBinCentreSigmas(std::uint32_t i, std::uint32_t n, double k_sigma) {
  return (i + 0.5) * 2.0 * k_sigma / n - k_sigma;
}

/// A detection's position and accuracy (standard deviations) in range and azimuth.
struct PolarGaussian {
  double range_m;
  double azimuth_rad;
  double sigma_range_m;
  double sigma_azimuth_rad;
};

/// Appends the occupied patch of 'g' to 'out': n × n bins spanning ±k·σ in both axes (n from
/// PatchBins), sampled at the detection itself for the cell that holds it, and returns its n·n
/// values (range-major, all 0 = no evidence) for the model to fill. The pointer is valid until
/// out.patch_values grows again, i.e. until the next patch.
inline float* AddSquarePatch(PolarEvidence& out, const PolarGaussian& g, double k_sigma, std::uint32_t n,
                             bool dynamic) {
  OccupiedPatch patch;
  patch.range0_m = static_cast<float>(g.range_m - k_sigma * g.sigma_range_m);
  patch.azimuth0_rad = static_cast<float>(g.azimuth_rad - k_sigma * g.sigma_azimuth_rad);
  patch.range_step_m = static_cast<float>(2.0 * k_sigma * g.sigma_range_m / n);
  patch.azimuth_step_rad = static_cast<float>(2.0 * k_sigma * g.sigma_azimuth_rad / n);
  patch.range_bins = n;
  patch.azimuth_bins = n;
  patch.peak_range_m = static_cast<float>(g.range_m);
  patch.peak_azimuth_rad = static_cast<float>(g.azimuth_rad);
  patch.dynamic = dynamic;
  patch.values_offset = out.patch_values.size();
  out.patch_values.resize(patch.values_offset + static_cast<std::size_t>(n) * n);
  out.patches.push_back(patch);
  return out.patch_values.data() + patch.values_offset;
}

/// Calls f(k) for every azimuth bin k of 'grid' whose centre lies in [a0_rad, a1_rad] (none if
/// the interval is empty or outside the grid): the bins a beam or cone of that width covers.
template <typename F>
void ForAzimuthBins(const PolarGrid& grid, double a0_rad, double a1_rad, F&& f) {
  const double step = grid.azimuth_step_rad;
  const double first = std::ceil((a0_rad - grid.azimuth_min_rad) / step - 0.5);
  const double last = std::floor((a1_rad - grid.azimuth_min_rad) / step - 0.5);
  const double lo = std::max(first, 0.0);
  const double hi = std::min(last, static_cast<double>(grid.azimuth_bins) - 1.0);
  // A double counter: exact for any bin count, and no cast of an out-of-range bound.
  for (double k = lo; k <= hi; k += 1.0) f(static_cast<std::uint32_t>(k));
}

/// Reads each number key into its member of 'p' in the order given, the member's value as the
/// default (ModelParams::Number): a params struct's defaults stay in its initialisers.
template <typename Params>
void ReadNumbers(const ModelParams& in, Params& p,
                 std::initializer_list<std::pair<const char*, double Params::*>> keys) {
  for (const auto& [key, member] : keys) p.*member = in.Number(key, p.*member);
}

/// Parameter checks with the messages users see (ModelParams::Throw names the key). Call them
/// after CheckAllUsed, so a misspelt key is reported as that rather than as a bad value.
inline void RequirePositive(const ModelParams& in, const char* key, double value) {
  if (!(std::isfinite(value) && value > 0.0)) in.Throw(key, "must be a positive number, got " + std::to_string(value));
}
/// RequirePositive on each (key, value) in turn: the first that is not positive is reported.
inline void RequirePositive(const ModelParams& in, std::initializer_list<std::pair<const char*, double>> values) {
  for (const auto& [key, value] : values) RequirePositive(in, key, value);
}
/// An occupied probability: above 0.5 (evidence for occupied), below 1 (finite log-odds).
inline void RequireHitProbability(const ModelParams& in, const char* key, double p) {
  if (!(p > 0.5 && p < 1.0)) in.Throw(key, "must lie in (0.5, 1)");
}
/// A free probability: below 0.5 (evidence for free), above 0 (finite log-odds).
inline void RequireFreeProbability(const ModelParams& in, const char* key, double p) {
  if (!(p > 0.0 && p < 0.5)) in.Throw(key, "must lie in (0, 0.5)");
}
/// A half field of view that keeps the grid inside (-90°, 90°), as SensorModel::Grid() must.
inline void RequireHalfFov(const ModelParams& in, const char* key, double half_fov_deg) {
  if (half_fov_deg >= 89.0) in.Throw(key, "must be below 89");
}

}  // namespace parmg::ism
